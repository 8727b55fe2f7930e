//! Path following: lane paths, pure-pursuit steering and speed control.

pub mod path;
pub mod pure_pursuit;

pub use path::LanePath;
pub use pure_pursuit::{PathFollower, PurePursuit, SpeedController};

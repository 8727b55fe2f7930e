//! MuJoCo: loading MJCF, the physics loop, and MuJoCo's log and error messages.

pub mod mjcf;
pub mod mujoco_log;
pub mod simulation;

pub use mjcf::{MjcfError, MjcfSource};
pub use simulation::{SimError, Simulation};

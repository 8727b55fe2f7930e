//! MuJoCo: MJCF documents (and the meshes they carry), the physics loop, and MuJoCo's log and
//! error messages.

pub mod lod;
pub mod mesh;
pub mod mjcf;
pub mod mujoco_log;
pub mod simulation;

pub use mjcf::{MjcfError, MjcfSource};
pub use simulation::{SimError, Simulation};

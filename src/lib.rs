//! rco: the LLM-RCO driving testbed.
pub use mujoco_rs;

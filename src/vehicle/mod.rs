//! The ego sedan: its action type, its handles into the model, its physical parameters and
//! the tyre model that drives its actuators.

pub mod action;
pub mod ego;
pub mod params;
pub mod tyre_model;

pub use action::Action;
pub use ego::{CAMERA_LABELS, CAMERA_NAMES, EgoHandles, EgoState};
pub use params::SedanParams;
pub use tyre_model::{AxleForces, TyreModel};

//! Traffic-light lamps at run time: each head's three lamp geoms switch between their "on"
//! (emissive) and "off" materials as the junction's phase plan runs. Perception reads the
//! lamps' pixels, never this state.

use mujoco_rs::prelude::*;

use crate::town::LightState;
use crate::town::compile::lamp_geom_names;
use crate::town::network::Network;

/// Errors binding lamps to a model.
#[derive(Debug, thiserror::Error)]
#[error("the model has no {kind} {name:?}: was it compiled from this town?")]
pub struct LampError {
    kind: &'static str,
    name: String,
}

/// The material of every lamp (each lamp has its own).
#[derive(Debug, Clone)]
pub struct LampBindings {
    /// Per signal, per approach: lamp materials (red, yellow, green).
    pub materials: Vec<Vec<[usize; 3]>>,
}

impl LampBindings {
    /// Looks up the lamps of `net`'s signals in `model`.
    ///
    /// # Errors
    /// [`LampError`] when a lamp's material is missing.
    pub fn bind(model: &MjModel, net: &Network) -> Result<Self, LampError> {
        let mut materials = Vec::new();
        for (si, plan) in net.signals.iter().enumerate() {
            let mut heads = Vec::new();
            for ai in 0..plan.approaches.len() {
                let names = lamp_geom_names(si, ai);
                let mut ids = [0; 3];
                for (k, n) in names.iter().enumerate() {
                    ids[k] = model
                        .name_to_id(MjtObjBase::mjOBJ_MATERIAL, n)
                        .ok_or_else(|| LampError {
                            kind: "lamp material",
                            name: n.clone(),
                        })?;
                }
                heads.push(ids);
            }
            materials.push(heads);
        }
        Ok(Self { materials })
    }
}

/// Which lamp is lit in `state` (red, yellow, green).
pub fn lit_lamps(state: LightState) -> [bool; 3] {
    match state {
        LightState::Red => [true, false, false],
        LightState::Yellow => [false, true, false],
        LightState::Green => [false, false, true],
    }
}

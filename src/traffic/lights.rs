//! Traffic-light lamps at run time: each head's three lamp geoms switch between their "on"
//! (emissive) and "off" materials as the junction's phase plan runs. Perception reads the
//! lamps' pixels, never this state.

use mujoco_rs::prelude::*;

use crate::town::LightState;
use crate::town::compile::{lamp_geom_names, lamp_materials};
use crate::town::network::Network;

/// Errors binding lamps to a model.
#[derive(Debug, thiserror::Error)]
#[error("the model has no {kind} {name:?}: was it compiled from this town?")]
pub struct LampError {
    kind: &'static str,
    name: String,
}

/// Geom and material ids of every lamp.
#[derive(Debug, Clone)]
pub struct LampBindings {
    /// Per signal, per approach: lamp geoms (red, yellow, green).
    pub geoms: Vec<Vec<[usize; 3]>>,
    /// Materials on and off per colour.
    pub materials: [(usize, usize); 3],
}

impl LampBindings {
    /// Looks up the lamps of `net`'s signals in `model`.
    ///
    /// # Errors
    /// [`LampError`] when a lamp or material is missing.
    pub fn bind(model: &MjModel, net: &Network) -> Result<Self, LampError> {
        let find = |t: MjtObjBase, kind: &'static str, name: &str| {
            model.name_to_id(t, name).ok_or_else(|| LampError {
                kind,
                name: name.to_owned(),
            })
        };
        let mut materials = [(0, 0); 3];
        for (c, m) in materials.iter_mut().enumerate() {
            let (on, off) = lamp_materials(c);
            *m = (
                find(MjtObjBase::mjOBJ_MATERIAL, "material", on)?,
                find(MjtObjBase::mjOBJ_MATERIAL, "material", off)?,
            );
        }
        let mut geoms = Vec::new();
        for (si, plan) in net.signals.iter().enumerate() {
            let mut heads = Vec::new();
            for ai in 0..plan.approaches.len() {
                let names = lamp_geom_names(si, ai);
                let mut ids = [0; 3];
                for (k, n) in names.iter().enumerate() {
                    ids[k] = find(MjtObjBase::mjOBJ_GEOM, "lamp geom", n)?;
                }
                heads.push(ids);
            }
            geoms.push(heads);
        }
        Ok(Self { geoms, materials })
    }

    /// The material of each lamp of a head in `state`.
    pub fn head_materials(&self, state: LightState) -> [usize; 3] {
        let lit = match state {
            LightState::Red => 0,
            LightState::Yellow => 1,
            LightState::Green => 2,
        };
        [0, 1, 2].map(|c| {
            if c == lit {
                self.materials[c].0
            } else {
                self.materials[c].1
            }
        })
    }
}

//! What the traffic's tests share: the built-in arterial town with a low-density actor pool, a
//! simulation of it, and the ego parked on a lane.

use std::sync::Arc;

use crate::kinds::atmosphere::Atmosphere;
use crate::sim::Simulation;
use crate::town::{ActorPool, Town};
use crate::traffic::Density;

/// A town, its actor pool and a simulation of both.
pub(super) struct Rig {
    pub town: Arc<Town>,
    pub pool: ActorPool,
    pub sim: Simulation,
}

/// The arterial town at low density, compiled with `seed`.
pub(super) fn arterial(seed: u64) -> Rig {
    let town = Arc::new(Town::load("arterial").expect("built-in town"));
    let pool = Density::Low.pool(&town);
    let model = town
        .compile(&Atmosphere::default(), pool, seed)
        .load()
        .expect("model");
    let sim = Simulation::new(model, 0.9).expect("simulation");
    Rig { town, pool, sim }
}

impl Rig {
    /// Parks the ego on `lane` at arc length `s_m`, heading along it; returns where and the
    /// heading.
    pub fn park_ego(&mut self, lane: usize, s_m: f64) -> ([f64; 2], f64) {
        let path = &self.town.network.lanes[lane].path;
        let (at, ahead) = (path.point_at(s_m), path.point_at(s_m + 1.0));
        let yaw = (ahead[1] - at[1]).atan2(ahead[0] - at[0]);
        self.sim.place_ego(at[0], at[1], yaw);
        (at, yaw)
    }
}

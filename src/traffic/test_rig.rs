//! What the traffic's tests share: a built-in town (the arterial one mostly) with a low-density
//! actor pool, a simulation of it, and the ego parked on a lane.

use std::sync::Arc;

use crate::kinds::atmosphere::Atmosphere;
use crate::sim::Simulation;
use crate::town::network::{Lane, LaneKind};
use crate::town::{ActorPool, Town};
use crate::traffic::{Density, Motion, Traffic};

/// A town, its actor pool and a simulation of both.
pub(super) struct Rig {
    pub town: Arc<Town>,
    pub pool: ActorPool,
    pub sim: Simulation,
}

/// The arterial town at low density, compiled with `seed`.
pub(super) fn arterial(seed: u64) -> Rig {
    built_in("arterial", seed)
}

/// The built-in town `name` at low density, compiled with `seed`.
pub(super) fn built_in(name: &str, seed: u64) -> Rig {
    let town = Arc::new(Town::load(name).expect("built-in town"));
    let pool = Density::Low.pool(&town);
    let model = town
        .compile(&Atmosphere::default(), pool, seed)
        .load()
        .expect("model");
    let sim = Simulation::new(model, 0.9).expect("simulation");
    Rig { town, pool, sim }
}

impl Rig {
    /// The first driving lane longer than `min_length_m` that `keep` accepts.
    pub fn long_lane(&self, min_length_m: f64, keep: impl Fn(&Lane) -> bool) -> usize {
        self.town
            .network
            .lanes
            .iter()
            .find(|l| l.kind == LaneKind::Driving && l.path.length_m() > min_length_m && keep(l))
            .expect("a long lane")
            .id
    }

    /// The town's traffic at `density`, spawned with `seed` around `at`.
    pub fn traffic(&self, density: Density, seed: u64, at: [f64; 2]) -> Traffic {
        Traffic::spawn(
            self.town.clone(),
            &self.sim,
            self.pool,
            density,
            seed,
            at,
            Default::default(),
        )
        .expect("traffic")
    }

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

/// Takes the first driven car of `traffic` and sends it down `lane` alone from `s_m` at
/// `speed_mps`; returns its actor index.
pub(super) fn send_car(traffic: &mut Traffic, lane: usize, s_m: f64, speed_mps: f64) -> usize {
    let car = traffic
        .actors
        .iter()
        .position(|a| matches!(a.motion, Motion::Drive(ref d) if !d.bicycle))
        .expect("a driven car");
    let Motion::Drive(d) = &traffic.actors[car].motion else {
        unreachable!("chosen as a driver");
    };
    let mut d = d.clone();
    (d.route, d.s_m, d.speed_mps, d.reservation) = (vec![lane], s_m, speed_mps, None);
    traffic.actors[car].motion = Motion::Drive(d);
    car
}

/// A car of the usual size and IDM on `lane` at arc length `s_m`, at `speed_mps`, with no
/// orders: what the drivers' unit tests decide for.
pub(super) fn test_car(lane: usize, s_m: f64, speed_mps: f64) -> crate::traffic::driver::Driver {
    use crate::traffic::driver::{Driver, Idm, StopProgress};
    Driver {
        route: vec![lane],
        s_m,
        speed_mps,
        length_m: 4.5,
        width_m: 1.8,
        bicycle: false,
        idm: Idm {
            time_gap_s: 1.4,
            accel_mps2: 1.6,
            decel_mps2: 2.5,
            min_gap_m: 2.5,
            speed_factor: 1.0,
        },
        stop: StopProgress::Approaching,
        reservation: None,
        speed_cap_mps: None,
        accel_mps2: 0.0,
        ego_cut_in_since_s: None,
        orders: crate::traffic::ScenarioOrders::default(),
        hold_short_m: None,
        lane_changes: Default::default(),
    }
}

/// A fixed view of the world for the drivers' unit tests: every light red or green, junctions
/// free, no one on a crosswalk, the ego violating or not, and at most one actor parked.
pub(super) struct FixedView {
    pub violating: bool,
    pub red: bool,
    pub parked: Option<usize>,
}

impl crate::traffic::driver::TrafficView for FixedView {
    fn light(&self, _: usize, _: usize) -> crate::town::network::LightState {
        if self.red {
            crate::town::network::LightState::Red
        } else {
            crate::town::network::LightState::Green
        }
    }
    fn junction_free(&self, _: usize, _: usize) -> bool {
        true
    }
    fn crosswalk_busy(&self, _: usize) -> bool {
        false
    }
    fn ego_has_turn(&self, _: usize, _: f64, _: f64) -> bool {
        false
    }
    fn ego_violating(&self) -> bool {
        self.violating
    }
    fn parked(&self, who: usize) -> bool {
        self.parked == Some(who)
    }
}

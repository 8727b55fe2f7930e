//! Putting actors into the world: binding the pool's mocap bodies, placing vehicles and
//! bicycles on lanes and pedestrians on sidewalks with a seed (away from the ego's start and
//! from each other), the scenarios' reserve, and activating actors and new drivers for
//! scripted scenarios.

use std::sync::Arc;

use mujoco_rs::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::driver::{Driver, Idm, StopProgress};
use super::lights::LampBindings;
use super::orders::ScenarioOrders;
use super::sidewalks::{SidewalkGraph, WalkKind};
use super::stepping::DECISION_DT_S;
use super::walker::Walker;
use super::{Actor, Density, Motion, Traffic, TrafficError};
use crate::kinds::ObjectClass;
use crate::sim::Simulation;
use crate::town::Town;
use crate::town::compile::ActorPool;
use crate::town::network::{LaneKind, LightState, v2};
use crate::town::spec::TrafficSpec;

/// A background road user's IDM: a bicycle's, or a car's aiming for 0.8–1.0 of the speed
/// limit, or, for the town's share of slow cars (drawn from `slow_rng`), its slow range.
fn background_idm(
    bicycle: bool,
    town: &TrafficSpec,
    rng: &mut ChaCha8Rng,
    slow_rng: &mut ChaCha8Rng,
) -> Idm {
    if bicycle {
        return Idm {
            time_gap_s: 1.2,
            accel_mps2: 1.0,
            decel_mps2: 2.0,
            min_gap_m: 1.5,
            speed_factor: 1.0,
        };
    }
    let car = Idm {
        time_gap_s: 1.4,
        accel_mps2: 1.6,
        decel_mps2: 2.5,
        min_gap_m: 2.5,
        speed_factor: rng.random_range(0.8..1.0),
    };
    if town.slow_vehicle_share > 0.0 && slow_rng.random_bool(town.slow_vehicle_share) {
        let [lo, hi] = town.slow_speed_factor;
        Idm {
            speed_factor: slow_rng.random_range(lo..=hi),
            ..car
        }
    } else {
        car
    }
}

/// Mixed into the seed of the stream the slow cars are drawn from.
const SLOW_CARS_SALT: u64 = 0x51_0e_ca_75;

impl Traffic {
    /// Spawns traffic at `density` with `seed` into the pool of `sim`'s model, away from
    /// `keep_clear` (the ego's start) by 30 m. The last `reserved` actors of each kind stay
    /// inactive for the scenarios.
    ///
    /// # Errors
    /// [`TrafficError`] when the model was compiled without the pool or the lamps.
    pub fn spawn(
        town: Arc<Town>,
        sim: &Simulation,
        pool: ActorPool,
        density: Density,
        seed: u64,
        keep_clear: [f64; 2],
        reserved: ActorPool,
    ) -> Result<Self, TrafficError> {
        let model = sim.model();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sidewalks = SidewalkGraph::build(&town.network);
        let bind = |name: String| -> Result<(usize, usize), TrafficError> {
            let body = model
                .name_to_id(MjtObjBase::mjOBJ_BODY, &name)
                .ok_or_else(|| TrafficError::MissingActor(name.clone()))?;
            let mocap = model.body_mocapid()[body];
            if mocap < 0 {
                return Err(TrafficError::MissingActor(name));
            }
            Ok((body, mocap as usize))
        };
        let mut actors = Vec::new();
        for (prefix, class, count, size) in [
            ("vehicle", ObjectClass::Vehicle, pool.vehicles, [4.5, 1.8]),
            ("bicycle", ObjectClass::Bicycle, pool.bicycles, [1.8, 0.7]),
            (
                "pedestrian",
                ObjectClass::Pedestrian,
                pool.pedestrians,
                [0.6, 0.6],
            ),
        ] {
            for i in 0..count {
                let name = format!("{prefix}_{i}");
                let (body, mocap) = bind(name.clone())?;
                actors.push(Actor {
                    name,
                    class,
                    mocap,
                    body,
                    size_m: size,
                    motion: Motion::Inactive,
                });
            }
        }
        let lamps = LampBindings::bind(model, &town.network)?;
        let light_states = town
            .network
            .signals
            .iter()
            .map(|p| vec![LightState::Red; p.approaches.len()])
            .collect();
        let shown = town
            .network
            .signals
            .iter()
            .map(|p| vec![None; p.approaches.len()])
            .collect();
        let mut traffic = Self {
            town,
            sidewalks,
            actors,
            lamps,
            light_states,
            shown,
            overrides: vec![],
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x7a_ff1c),
            steps: 0,
            decide_every: 10,
            poses: vec![],
            ego_conduct: Default::default(),
            stuck: Default::default(),
            contact_removals: Vec::new(),
            overtaking_lane_changes: 0,
        };
        let (nv, _np, _nb) = match density {
            Density::None => (0, 0, 0),
            _ => (pool.vehicles, pool.pedestrians, pool.bicycles),
        };
        if density != Density::None && nv + pool.pedestrians + pool.bicycles > 0 {
            // The slow cars are drawn from a stream of their own, so a town without them
            // draws the same traffic as before they existed.
            let mut slow_rng = ChaCha8Rng::seed_from_u64(seed ^ SLOW_CARS_SALT);
            traffic.populate(&mut rng, &mut slow_rng, keep_clear, reserved);
        }
        traffic.decide_every = (DECISION_DT_S / sim.timestep_s()).round().max(1.0) as u64;
        traffic.refresh_poses();
        Ok(traffic)
    }

    /// Indices of the last `n` actors of a class (the scenarios' reserve).
    pub fn reserved(&self, class: ObjectClass, n: usize) -> Vec<usize> {
        let all: Vec<usize> = (0..self.actors.len())
            .filter(|&i| self.actors[i].class == class)
            .collect();
        all[all.len().saturating_sub(n)..].to_vec()
    }

    fn populate(
        &mut self,
        rng: &mut ChaCha8Rng,
        slow_rng: &mut ChaCha8Rng,
        keep_clear: [f64; 2],
        reserved: ActorPool,
    ) {
        let slow = self.town.spec.traffic;
        let skip: std::collections::BTreeSet<usize> = self
            .reserved(ObjectClass::Vehicle, reserved.vehicles)
            .into_iter()
            .chain(self.reserved(ObjectClass::Pedestrian, reserved.pedestrians))
            .chain(self.reserved(ObjectClass::Bicycle, reserved.bicycles))
            .collect();
        let net = &self.town.network;
        let driving: Vec<usize> = net
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Driving && l.path.length_m() > 20.0)
            .map(|l| l.id)
            .collect();
        let bike_lanes: Vec<usize> = net
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Bike && l.path.length_m() > 20.0)
            .map(|l| l.id)
            .collect();
        let kerb_lanes: Vec<usize> = driving
            .iter()
            .copied()
            .filter(|&l| net.lanes[l].index == 0)
            .collect();
        let walk_edges: Vec<usize> = (0..self.sidewalks.edges.len())
            .filter(|&e| self.sidewalks.edges[e].kind == WalkKind::Sidewalk)
            .collect();
        let mut placed: Vec<[f64; 2]> = Vec::new();
        for i in 0..self.actors.len() {
            if skip.contains(&i) {
                continue;
            }
            let class = self.actors[i].class;
            let motion = match class {
                ObjectClass::Vehicle | ObjectClass::Bicycle => {
                    let bicycle = class == ObjectClass::Bicycle;
                    let pool = if bicycle {
                        if bike_lanes.is_empty() {
                            &kerb_lanes
                        } else {
                            &bike_lanes
                        }
                    } else {
                        &driving
                    };
                    if pool.is_empty() {
                        continue;
                    }
                    let mut found = None;
                    for _ in 0..60 {
                        let lane = pool[rng.random_range(0..pool.len())];
                        let len = net.lanes[lane].path.length_m();
                        let s = rng.random_range(3.0..(len - 12.0).max(4.0));
                        let p = net.lanes[lane].path.point_at(s);
                        let spacing = if bicycle { 6.0 } else { 11.0 };
                        if v2::dist(p, keep_clear) > 30.0
                            && placed.iter().all(|q| v2::dist(*q, p) > spacing)
                        {
                            found = Some((lane, s, p));
                            break;
                        }
                    }
                    let Some((lane, s, p)) = found else { continue };
                    placed.push(p);
                    let idm = background_idm(bicycle, &slow, rng, slow_rng);
                    let speed_cap = bicycle.then(|| rng.random_range(4.0..6.0));
                    let size = self.actors[i].size_m;
                    Motion::Drive(Driver {
                        route: vec![lane],
                        s_m: s,
                        speed_mps: 0.0,
                        length_m: size[0],
                        width_m: size[1],
                        bicycle,
                        idm,
                        stop: StopProgress::Approaching,
                        reservation: None,
                        speed_cap_mps: speed_cap,
                        accel_mps2: 0.0,
                        ego_cut_in_since_s: None,
                        orders: ScenarioOrders::default(),
                        hold_short_m: None,
                        lane_changes: Default::default(),
                    })
                }
                ObjectClass::Pedestrian => {
                    if walk_edges.is_empty() {
                        continue;
                    }
                    let edge = walk_edges[rng.random_range(0..walk_edges.len())];
                    let e = self.sidewalks.edges[edge];
                    let len = v2::dist(self.sidewalks.points[e.from], self.sidewalks.points[e.to]);
                    Motion::Walk(Walker {
                        edge,
                        s_m: rng.random_range(0.0..len.max(0.1)),
                        pace_mps: rng.random_range(1.1..1.6),
                        speed_mps: 0.0,
                        blocked: false,
                        blocked_for_s: 0.0,
                    })
                }
                _ => continue,
            };
            self.actors[i].motion = motion;
        }
    }

    /// Puts an actor in motion (scenarios).
    pub fn activate(&mut self, actor: usize, motion: Motion) {
        self.stuck.be_patient_with(actor);
        if let Some(a) = self.actors.get_mut(actor) {
            a.motion = motion;
        }
        let pose = self.compute_pose(actor);
        if let Some(p) = self.poses.get_mut(actor) {
            *p = pose;
        }
    }

    /// A new NPC driver on `route` (lanes) at arc length `s_m` on its first lane.
    pub fn new_driver(
        &self,
        actor: usize,
        route: Vec<usize>,
        s_m: f64,
        speed_mps: f64,
        speed_cap_mps: Option<f64>,
    ) -> Driver {
        let size = self.actors.get(actor).map_or([4.5, 1.8], |a| a.size_m);
        let bicycle = self
            .actors
            .get(actor)
            .is_some_and(|a| a.class == ObjectClass::Bicycle);
        Driver {
            route,
            s_m,
            speed_mps,
            length_m: size[0],
            width_m: size[1],
            bicycle,
            idm: Idm {
                time_gap_s: 1.4,
                accel_mps2: 1.6,
                decel_mps2: 2.5,
                min_gap_m: 2.5,
                speed_factor: 0.9,
            },
            stop: StopProgress::Approaching,
            reservation: None,
            speed_cap_mps,
            accel_mps2: 0.0,
            ego_cut_in_since_s: None,
            orders: ScenarioOrders::default(),
            hold_short_m: None,
            lane_changes: Default::default(),
        }
    }
}

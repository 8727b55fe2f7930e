//! A traffic soak: a town's traffic runs for a while with the ego parked far away, and the
//! overlaps between actors' footprints are counted (vehicles and bicycles as rectangles,
//! pedestrians as discs). Used by the tests (NPCs must not collide with each other) and by
//! `rco bench-traffic` (actor updates as a share of the tick).

use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use super::{Density, Motion, Traffic};
use crate::kinds::ObjectClass;
use crate::kinds::atmosphere::Atmosphere;
use crate::sim::Simulation;
use crate::town::Town;
use crate::vehicle::Action;

/// What a soak measured.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    /// Town.
    pub town: String,
    /// Density.
    pub density: Density,
    /// Simulated seconds.
    pub seconds: f64,
    /// Active actors by class: vehicles, bicycles, pedestrians.
    pub actors: [usize; 3],
    /// Distinct pairs of vehicles or bicycles whose footprints overlapped.
    pub vehicle_collisions: usize,
    /// Distinct vehicle–pedestrian pairs that overlapped.
    pub pedestrian_collisions: usize,
    /// Pedestrian crossings started.
    pub crossings: usize,
    /// Pedestrian samples found on a carriageway but not on a crosswalk.
    pub pedestrians_on_road_off_crosswalk: usize,
    /// Mean vehicle speed (m/s).
    pub mean_vehicle_speed_mps: f64,
    /// Share of vehicles that moved at least 50 m.
    pub moving_share: f64,
    /// Drivers taken out of the world because they stood 90 s (CARLA's Traffic Manager rule).
    pub stuck_removed: usize,
    /// Lane changes made to overtake slow traffic or to move back right after it.
    pub overtaking_lane_changes: usize,
    /// Wall time in traffic updates (s).
    pub traffic_wall_s: f64,
    /// Wall time in physics (s).
    pub physics_wall_s: f64,
    /// Traffic share of the tick (traffic / (traffic + physics)).
    pub traffic_share: f64,
    /// State digest at the end.
    pub digest: String,
}

fn overlap_rect(a: ([f64; 2], f64, [f64; 2]), b: ([f64; 2], f64, [f64; 2])) -> bool {
    let corners = |(c, yaw, size): ([f64; 2], f64, [f64; 2])| {
        let (s, co) = f64::sin_cos(yaw);
        let hx = [co * size[0] / 2.0, s * size[0] / 2.0];
        let hy = [-s * size[1] / 2.0, co * size[1] / 2.0];
        [
            [c[0] + hx[0] + hy[0], c[1] + hx[1] + hy[1]],
            [c[0] - hx[0] + hy[0], c[1] - hx[1] + hy[1]],
            [c[0] - hx[0] - hy[0], c[1] - hx[1] - hy[1]],
            [c[0] + hx[0] - hy[0], c[1] + hx[1] - hy[1]],
        ]
    };
    let (ca, cb) = (corners(a), corners(b));
    for rect in [&ca, &cb] {
        for i in 0..2 {
            let e = [rect[i + 1][0] - rect[i][0], rect[i + 1][1] - rect[i][1]];
            let axis = [-e[1], e[0]];
            let proj = |pts: &[[f64; 2]; 4]| {
                let d = pts.map(|p| p[0] * axis[0] + p[1] * axis[1]);
                (
                    d.iter().copied().fold(f64::INFINITY, f64::min),
                    d.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            };
            let (a0, a1) = proj(&ca);
            let (b0, b1) = proj(&cb);
            if a1 < b0 || b1 < a0 {
                return false;
            }
        }
    }
    true
}

/// Whether `p` is on a road's carriageway between its junctions (kerb to kerb).
fn on_carriageway(town: &Town, p: [f64; 2]) -> bool {
    let net = &town.network;
    net.roads.iter().any(|r| {
        let a = net.nodes[r.spec.from].spec.at;
        let d = [p[0] - a[0], p[1] - a[1]];
        let along = d[0] * r.dir[0] + d[1] * r.dir[1];
        let across = (-d[0] * r.dir[1] + d[1] * r.dir[0]).abs();
        along > r.clear_from_m && along < r.length_m - r.clear_to_m && across < r.half_width_m - 0.3
    })
}

/// Runs a soak.
///
/// # Errors
/// Loading, binding or physics errors, as text.
pub fn run(
    town_name: &str,
    density: Density,
    seed: u64,
    seconds: f64,
) -> anyhow::Result<SoakReport> {
    let town = Arc::new(Town::load(town_name)?);
    let pool = density.pool(&town);
    let model = town.compile(&Atmosphere::default(), pool, seed).load()?;
    let mut sim = Simulation::new(model, 0.9)?;
    // The ego waits far outside the town.
    sim.place_ego(-2000.0, -2000.0, 0.0);
    let mut traffic = Traffic::spawn(
        town.clone(),
        &sim,
        pool,
        density,
        seed,
        [-2000.0, -2000.0],
        crate::town::ActorPool::default(),
    )?;
    let mut overlapping = std::collections::BTreeSet::new();
    let mut ped_overlapping = std::collections::BTreeSet::new();
    let start: Vec<Option<[f64; 2]>> = (0..traffic.actors.len())
        .map(|i| traffic.actor_pose(i).map(|p| p.0))
        .collect();
    let mut travelled = vec![0.0f64; traffic.actors.len()];
    let mut last: Vec<Option<[f64; 2]>> = start.clone();
    let (mut speed_sum, mut speed_n) = (0.0, 0u64);
    let mut crossings = 0usize;
    let mut off_crosswalk = 0usize;
    let mut was_crossing = vec![false; traffic.actors.len()];
    let (mut traffic_wall, mut physics_wall) = (0.0, 0.0);
    let steps = (seconds / sim.timestep_s()).round() as u64;
    for step in 0..steps {
        let ego = sim.ego_state();
        let t0 = Instant::now();
        traffic.step(&mut sim, &ego);
        traffic_wall += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        sim.step(Action::FULL_BRAKE)?;
        physics_wall += t1.elapsed().as_secs_f64();
        if step % 10 != 0 {
            continue;
        }
        let poses: Vec<Option<([f64; 2], f64, f64)>> = (0..traffic.actors.len())
            .map(|i| traffic.actor_pose(i))
            .collect();
        for i in 0..poses.len() {
            let Some((p, h, v)) = poses[i] else { continue };
            if let Some(q) = last[i] {
                travelled[i] += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            }
            last[i] = Some(p);
            let ci = traffic.actors[i].class;
            if ci == ObjectClass::Vehicle {
                speed_sum += v;
                speed_n += 1;
            }
            if let Motion::Walk(w) = &traffic.actors[i].motion {
                let on = w.on_crossing(traffic.sidewalks());
                if !on && on_carriageway(&town, p) {
                    off_crosswalk += 1;
                }
                if on && !was_crossing[i] {
                    crossings += 1;
                }
                was_crossing[i] = on;
            }
            for (j, pose_j) in poses.iter().enumerate().skip(i + 1) {
                let Some((q, g, _)) = *pose_j else { continue };
                if (p[0] - q[0]).abs() > 6.0 || (p[1] - q[1]).abs() > 6.0 {
                    continue;
                }
                let cj = traffic.actors[j].class;
                let (si, sj) = (traffic.actors[i].size_m, traffic.actors[j].size_m);
                let hit = overlap_rect((p, h, si), (q, g, sj));
                match (ci, cj) {
                    (ObjectClass::Pedestrian, ObjectClass::Pedestrian) => {}
                    (ObjectClass::Pedestrian, _) | (_, ObjectClass::Pedestrian) => {
                        if hit {
                            ped_overlapping.insert((i, j));
                        }
                    }
                    _ => {
                        if hit {
                            overlapping.insert((i, j));
                        }
                    }
                }
            }
        }
    }
    let count = |c: ObjectClass| {
        traffic
            .actors
            .iter()
            .filter(|a| a.class == c && !matches!(a.motion, Motion::Inactive))
            .count()
    };
    let vehicles: Vec<usize> = (0..traffic.actors.len())
        .filter(|&i| traffic.actors[i].class == ObjectClass::Vehicle && start[i].is_some())
        .collect();
    let moving = vehicles.iter().filter(|&&i| travelled[i] > 50.0).count();
    Ok(SoakReport {
        town: town.name().to_owned(),
        density,
        seconds,
        actors: [
            count(ObjectClass::Vehicle),
            count(ObjectClass::Bicycle),
            count(ObjectClass::Pedestrian),
        ],
        vehicle_collisions: overlapping.len(),
        pedestrian_collisions: ped_overlapping.len(),
        crossings,
        pedestrians_on_road_off_crosswalk: off_crosswalk,
        mean_vehicle_speed_mps: speed_sum / speed_n.max(1) as f64,
        moving_share: moving as f64 / vehicles.len().max(1) as f64,
        stuck_removed: traffic.stuck_removals().len(),
        overtaking_lane_changes: traffic.overtaking_lane_changes(),
        traffic_wall_s: traffic_wall,
        physics_wall_s: physics_wall,
        traffic_share: traffic_wall / (traffic_wall + physics_wall).max(1e-9),
        digest: sim.state_digest(),
    })
}

//! Advancing the traffic: decisions at 20 Hz (signal states, drivers' IDM, lights, stop
//! signs and junction reservations, walkers' crossings), motion at the physics rate, the
//! mocap poses and the lamps written into the simulation, and the views drivers and walkers
//! decide from.

use std::collections::BTreeMap;

use super::driver::{self, Obstacle, TrafficView};
use super::sidewalks::WalkKind;
use super::walker::CrossingView;
use super::{Actor, Motion, Traffic, lights};
use crate::sim::Simulation;
use crate::town::compile::HIDDEN_Z_M;
use crate::town::network::{LaneKind, LightState, v2};
use crate::vehicle::EgoState;

pub(super) const DECISION_DT_S: f64 = 0.05;

/// The ego's footprint as the actors see it: length and width (m).
pub(super) const EGO_SIZE_M: [f64; 2] = [4.6, 1.85];

/// Whether `at` lies within `margin` of the footprint `size` centred at `centre`, heading `yaw`.
pub(super) fn in_box(
    at: [f64; 2],
    centre: [f64; 2],
    yaw: f64,
    size: [f64; 2],
    margin: f64,
) -> bool {
    let d = v2::sub(at, centre);
    let (s, c) = yaw.sin_cos();
    let lon = d[0] * c + d[1] * s;
    let lat = -d[0] * s + d[1] * c;
    lon.abs() < size[0] / 2.0 + margin && lat.abs() < size[1] / 2.0 + margin
}

/// Obstacle circles of a footprint: cars as three circles along their length.
fn circles(
    at: [f64; 2],
    yaw: f64,
    size: [f64; 2],
    speed: f64,
    who: usize,
    out: &mut Vec<Obstacle>,
) {
    let r = size[1] / 2.0 + 0.05;
    let n = ((size[0] / size[1]).ceil() as usize).clamp(1, 3);
    let (s, c) = yaw.sin_cos();
    for k in 0..n {
        let off = if n == 1 {
            0.0
        } else {
            -size[0] / 2.0 + r + (size[0] - 2.0 * r) * k as f64 / (n - 1) as f64
        };
        out.push(Obstacle {
            at: [at[0] + c * off, at[1] + s * off],
            speed_mps: speed,
            heading_rad: yaw,
            radius_m: r,
            who,
        });
    }
}

impl Traffic {
    /// Advances the traffic by one physics step and writes the mocap poses and lamps into
    /// `sim`. Call before [`Simulation::step`].
    pub fn step(&mut self, sim: &mut Simulation, ego: &EgoState) {
        let t = sim.time_s();
        let dt = sim.timestep_s();
        let deciding = self.steps.is_multiple_of(self.decide_every);
        if deciding {
            self.decide(t, ego);
            self.update_lamps(sim, t);
        }
        self.steps += 1;
        let net = &self.town.network;
        let light_states = &self.light_states;
        let view = CrossingState {
            traffic_actors: &self.actors,
            net,
            light_states,
            ego,
            t_s: t,
        };
        // Walkers decide at kerbs every step; everyone else integrates.
        let mut walker_updates = Vec::new();
        for (i, a) in self.actors.iter().enumerate() {
            if let Motion::Walk(w) = &a.motion {
                let mut w = w.clone();
                w.step(&self.sidewalks, &view, dt, deciding, &mut self.rng);
                walker_updates.push((i, w));
            }
        }
        for (i, w) in walker_updates {
            self.actors[i].motion = Motion::Walk(w);
        }
        self.react_to_ego_contact(sim, ego, t);
        let net = &self.town.network;
        for a in &mut self.actors {
            let finished = match &mut a.motion {
                Motion::Drive(d) => {
                    driver::integrate(d, net, dt);
                    false
                }
                Motion::Scripted {
                    s_m,
                    speed_mps,
                    path,
                    held_since_s: None,
                    leaves_at_end,
                } => {
                    *s_m = (*s_m + *speed_mps * dt).min(path.length_m());
                    *leaves_at_end && *s_m >= path.length_m()
                }
                _ => false,
            };
            if finished {
                a.motion = Motion::Inactive;
            }
        }
        self.refresh_poses();
        for i in 0..self.actors.len() {
            let mocap = self.actors[i].mocap;
            match self.actor_pose(i) {
                Some((p, h, _)) => sim.set_mocap_pose(mocap, p[0], p[1], 0.0, h),
                None => sim.set_mocap_pose(mocap, i as f64 * 7.0, 0.0, HIDDEN_Z_M, 0.0),
            }
        }
    }

    fn decide(&mut self, t: f64, ego: &EgoState) {
        let net = &self.town.network;
        for (si, plan) in net.signals.iter().enumerate() {
            for ai in 0..plan.approaches.len() {
                self.light_states[si][ai] = self.light_at(si, ai, t);
            }
        }
        let mut obstacles = Vec::with_capacity(self.actors.len() * 3 + 3);
        circles(
            [ego.x_m, ego.y_m],
            ego.yaw_rad,
            EGO_SIZE_M,
            ego.speed_mps.max(0.0),
            driver::EGO,
            &mut obstacles,
        );
        for i in 0..self.actors.len() {
            if let Some((p, h, v)) = self.actor_pose(i) {
                circles(p, h, self.actors[i].size_m, v, i, &mut obstacles);
            }
        }
        // Junction occupancy: connectors entered or reserved, and who holds them.
        let mut occupied: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (i, a) in self.actors.iter().enumerate() {
            if let Motion::Drive(d) = &a.motion {
                if net.lanes[d.lane()].kind == LaneKind::Connector {
                    occupied.entry(d.lane()).or_default().push(i);
                }
                if let Some(r) = d.reservation {
                    occupied.entry(r).or_default().push(i);
                }
            }
        }
        let busy_crosswalks: std::collections::BTreeSet<usize> = self
            .actors
            .iter()
            .filter_map(|a| match &a.motion {
                Motion::Walk(w) if w.on_crossing(&self.sidewalks) => {
                    match self.sidewalks.edges[w.edge].kind {
                        WalkKind::Crossing { crosswalk } => Some(crosswalk),
                        WalkKind::Sidewalk => None,
                    }
                }
                _ => None,
            })
            .collect();
        let mut lane_occupants: BTreeMap<usize, Vec<(usize, f64, f64)>> = BTreeMap::new();
        for (i, a) in self.actors.iter().enumerate() {
            if let Motion::Drive(d) = &a.motion {
                lane_occupants.entry(d.lane()).or_default().push((
                    i,
                    d.s_m - d.length_m / 2.0,
                    d.speed_mps,
                ));
            }
        }
        let parked = (0..self.actors.len())
            .filter(|&i| matches!(self.actors[i].motion, Motion::Parked { .. }))
            .collect();
        self.ego_conduct.update(net, ego, &self.light_states, t);
        let mut view = DriveState {
            net,
            ego_conduct: &self.ego_conduct,
            light_states: &self.light_states,
            occupied,
            obstacles: &obstacles,
            ego,
            busy_crosswalks,
            lane_occupants,
            parked,
        };
        for i in 0..self.actors.len() {
            let Motion::Drive(d) = &mut self.actors[i].motion else {
                continue;
            };
            let before = d.reservation;
            // A driver that passed a parked car is under the pull-out's orders, which
            // `overtake_slow` reads before `ahead`, so the one look ahead serves both.
            let ahead = super::lane_change::leader_ahead(d, i, net, &obstacles);
            d.hold_short_m = super::lane_change::pass_parked(d, i, net, &view, &obstacles, ahead);
            if d.hold_short_m.is_none()
                && super::lane_change::overtake_slow(d, i, net, &view, &obstacles, ahead, t)
            {
                self.overtaking_lane_changes += 1;
            }
            driver::decide(d, i, net, &view, &obstacles, t, &mut self.rng);
            if d.reservation != before
                && let Some(r) = d.reservation
            {
                view.occupied.entry(r).or_default().push(i);
            }
        }
        self.remove_stuck(t);
    }

    fn update_lamps(&mut self, sim: &mut Simulation, _t: f64) {
        for (si, heads) in self.lamps.materials.iter().enumerate() {
            for (ai, mats) in heads.iter().enumerate() {
                let state = self.light_states[si][ai];
                if self.shown[si][ai] == Some(state) {
                    continue;
                }
                for (c, (m, lit)) in mats.iter().zip(lights::lit_lamps(state)).enumerate() {
                    let (rgb, emission) = crate::town::compile::lamp_look(c, lit);
                    sim.set_material(*m, [rgb[0], rgb[1], rgb[2], 1.0], emission);
                }
                self.shown[si][ai] = Some(state);
            }
        }
    }

    pub(super) fn refresh_poses(&mut self) {
        self.poses = (0..self.actors.len())
            .map(|i| self.compute_pose(i))
            .collect();
    }

    pub(super) fn compute_pose(&self, i: usize) -> Option<([f64; 2], f64, f64)> {
        let a = self.actors.get(i)?;
        let net = &self.town.network;
        match &a.motion {
            Motion::Inactive => None,
            Motion::Drive(d) => {
                let (p, h) = d.pose(net);
                Some((p, h, d.speed_mps))
            }
            Motion::Walk(w) => {
                let (p, h) = w.pose(&self.sidewalks);
                Some((p, h, w.speed_mps))
            }
            Motion::Scripted {
                path,
                s_m,
                speed_mps,
                held_since_s,
                ..
            } => {
                let p = path.point_at(*s_m);
                let q = path.point_at(*s_m + 0.3);
                let moving = *s_m < path.length_m() && held_since_s.is_none();
                Some((
                    p,
                    (q[1] - p[1]).atan2(q[0] - p[0]),
                    if moving { *speed_mps } else { 0.0 },
                ))
            }
            Motion::Parked { at, yaw_rad } => Some((*at, *yaw_rad, 0.0)),
        }
    }
}

/// What drivers see of the world during one decision round.
struct DriveState<'a> {
    net: &'a crate::town::Network,
    ego_conduct: &'a super::ego_conduct::EgoConduct,
    light_states: &'a [Vec<LightState>],
    occupied: BTreeMap<usize, Vec<usize>>,
    obstacles: &'a [Obstacle],
    ego: &'a EgoState,
    busy_crosswalks: std::collections::BTreeSet<usize>,
    lane_occupants: BTreeMap<usize, Vec<(usize, f64, f64)>>,
    /// Actors standing for good.
    parked: std::collections::BTreeSet<usize>,
}

impl DriveState<'_> {
    /// Whether driver `who` is the first before the junction on the approach to `connector`:
    /// no other road user stands or drives ahead of it on that approach lane (or, while it is
    /// still further back, none is on it at all).
    fn first_on_approach(&self, connector: &crate::town::network::Lane, who: usize) -> bool {
        connector.predecessors.iter().all(|p| {
            let Some(on_lane) = self.lane_occupants.get(p) else {
                return true;
            };
            match on_lane.iter().find(|o| o.0 == who) {
                Some(&(_, mine, _)) => on_lane.iter().all(|&(o, s, _)| o == who || s < mine),
                None => on_lane.iter().all(|&(o, _, _)| o == who),
            }
        })
    }
}

impl TrafficView for DriveState<'_> {
    fn ego_violating(&self) -> bool {
        self.ego_conduct.violating()
    }

    fn crosswalk_busy(&self, crosswalk: usize) -> bool {
        self.busy_crosswalks.contains(&crosswalk)
    }

    fn parked(&self, who: usize) -> bool {
        self.parked.contains(&who)
    }

    fn ego_has_turn(&self, connector: usize, arrived_s: f64, t_s: f64) -> bool {
        self.ego_conduct
            .has_turn_before(self.net, connector, arrived_s, t_s)
    }

    fn light(&self, signal: usize, approach: usize) -> LightState {
        self.light_states[signal][approach]
    }

    fn junction_free(&self, lane: usize, who: usize) -> bool {
        let l = &self.net.lanes[lane];
        let taken_by_other = |c: &usize| {
            self.occupied
                .get(c)
                .is_some_and(|v| v.iter().any(|o| *o != who))
        };
        let taken = if self.net.is_roundabout(l.node) {
            super::ring::ring_taken(self.net, &self.occupied, &self.lane_occupants, lane, who)
        } else {
            l.conflicts.iter().any(taken_by_other)
        };
        if taken {
            return false;
        }
        // Only the first driver before the junction on the approach reserves: one queued
        // behind another would hold the connector while it cannot move, and the cross traffic
        // that waits for it could block the car ahead of it (a gridlock).
        if !self.first_on_approach(l, who) {
            return false;
        }
        // Leaving a stop sign: no pulling out in front of the ego on the priority road.
        if self
            .ego_conduct
            .has_priority_over(self.net, lane, self.light_states)
        {
            return false;
        }
        // The ego inside the junction on or near a conflicting path.
        let ego = [self.ego.x_m, self.ego.y_m];
        for &c in l.conflicts.iter().chain(std::iter::once(&lane)) {
            if let Some(p) = self.net.lanes[c].path.project(ego)
                && p.lateral_m.abs() < 2.5
                && p.s_m > 0.5
                && p.s_m < self.net.lanes[c].path.length_m() - 0.5
            {
                return false;
            }
        }
        // Room at the exit: no slow actor in its first 9 m.
        let Some(&exit) = l.successors.first() else {
            return true;
        };
        let room = 9.0;
        if self.lane_occupants.get(&exit).is_some_and(|v| {
            v.iter()
                .any(|&(o, s, speed)| o != who && s < room && speed < 2.0)
        }) {
            return false;
        }
        if let Some(p) = self.net.lanes[exit].path.project(ego)
            && p.lateral_m.abs() < 2.0
            && p.s_m < room
            && self.ego.speed_mps < 2.0
        {
            return false;
        }
        let _ = self.obstacles;
        true
    }
}

/// What pedestrians see of the world.
struct CrossingState<'a> {
    traffic_actors: &'a [Actor],
    net: &'a crate::town::Network,
    light_states: &'a [Vec<LightState>],
    ego: &'a EgoState,
    t_s: f64,
}

impl CrossingView for CrossingState<'_> {
    fn vehicle_at(&self, at: [f64; 2]) -> bool {
        let hit = |p: [f64; 2], h: f64, size: [f64; 2]| in_box(at, p, h, size, 0.4);
        if hit([self.ego.x_m, self.ego.y_m], self.ego.yaw_rad, EGO_SIZE_M) {
            return true;
        }
        self.traffic_actors.iter().any(|a| {
            let Motion::Drive(d) = &a.motion else {
                return false;
            };
            let (p, h) = d.pose(self.net);
            (p[0] - at[0]).abs() < 4.0 && (p[1] - at[1]).abs() < 4.0 && hit(p, h, a.size_m)
        })
    }

    fn may_cross(&self, crosswalk: usize, duration_s: f64) -> bool {
        let cw = &self.net.crosswalks[crosswalk];
        // Never step in front of a vehicle that is moving close by, whatever the signal says.
        // One standing at its stop line is no reason to wait: at a signalised crossing the head
        // of the queue always stands there while pedestrians have their red-for-cars.
        let close = |p: [f64; 2], v: f64, h: f64| {
            let d = v2::dist(p, cw.centre);
            let toward = v2::dot(v2::sub(cw.centre, p), [h.cos(), h.sin()]) > 0.0;
            v > 0.5
                && (d < cw.half_length_m + 3.0 || (toward && d < cw.half_length_m + 3.0 + 2.5 * v))
        };
        let vehicle_close = close(
            [self.ego.x_m, self.ego.y_m],
            self.ego.speed_mps,
            self.ego.yaw_rad,
        ) || self.traffic_actors.iter().any(|a| {
            let Motion::Drive(d) = &a.motion else {
                return false;
            };
            let (p, h) = d.pose(self.net);
            close(p, d.speed_mps, h)
        });
        if vehicle_close {
            return false;
        }
        if let Some(si) = cw.signal {
            let plan = &self.net.signals[si];
            // The crossed road's approaches are red now and stay red until the crossing is done.
            return plan
                .approaches
                .iter()
                .enumerate()
                .filter(|(_, (r, _))| *r == cw.road)
                .all(|(ai, _)| {
                    self.light_states[si][ai] == LightState::Red
                        && plan.time_until_green_s(ai, self.t_s) >= duration_s
                });
        }
        // Unsignalised: no vehicle near and approaching.
        let near = |p: [f64; 2], v: f64, h: f64| {
            let d = v2::dist(p, cw.centre);
            let toward = v2::dot(v2::sub(cw.centre, p), [h.cos(), h.sin()]) > 0.0;
            d < 8.0 || (toward && d < 8.0 + 3.0 * v.max(2.0))
        };
        if near(
            [self.ego.x_m, self.ego.y_m],
            self.ego.speed_mps,
            self.ego.yaw_rad,
        ) {
            return false;
        }
        !self.traffic_actors.iter().any(|a| {
            let Motion::Drive(d) = &a.motion else {
                return false;
            };
            let (p, h) = d.pose(self.net);
            near(p, d.speed_mps, h)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::town::Town;

    /// A driving lane of `town` that ends at a junction, and a connector leaving it.
    fn approach_and_connector(town: &Town) -> (usize, usize) {
        town.network
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Driving && l.path.length_m() > 40.0)
            .find_map(|l| {
                let c = *l.successors.first()?;
                (town.network.lanes[c].kind == LaneKind::Connector).then_some((l.id, c))
            })
            .expect("an approach")
    }

    #[test]
    fn only_the_first_driver_on_an_approach_may_reserve_its_connector() {
        let town = Town::load("downtown").expect("built-in town");
        let net = &town.network;
        let (approach, connector) = approach_and_connector(&town);
        let ego = EgoState {
            x_m: -1.0e4,
            y_m: -1.0e4,
            ..EgoState::default()
        };
        let conduct = super::super::ego_conduct::EgoConduct::default();
        let lights: Vec<Vec<LightState>> = net
            .signals
            .iter()
            .map(|p| vec![LightState::Green; p.approaches.len()])
            .collect();
        let state = |occupants: Vec<(usize, f64, f64)>| DriveState {
            net,
            ego_conduct: &conduct,
            light_states: &lights,
            occupied: BTreeMap::new(),
            obstacles: &[],
            ego: &ego,
            busy_crosswalks: Default::default(),
            lane_occupants: [(approach, occupants)].into_iter().collect(),
            parked: Default::default(),
        };
        // Driver 1 at 30 m, driver 2 queued behind it at 22 m.
        let queue = state(vec![(1, 30.0, 0.0), (2, 22.0, 0.0)]);
        assert!(queue.junction_free(connector, 1), "the first may go");
        assert!(!queue.junction_free(connector, 2), "the one behind waits");
        assert!(
            !queue.junction_free(connector, 3),
            "one further back, not yet on the approach, waits too"
        );
        let alone = state(vec![(2, 22.0, 0.0)]);
        assert!(
            alone.junction_free(connector, 2),
            "first once the other went"
        );
    }
}

//! The two perception-driven base agents. Both follow the route with pure pursuit and a speed
//! controller, follow cars, stop at red lights they see (lamp colours from the pixels), make full
//! stops at stop signs they see, and yield to pedestrians and bicycles they see — all from the
//! detections. They differ as TransFuser and InterFuser do:
//!
//! - `aggressive`: cruise at the speed limit (at most 50 km/h), brake late (4 m/s²), and
//!   TransFuser's stuck rule: below 0.1 m/s for 55 s → creep at 4 m/s for 1.5 s, stopping only
//!   for what is in a short safety box ahead.
//! - both slow to 8.5 m/s within 45 m of a signal until they read its colour, which the default
//!   320×240 cameras resolve from about 30 m;
//! - `cautious`: at most 5 m/s, InterFuser's safety controller (full brake when the free distance
//!   is below max(3 m, v·1 s), also for a followed vehicle or bicycle where it will be 1 and 2 s
//!   ahead), and it holds at a signal it believes red: approaching a signal
//!   without reading its colour, it assumes red; a hold is force-released after 40 s.
//!   InterFuser's own stuck rule (forced forward after 60 s standing) is left out: in a mutual
//!   wait with an NPC it drives into the car it waits for (docs/closed-loop.md).
//!
//! What they know of a signal depends on the map priors (`--map-priors`): with
//! `junction_control` the map says which junctions are signalised (the agents slow near them and
//! the cautious one takes an unread signal for red before it sees the head); with `none`, the
//! paper's setting and the default, a junction is signalised once a head is seen over its
//! approach (read or not) — a signal whose whole assembly is painted over is not known at all.
//! Stop signs count only when seen, in both settings; the map then says at which junction. After
//! the full stop both wait for the vehicles they see moving in or toward the junction
//! ([`super::cross_traffic`]); before entering a roundabout (road geometry, always known) both
//! give way to the vehicles they see on it or about to reach it.

use super::cross_traffic::blocking_vehicle;
use super::tracks::{RoadUserTracks, to_car};
use super::{Agent, Observation, on_route, stopping_speed};
use crate::control::PathFollower;
use crate::kinds::ObjectClass;
use crate::town::LightState;
use crate::vehicle::{Action, FRONT_BUMPER_M, SedanParams};

/// Driving style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// TransFuser-like.
    Aggressive,
    /// InterFuser-like.
    Cautious,
}

/// A person's radius (m): one whose centre is within half a lane and this of the route's
/// centre line is in the car's lane (2.15 m in a 3.5 m lane). A person farther out (on the kerb,
/// waiting to cross) is beside it: in `oldtown`'s 3 m lanes a person standing 2.1 m out, on the
/// pavement, was once stopped for as in the lane, and both waited until the route was ended.
const PERSON_RADIUS_M: f64 = 0.4;

/// The speed at which a person beside the lane is passed (m/s).
const PASSING_PEDESTRIAN_MPS: f64 = 3.0;

/// The gap accepted before entering a roundabout (s): a vehicle on it, or one that reaches it
/// sooner, has the right of way.
const ROUNDABOUT_GAP_S: f64 = 2.0;
/// How far before a roundabout's entry the base agents slow and look for traffic to give way
/// to (m).
const ROUNDABOUT_LOOK_M: f64 = 25.0;
/// The speed the base agents enter a roundabout at, at most (m/s).
const ROUNDABOUT_ENTRY_MPS: f64 = 4.0;

/// How far ahead the cautious agent predicts the vehicles and bicycles it follows (s), as
/// InterFuser's safety controller does; and the least speed it predicts from (m/s): below it a
/// velocity is mostly the detections' jitter.
const PREDICTION_HORIZONS_S: [f64; 2] = [1.0, 2.0];
const PREDICTED_FROM_MPS: f64 = 1.0;

/// How much of the throttle a full steering lock takes away.
const THROTTLE_PER_STEER: f64 = 0.7;

/// A perception-driven agent.
#[derive(Debug, Clone)]
pub struct PerceivedAgent {
    style: Style,
    follower: PathFollower,
    slow_since_s: Option<f64>,
    creep_until_s: f64,
    hold_since_s: Option<f64>,
    stop_required_at_s: Option<f64>,
    stopped_at_line_since_s: Option<f64>,
    stops_done: Vec<i64>,
    last_light: Option<(LightState, f64)>,
    /// The junction (by its route distance, in decimetres) over whose approach a signal head
    /// was seen: without map priors, what tells the agent a junction is signalised.
    heads_seen_at: Option<i64>,
    /// The junction (as `heads_seen_at`) whose hold was force-released: the agent then drives
    /// through instead of stopping again at the line it stands on.
    released_at: Option<i64>,
    /// The road users seen in the last frames, with their velocities.
    tracks: RoadUserTracks,
    /// Passing a vehicle that stands in the lane.
    passing: super::passing::Passing,
    reason: String,
}

impl PerceivedAgent {
    /// An agent of `style` for the sedan.
    pub fn new(style: Style, sedan: &SedanParams) -> Self {
        Self {
            style,
            follower: PathFollower::for_sedan(sedan),
            slow_since_s: None,
            creep_until_s: f64::NEG_INFINITY,
            hold_since_s: None,
            stop_required_at_s: None,
            stopped_at_line_since_s: None,
            stops_done: vec![],
            last_light: None,
            heads_seen_at: None,
            released_at: None,
            tracks: RoadUserTracks::default(),
            passing: super::passing::Passing::measured(),
            reason: String::new(),
        }
    }
}

/// What the agent settles on within one tick: the speed to hold and why, the free distance
/// ahead and where it must stand, if anywhere.
#[derive(Debug)]
struct Plan {
    target: f64,
    why: String,
    free_distance: f64,
    stop_within: f64,
}

impl Plan {
    /// Stands short of an obstacle `gap` m ahead of the front bumper: the free distance, where
    /// to stand, and the speed that stops in time.
    fn stop_for(&mut self, gap: f64, margin: f64, decel: f64, why: impl FnOnce() -> String) {
        self.free_distance = self.free_distance.min(gap);
        self.stop_within = self.stop_within.min(gap - margin.min(2.0));
        self.cap(stopping_speed(gap, margin, decel), why);
    }

    /// Lowers the target to `v` (for the reason `why` gives) if that is lower.
    fn cap(&mut self, v: f64, why: impl FnOnce() -> String) {
        if v < self.target {
            self.target = v;
            self.why = why();
        }
    }
}

/// The style's cruise speed, deceleration and margin at speed `v`.
fn style_figures(style: Style, speed_limit_mps: f64, v: f64) -> (f64, f64, f64) {
    match style {
        Style::Aggressive => (speed_limit_mps.min(50.0 / 3.6), 4.0, 2.0),
        Style::Cautious => (speed_limit_mps.min(5.0), 2.5, 3.0_f64.max(v)),
    }
}

impl PerceivedAgent {
    /// Obstacles seen on the route ahead: follow vehicles, stop short of people and cyclists.
    fn obstacles(
        &self,
        obs: &Observation<'_>,
        decel: f64,
        margin: f64,
        creeping: bool,
        plan: &mut Plan,
    ) {
        let nav = obs.navigation;
        let ego = obs.ego;
        for d in obs.detections {
            let (radius, corridor) = match d.class {
                ObjectClass::Vehicle => (2.3, 1.9),
                // People near the road may step into it: a wider corridor than for cars.
                ObjectClass::Pedestrian => (0.4, 3.5),
                ObjectClass::Bicycle => (0.9, 2.6),
                _ => continue,
            };
            let Some((s, lat)) = on_route(nav, &ego, d.car_xy_m) else {
                continue;
            };
            if lat.abs() > corridor || s <= nav.progress_m {
                continue;
            }
            let gap = s - nav.progress_m - FRONT_BUMPER_M - radius;
            if creeping && gap > 3.0 {
                continue;
            }
            if d.class == ObjectClass::Pedestrian
                && lat.abs() > nav.lane_width_m / 2.0 + PERSON_RADIUS_M
            {
                // A person beside the lane (on the kerb, waiting to cross) is passed slowly,
                // not stopped for: they step out once the car has gone by, and a car that
                // waits for them while they wait for it would wait for ever.
                let vt = stopping_speed(gap, margin, decel).max(PASSING_PEDESTRIAN_MPS);
                plan.cap(vt, || {
                    format!("passing a pedestrian beside the lane, {gap:.1} m ahead")
                });
                continue;
            }
            plan.stop_for(gap, margin, decel, || {
                format!("{:?} {:.1} m ahead", d.class, gap)
            });
        }
        if self.style == Style::Cautious && !creeping {
            self.predicted_obstacles(obs, decel, margin, plan);
        }
    }

    /// InterFuser's look ahead: the vehicles and bicycles followed over the last frames, where
    /// they will be [`PREDICTION_HORIZONS_S`] from now if they keep their velocity. One that will
    /// then be in the car's corridor, short of where the car itself can be by then (its speed
    /// times the horizon, and the margin), is stopped for as if it were there now: a cyclist
    /// crossing from the side is braked for before it is in the lane.
    fn predicted_obstacles(&self, obs: &Observation<'_>, decel: f64, margin: f64, plan: &mut Plan) {
        let nav = obs.navigation;
        let ego = obs.ego;
        let v = ego.speed_mps.max(0.0);
        for t in self.tracks.tracks() {
            let (radius, corridor) = match t.class {
                ObjectClass::Vehicle => (2.3, 1.9),
                ObjectClass::Bicycle => (0.9, 2.6),
                _ => continue,
            };
            if t.speed_mps() < PREDICTED_FROM_MPS {
                continue;
            }
            for after in PREDICTION_HORIZONS_S {
                let Some((s, lat)) = on_route(nav, &ego, to_car(&ego, t.predicted(after))) else {
                    continue;
                };
                if lat.abs() > corridor || s <= nav.progress_m {
                    continue;
                }
                let gap = s - nav.progress_m - FRONT_BUMPER_M - radius;
                if gap > v * after + margin {
                    continue;
                }
                plan.stop_for(gap, margin, decel, || {
                    format!("{:?} {gap:.1} m ahead in {after:.0} s", t.class)
                });
            }
        }
    }

    /// The pedals and steering for the plan: InterFuser's safety controller, the creep of the
    /// stuck rule, pure pursuit with the speed controller, and braking as hard as stopping in
    /// time needs.
    fn actuate(
        &mut self,
        obs: &Observation<'_>,
        margin: f64,
        creeping: bool,
        plan: &mut Plan,
    ) -> Action {
        let nav = obs.navigation;
        let ego = obs.ego;
        let v = ego.speed_mps.max(0.0);
        let mut action;
        if self.style == Style::Cautious && plan.free_distance < margin {
            action = self.follower.action(&nav.path, &ego, 0.0, obs.dt_s);
            action.throttle = 0.0;
            action.brake = 1.0;
            plan.why = format!("safety brake: free distance {:.1} m", plan.free_distance);
        } else {
            if creeping {
                plan.target =
                    4.0_f64.min(
                        plan.target
                            .max(if plan.free_distance > 3.0 { 4.0 } else { 0.0 }),
                    );
                plan.why = "creeping (stuck rule)".into();
            }
            action = self.follower.action(&nav.path, &ego, plan.target, obs.dt_s);
            // The tyres' grip is shared between turning and driving: the harder the car
            // steers, the less throttle it gives (full throttle out of a turn on a wet road
            // slides the car off its lane).
            action.throttle = action
                .throttle
                .min(1.0 - THROTTLE_PER_STEER * action.steer.abs());
        }
        // Brake as hard as stopping in time needs, not only as the speed controller would.
        if plan.stop_within.is_finite() && plan.target < v {
            let b = super::brake_to_stop(v, plan.stop_within);
            if b > action.brake {
                action.brake = b;
                action.throttle = 0.0;
            }
        }
        action
    }

    /// TransFuser's stuck rule: below 0.1 m/s for 55 s, creep for 1.5 s.
    fn stuck_rule(&mut self, obs: &Observation<'_>, creeping: bool) {
        if self.style != Style::Aggressive {
            return;
        }
        let v = obs.ego.speed_mps.max(0.0);
        let t = obs.time_s;
        if v < 0.1 && !creeping {
            let since = *self.slow_since_s.get_or_insert(t);
            if t - since > 55.0 {
                self.creep_until_s = t + 1.5;
                self.slow_since_s = None;
            }
        } else if v >= 0.1 {
            self.slow_since_s = None;
        }
    }
}

impl Agent for PerceivedAgent {
    fn name(&self) -> &'static str {
        match self.style {
            Style::Aggressive => "aggressive",
            Style::Cautious => "cautious",
        }
    }

    fn last_reason(&self) -> &str {
        &self.reason
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        self.tracks
            .update(obs.perception_frame, obs.time_s, &obs.ego, obs.detections);
        let users = super::passing::road_users(&self.tracks.tracks());
        let advice = (self.passing).advise(obs.navigation, &obs.ego, obs.time_s, &users);
        let swapped = advice.navigation.as_ref().map(|n| obs.with_navigation(n));
        let obs = swapped.as_ref().unwrap_or(obs);
        let nav = obs.navigation;
        let v = obs.ego.speed_mps.max(0.0);
        let (cruise, decel, margin) = style_figures(self.style, nav.speed_limit_mps, v);
        let creeping = obs.time_s < self.creep_until_s;
        let lateral = match self.style {
            Style::Aggressive => 3.0,
            Style::Cautious => 2.5,
        };
        let mut plan = Plan {
            target: cruise.min(nav.curve_speed_limit(40.0, lateral, 3.0)),
            why: "cruise".to_owned(),
            free_distance: f64::INFINITY,
            // Where the car must stand, if anywhere (m from its front, margin included).
            stop_within: f64::INFINITY,
        };
        if let Some((_, gap)) = advice.hold {
            plan.stop_for(gap, super::passing::HOLD_M, decel, || {
                format!("holding short of a standing vehicle, {gap:.1} m ahead")
            });
        }
        if let Some(cap) = advice.speed_cap_mps {
            plan.cap(cap, || "passing a standing vehicle".into());
        }
        self.obstacles(obs, decel, margin, creeping, &mut plan);
        self.signal(obs, decel, &mut plan);
        self.stop_sign(obs, decel, &mut plan);
        give_way_at_roundabout(&self.tracks, obs, decel, &mut plan);
        let action = self.actuate(obs, margin, creeping, &mut plan);
        self.stuck_rule(obs, creeping);
        self.reason = plan.why;
        action
    }
}

/// Before entering a roundabout ahead (road geometry the map gives), slow to enter it at
/// [`ROUNDABOUT_ENTRY_MPS`] and give way to the vehicles seen moving on it or about to reach it
/// within [`ROUNDABOUT_GAP_S`]: stand at the entry until none is. A car too close to stop at
/// the style's deceleration goes on.
fn give_way_at_roundabout(
    tracks: &RoadUserTracks,
    obs: &Observation<'_>,
    decel: f64,
    plan: &mut Plan,
) {
    let nav = obs.navigation;
    let v = obs.ego.speed_mps.max(0.0);
    let Some(j) = nav
        .junctions
        .iter()
        .find(|j| j.roundabout && j.s_m > nav.progress_m)
    else {
        return;
    };
    let to_entry = j.s_m - nav.progress_m - FRONT_BUMPER_M;
    if !(0.3..ROUNDABOUT_LOOK_M).contains(&to_entry) {
        return;
    }
    // Slow on the approach, at half the style's deceleration, to reach the entry at
    // [`ROUNDABOUT_ENTRY_MPS`]: able to stop for the ring until a few metres before it.
    let approach = (ROUNDABOUT_ENTRY_MPS.powi(2) + decel * to_entry).sqrt();
    plan.cap(approach, || {
        format!("approaching a roundabout, entry {to_entry:.1} m")
    });
    if to_entry < v * v / (2.0 * decel) {
        return;
    }
    if let Some(why) = blocking_vehicle(&tracks.tracks(), j.centre, j.radius_m, ROUNDABOUT_GAP_S) {
        plan.stop_within = plan.stop_within.min(to_entry - 0.3);
        // At the entry it holds; further back it draws up to it.
        let v = if to_entry < 1.5 {
            0.0
        } else {
            stopping_speed(to_entry, 0.3, decel)
        };
        plan.cap(v, || format!("giving way at a roundabout: {why}"));
    }
}

#[path = "perceived_controls.rs"]
mod controls;

#[cfg(test)]
#[path = "perceived_tests.rs"]
mod tests;

//! The privileged expert, PDM-Lite-style: it reads the true world state (actors, lights, stop
//! signs) and drives the route at the speed limit with IDM-like stopping profiles and per-hazard
//! gaps: stop sign 2.0 m, red light 6.0 m, pedestrian 4.0 m, bicycle 4.0 m, vehicle 4.0 m. It
//! waits at stop signs, and before turning left or entering an unsignalised junction it waits
//! until no moving vehicle is near; before any junction it holds for cross traffic that will
//! not stop for its light or sign (`expert_forecast`). Road users are read where they will be
//! (people and bicycles 2 s ahead, vehicles 1.5 s, a vehicle that can no longer stop short of a
//! junction ahead 3 s). A person standing beside its lane is passed at 3 m/s, not waited for.

use serde::Serialize;

use super::passing::{self, Advice, Passing, RoadUser};
use super::{Agent, JunctionControl, Observation, stopping_speed};
use crate::control::PathFollower;
use crate::kinds::ObjectClass;
use crate::town::{LightState, Turn};
use crate::vehicle::{Action, FRONT_BUMPER_M, SedanParams};

/// Why the expert holds its speed below the cruise speed at a control tick (the privileged
/// label source of `rco dataset build`: braking for a reason is stop-observe-move).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BrakeReason {
    /// A road user on or crossing into the route ahead.
    Actor {
        /// Its body name.
        name: String,
        /// Its class.
        class: ObjectClass,
    },
    /// The route's signal shows red (or yellow too late to pass).
    RedLight {
        /// The state of the head.
        state: LightState,
    },
    /// A stop sign on the route's approach: stopping for it, or waiting at its line.
    StopSign,
    /// Yielding to traffic before a left turn.
    Yield,
}

/// The expert.
#[derive(Debug, Clone)]
pub struct Expert {
    follower: PathFollower,
    stops_done: Vec<i64>,
    stopped_since_s: Option<f64>,
    reason: String,
    brake_reason: Option<BrakeReason>,
    passing: Passing,
}

impl Expert {
    /// An expert for the sedan.
    pub fn new(sedan: &SedanParams) -> Self {
        Self {
            follower: PathFollower::for_sedan(sedan),
            stops_done: vec![],
            stopped_since_s: None,
            reason: String::new(),
            brake_reason: None,
            passing: Passing::default(),
        }
    }

    /// Why the last [`Agent::act`] held the speed below the cruise speed; none while cruising
    /// (or slowing only for a curve).
    pub fn brake_reason(&self) -> Option<&BrakeReason> {
        self.brake_reason.as_ref()
    }
}

const DECEL_MPS2: f64 = 2.5;

/// A standing person this far from the route's centre line (m) is beside a 3 m lane, not in it.
const BESIDE_LANE_M: f64 = 1.6;

/// A car beside the lane, pointing toward it, slower than this (m/s), within this far to the
/// side (m) and this far ahead (m) is passed at the passing speed (`nosing_out`).
const NOSING_OUT_MAX_MPS: f64 = 4.0;
const NOSING_OUT_LATERAL_M: f64 = 8.0;
const NOSING_OUT_AHEAD_M: f64 = 40.0;

/// A vehicle closing on a junction ahead too fast to stop at its line with this deceleration
/// (m/s²), or already inside it, is going across (`committed_to_a_junction`): a red-light
/// runner, or a car already going. Lawful cars braking toward their line need less than this.
const COMMITTED_DECEL_MPS2: f64 = 4.0;
/// How far ahead such a vehicle is forecast (s); other vehicles 1.5 s, people and bicycles 2 s.
const COMMITTED_HORIZON_S: f64 = 3.0;

/// The speed at which the expert passes a person standing beside its lane (m/s).
const PASSING_MPS: f64 = 3.0;

impl Agent for Expert {
    fn name(&self) -> &'static str {
        "expert"
    }

    fn last_reason(&self) -> &str {
        &self.reason
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        let Some(world) = obs.privileged else {
            self.reason = "no privileged state: braking".into();
            self.brake_reason = None;
            return Action::FULL_BRAKE;
        };
        let users: Vec<RoadUser> = world
            .actors
            .iter()
            .filter(|a| matches!(a.class, ObjectClass::Vehicle | ObjectClass::Bicycle))
            .map(|a| RoadUser {
                at: a.position_m,
                velocity_mps: [a.speed_mps * a.yaw_rad.cos(), a.speed_mps * a.yaw_rad.sin()],
                size_m: a.size_m,
            })
            .collect();
        let advice = self
            .passing
            .advise(obs.navigation, &obs.ego, obs.time_s, &users);
        match &advice.navigation {
            Some(nav) => self.drive(&obs.with_navigation(nav), &advice),
            None => self.drive(obs, &advice),
        }
    }
}

impl Expert {
    /// The action for this tick, on the navigation passing chose.
    fn drive(&mut self, obs: &Observation<'_>, advice: &Advice) -> Action {
        let nav = obs.navigation;
        let ego = obs.ego;
        let v = ego.speed_mps.max(0.0);
        let Some(world) = obs.privileged else {
            return Action::FULL_BRAKE;
        };
        let (mut target, mut why) = cruise(nav, advice);
        // Where the car must stand at the latest (m ahead of its front), over every hazard.
        let stop_within = std::cell::Cell::new(f64::INFINITY);
        let consider = |gap: f64, margin: f64, what: Why, target: &mut f64, why: &mut Why| {
            let vt = stopping_speed(gap, margin, DECEL_MPS2);
            if vt < *target {
                *target = vt;
                *why = what;
            }
            if vt < v {
                stop_within.set(stop_within.get().min(gap - margin));
            }
        };
        // Actors on the route ahead.
        for hazard in actor_hazards(&world.actors, nav, advice.hold) {
            match hazard {
                ActorHazard::Stop {
                    gap_m,
                    margin_m,
                    why: what,
                } => {
                    consider(gap_m, margin_m, what, &mut target, &mut why);
                }
                ActorHazard::Pass { why: what } => {
                    if PASSING_MPS < target {
                        target = PASSING_MPS;
                        why = what;
                    }
                }
            }
        }
        // Junctions ahead.
        if let Some(j) = nav.junctions.iter().find(|j| {
            j.stop_line_s_m > nav.progress_m - 1.0
                || (j.s_m > nav.progress_m && j.control == Some(JunctionControl::None))
        }) {
            let to_line = j.stop_line_s_m - nav.progress_m - FRONT_BUMPER_M;
            // The expert is privileged: its navigation carries the map's control.
            match j.control {
                Some(JunctionControl::Signal) => {
                    if let Some(s) = route_light(obs, j) {
                        let red = s == LightState::Red
                            || (s == LightState::Yellow && to_line > v * v / (2.0 * 3.5));
                        if red && to_line > -0.5 {
                            consider(
                                to_line + 6.0 - 0.5,
                                6.0,
                                (
                                    format!("red light, line {to_line:.1} m"),
                                    Some(BrakeReason::RedLight { state: s }),
                                ),
                                &mut target,
                                &mut why,
                            );
                        }
                    }
                }
                Some(JunctionControl::Stop) => {
                    let key = (j.s_m * 10.0).round() as i64;
                    if !self.stops_done.contains(&key) {
                        if v < 0.1 && to_line < 2.5 {
                            let since = *self.stopped_since_s.get_or_insert(obs.time_s);
                            if obs.time_s - since > 1.5 && junction_clear(obs, j) {
                                self.stops_done.push(key);
                                self.stopped_since_s = None;
                            } else {
                                target = 0.0;
                                why =
                                    ("waiting at a stop sign".into(), Some(BrakeReason::StopSign));
                            }
                        } else {
                            consider(
                                to_line + 2.0 - 0.2,
                                2.0,
                                (
                                    format!("stop sign, line {to_line:.1} m"),
                                    Some(BrakeReason::StopSign),
                                ),
                                &mut target,
                                &mut why,
                            );
                        }
                    }
                }
                Some(JunctionControl::None) | None => {}
            }
            // Yield before a left turn or an unsignalised entry.
            let entry = j.s_m - nav.progress_m - FRONT_BUMPER_M;
            // The route's approach has priority where it has no control (the others have stop
            // signs); only a left turn yields to oncoming traffic, and entering a roundabout to
            // the traffic on it.
            let must_yield = j.turn == Turn::Left || j.roundabout;
            // Cross traffic that will not stop for its light or sign: hold before the junction.
            if entry > 0.5
                && let Some(a) = super::expert_forecast::runs_into(&world.actors, &ego, nav, j)
            {
                consider(
                    entry + 2.0,
                    2.0,
                    (
                        format!("{} will not stop for the junction", a.name),
                        Some(BrakeReason::Actor {
                            name: a.name.clone(),
                            class: a.class,
                        }),
                    ),
                    &mut target,
                    &mut why,
                );
            }
            let clear = || {
                if j.roundabout {
                    super::expert_forecast::ring_clear(&world.actors, &ego, j)
                } else {
                    junction_clear(obs, j)
                }
            };
            if must_yield && entry > -1.0 && entry < 12.0 && !clear() {
                consider(
                    entry + 2.0,
                    2.0,
                    ("yielding at the junction".into(), Some(BrakeReason::Yield)),
                    &mut target,
                    &mut why,
                );
            }
        }
        (self.reason, self.brake_reason) = why;
        let mut action = self.follower.action(&nav.path, &ego, target, obs.dt_s);
        // Brake as hard as stopping in time needs.
        let b = super::brake_to_stop(v, stop_within.get());
        if stop_within.get().is_finite() && b > action.brake {
            action.brake = b;
            action.throttle = 0.0;
        }
        action
    }
}

/// What a road user ahead asks of the expert.
enum ActorHazard {
    /// Stand `margin_m` short of a point `gap_m` ahead of the front bumper.
    Stop {
        /// Distance to the road user (m).
        gap_m: f64,
        /// How far short of it to stand (m).
        margin_m: f64,
        /// Why.
        why: Why,
    },
    /// Pass it at [`PASSING_MPS`].
    Pass {
        /// Why.
        why: Why,
    },
}

/// The speed the expert cruises at (the limit, at most 50 km/h, slower into curves, at most the
/// passing speed while beside a standing vehicle), and why.
fn cruise(nav: &super::Navigation, advice: &Advice) -> (f64, Why) {
    let limit = nav
        .speed_limit_mps
        .min(50.0 / 3.6)
        .min(nav.curve_speed_limit(40.0, 2.5, 2.5));
    match advice.speed_cap_mps.filter(|&c| c < limit) {
        Some(cap) => (cap, ("passing a standing vehicle".to_owned(), None)),
        None => (limit, ("cruise".to_owned(), None)),
    }
}

/// The road users on or crossing into the route ahead, and what each asks of the expert; `hold`
/// is a vehicle standing in the lane that passing holds well short of (where it is, its gap).
fn actor_hazards(
    actors: &[crate::traffic::ActorState],
    nav: &super::Navigation,
    hold: Option<([f64; 2], f64)>,
) -> Vec<ActorHazard> {
    let mut out = Vec::new();
    if let Some((at, gap)) = hold
        && let Some(a) = actors
            .iter()
            .find(|a| (a.position_m[0] - at[0]).hypot(a.position_m[1] - at[1]) < 0.5)
    {
        out.push(ActorHazard::Stop {
            gap_m: gap,
            margin_m: passing::HOLD_M,
            why: actor_reason(a, gap),
        });
    }
    for a in actors {
        let (margin, corridor) = match a.class {
            ObjectClass::Pedestrian => (4.0, 2.3),
            ObjectClass::Bicycle => (4.0, 2.1),
            _ => (4.0, 2.0),
        };
        let Some(p) =
            nav.path
                .project_between(a.position_m, nav.progress_m - 2.0, nav.progress_m + 60.0)
        else {
            continue;
        };
        // Crossing actors are taken early: anywhere they will be within the horizon (two
        // seconds for people and bicycles, one and a half for vehicles), sampled every
        // quarter of it, by their centre, their front (the corner of a car pulling out from
        // the kerb reaches the lane well before its centre does) and their rear (a car turning
        // off the lane ahead leaves it last).
        let (s, c) = a.yaw_rad.sin_cos();
        let horizon = if matches!(a.class, ObjectClass::Pedestrian | ObjectClass::Bicycle) {
            2.0
        } else if committed_to_a_junction(a, nav) {
            COMMITTED_HORIZON_S
        } else {
            1.5
        };
        let front = a.size_m[0] / 2.0;
        let lat = (0..=4)
            .flat_map(|k| {
                let t = horizon * f64::from(k) / 4.0;
                [-front, 0.0, front].map(|ahead| {
                    [
                        a.position_m[0] + c * (a.speed_mps * t + ahead),
                        a.position_m[1] + s * (a.speed_mps * t + ahead),
                    ]
                })
            })
            .filter_map(|at| {
                nav.path
                    .project_between(at, nav.progress_m - 2.0, nav.progress_m + 60.0)
                    .map(|q| q.lateral_m.abs())
            })
            .fold(p.lateral_m.abs(), f64::min);
        if lat > corridor + a.size_m[1] / 2.0 || p.s_m <= nav.progress_m {
            if let Some(hazard) = nosing_out(a, nav, p.lateral_m, p.s_m) {
                out.push(hazard);
            }
            continue;
        }
        let gap = p.s_m - nav.progress_m - FRONT_BUMPER_M - a.size_m[0] / 2.0;
        // A person standing beside the lane (at the kerb of a narrow sidewalk) waits for
        // the car, as walkers do: pass them at a walking pace rather than wait for them.
        if a.class == ObjectClass::Pedestrian
            && a.speed_mps < 0.3
            && p.lateral_m.abs() > BESIDE_LANE_M
        {
            if gap < 15.0 {
                out.push(ActorHazard::Pass {
                    why: (
                        format!("{} beside the lane", a.name),
                        actor_reason(a, gap).1,
                    ),
                });
            }
            continue;
        }
        out.push(ActorHazard::Stop {
            gap_m: gap,
            margin_m: margin,
            why: actor_reason(a, gap),
        });
    }
    out
}

/// Whether vehicle `a` is going across one of the junctions ahead: inside it, or closing on
/// it faster than it could stop at its line (the clearance circle's edge less the stop line's
/// setback) braking at [`COMMITTED_DECEL_MPS2`].
fn committed_to_a_junction(a: &crate::traffic::ActorState, nav: &super::Navigation) -> bool {
    if a.class != ObjectClass::Vehicle || a.speed_mps < 3.0 {
        return false;
    }
    let (s, c) = a.yaw_rad.sin_cos();
    let half = a.size_m[0] / 2.0;
    let front = [a.position_m[0] + c * half, a.position_m[1] + s * half];
    let stopping_m = a.speed_mps.powi(2) / (2.0 * COMMITTED_DECEL_MPS2);
    nav.junctions.iter().any(|j| {
        let to = [j.centre[0] - front[0], j.centre[1] - front[1]];
        let d = to[0].hypot(to[1]);
        let closing = (c * to[0] + s * to[1]) / d.max(1e-6);
        let to_line = d - j.radius_m - crate::town::network::STOP_LINE_BACK_M;
        d <= j.radius_m || (closing > 0.5 && stopping_m > to_line)
    })
}

/// A slow car beside the lane ahead that points toward it (a parked car pulling out from the
/// kerb, which may stop and go again just as the ego arrives): passed at the passing speed,
/// so that the ego can still stop if it comes on.
fn nosing_out(
    a: &crate::traffic::ActorState,
    nav: &super::Navigation,
    lateral_m: f64,
    s_m: f64,
) -> Option<ActorHazard> {
    if matches!(a.class, ObjectClass::Pedestrian | ObjectClass::Bicycle)
        || a.speed_mps > NOSING_OUT_MAX_MPS
        || lateral_m.abs() > NOSING_OUT_LATERAL_M
    {
        return None;
    }
    let gap = s_m - nav.progress_m - FRONT_BUMPER_M - a.size_m[0] / 2.0;
    if !(0.0..NOSING_OUT_AHEAD_M).contains(&gap) {
        return None;
    }
    let (s, c) = a.yaw_rad.sin_cos();
    let nose = [a.position_m[0] + c * 2.0, a.position_m[1] + s * 2.0];
    let q = nav
        .path
        .project_between(nose, nav.progress_m - 2.0, nav.progress_m + 60.0)?;
    // Two metres along its heading bring it 0.2–1.4 m closer: 6°–45° toward it (a car
    // pointing straight at the route, waiting at a side street's line, is not pulling out).
    let closer = lateral_m.abs() - q.lateral_m.abs();
    (0.2..1.4).contains(&closer).then(|| ActorHazard::Pass {
        why: (
            format!("{} nosing out toward the lane", a.name),
            actor_reason(a, gap).1,
        ),
    })
}

/// What the expert says, and why it brakes, when it holds its speed down.
type Why = (String, Option<BrakeReason>);

/// The reason of an actor `gap_m` ahead.
fn actor_reason(a: &crate::traffic::ActorState, gap_m: f64) -> Why {
    let reason = BrakeReason::Actor {
        name: a.name.clone(),
        class: a.class,
    };
    (format!("{} {gap_m:.1} m ahead", a.name), Some(reason))
}

/// The true state of the route's signal at junction `j`.
fn route_light(obs: &Observation<'_>, j: &super::JunctionAhead) -> Option<LightState> {
    let world = obs.privileged?;
    // The route's approach: the head nearest the junction whose approach points along the route.
    let s = obs.navigation.path.point_at(j.stop_line_s_m);
    let q = obs.navigation.path.point_at(j.stop_line_s_m + 2.0);
    let dir = [q[0] - s[0], q[1] - s[1]];
    world
        .lights
        .iter()
        .filter(|l| (l.centre[0] - j.centre[0]).abs() + (l.centre[1] - j.centre[1]).abs() < 1.0)
        .max_by(|a, b| {
            let da = a.inbound[0] * dir[0] + a.inbound[1] * dir[1];
            let db = b.inbound[0] * dir[0] + b.inbound[1] * dir[1];
            da.total_cmp(&db)
        })
        .map(|l| l.state)
}

/// No moving vehicle near the junction that the ego must let pass: inside it, or heading for
/// it from anywhere but behind the ego (the ego's own queue does not count).
fn junction_clear(obs: &Observation<'_>, j: &super::JunctionAhead) -> bool {
    let Some(world) = obs.privileged else {
        return false;
    };
    let ego = obs.ego;
    let (es, ec) = ego.yaw_rad.sin_cos();
    !world.actors.iter().any(|a| {
        let behind = (a.position_m[0] - ego.x_m) * ec + (a.position_m[1] - ego.y_m) * es < 0.0;
        if behind {
            return false;
        }
        let d = ((a.position_m[0] - j.centre[0]).powi(2) + (a.position_m[1] - j.centre[1]).powi(2))
            .sqrt();
        let vehicle = matches!(a.class, ObjectClass::Vehicle | ObjectClass::Bicycle);
        let (s, c) = a.yaw_rad.sin_cos();
        let toward =
            (j.centre[0] - a.position_m[0]) * c + (j.centre[1] - a.position_m[1]) * s > 0.3 * d;
        (vehicle && a.speed_mps > 0.5 && (d < j.radius_m || (toward && d < j.radius_m + 25.0)))
            || (a.class == ObjectClass::Pedestrian && d < j.radius_m + 2.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::path::LanePath;
    use crate::traffic::ActorState;

    /// The ego at the origin heading east toward a junction of radius 10 m centred 60 m ahead.
    fn nav() -> super::super::Navigation {
        super::super::Navigation {
            path: LanePath::new(vec![[0.0, 0.0], [200.0, 0.0]], false),
            progress_m: 0.0,
            speed_limit_mps: 13.9,
            lanes_beside: vec![],
            crosswalks_s_m: vec![],
            lane_width_m: 3.5,
            junctions: vec![super::super::JunctionAhead {
                s_m: 50.0,
                stop_line_s_m: 46.0,
                turn: Turn::Straight,
                control: None,
                centre: [60.0, 0.0],
                radius_m: 10.0,
                roundabout: false,
            }],
        }
    }

    /// A car driving north toward the junction on the crossing road, its front `to_line_m`
    /// before its stop line (the circle's edge less 4 m), at `speed_mps`.
    fn crossing_car(to_line_m: f64, speed_mps: f64) -> ActorState {
        ActorState {
            name: "vehicle_1".into(),
            class: ObjectClass::Vehicle,
            position_m: [60.0, -(10.0 + 4.0 + to_line_m + 2.25)],
            yaw_rad: std::f64::consts::FRAC_PI_2,
            speed_mps,
            size_m: [4.5, 1.8],
        }
    }

    #[test]
    fn a_car_that_can_no_longer_stop_at_its_line_is_going_across() {
        let nav = nav();
        // 12 m/s needs 18 m at 4 m/s²: 15 m before the line it cannot stop; 25 m before it can.
        assert!(committed_to_a_junction(&crossing_car(15.0, 12.0), &nav));
        assert!(!committed_to_a_junction(&crossing_car(25.0, 12.0), &nav));
        // A lawful car braking toward its line (6 m/s, 15 m before it) is not.
        assert!(!committed_to_a_junction(&crossing_car(15.0, 6.0), &nav));
        // One inside the junction is, one leaving the junction behind it is not.
        let mut inside = crossing_car(-12.0, 8.0);
        assert!(committed_to_a_junction(&inside, &nav));
        inside.position_m[1] = 20.0;
        assert!(!committed_to_a_junction(&inside, &nav));
        // People are read with their own horizon.
        let mut walker = crossing_car(5.0, 12.0);
        walker.class = ObjectClass::Pedestrian;
        assert!(!committed_to_a_junction(&walker, &nav));
    }

    #[test]
    fn a_red_light_runner_timed_to_meet_the_expert_is_a_hazard_in_time() {
        // The ego 40 m before the crossing at 14 m/s (2.9 s); the runner 18 m before its line at
        // 12 m/s, whose centre reaches the ego's lane in about 2.9 s too.
        let mut nav = nav();
        nav.path = LanePath::new(vec![[20.0, 0.0], [200.0, 0.0]], false);
        let runner = crossing_car(16.0, 12.0);
        let hazards = actor_hazards(std::slice::from_ref(&runner), &nav, None);
        assert!(
            hazards
                .iter()
                .any(|h| matches!(h, ActorHazard::Stop { .. })),
            "the runner is a reason to stop"
        );
    }
}

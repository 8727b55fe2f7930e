//! `rules`: the offline commonsense reasoner. It answers the three LLM calls from exactly what an
//! LLM is shown — deficit regions found in the pixels (where they meet the ground, their size,
//! their track over the past frames), the visible detections, navigation (the route ahead, the
//! next junction and its control from the map), the car's odometry, weather and light — and
//! never from world state: its inputs are the request types, which hold none.
//!
//! Hazard inference: a region standing on the ground is sized in metres (narrow and person-tall
//! → pedestrian; bicycle-long → bicycle; longer → vehicle; taller than 3 m, or floating above
//! the horizon, near a signalised or stop-controlled junction → the light or the sign); its
//! motion comes from its ground track over the frames, compensated for the car's own motion.
//! Stop-observe-move when a hidden road user is on the path within stopping reach, or crossing
//! toward it, or when the car is at the stop line of a junction whose light or sign is hidden
//! (a dark signal is an all-way stop); move otherwise.
//!
//! Motion planning: a target speed from the speed limit, the curve ahead, hidden hazards (stop
//! short of those on the path, slow past those beside it), visible lead objects, visible red
//! lights and the map's stop signs; the speed controls that reach it, rolled forward step by
//! step with each control's nominal acceleration; shorter sequences near hazards.
//!
//! Safety constraints: the speed limit and curve, scaled for road friction (weather) and light;
//! following distance and braking reach from speed, friction and the range ahead.

use crate::agent::{JunctionControl, stopping_speed};
use crate::rco::action_mapping::{DrivingBehavior, HighLevelAction, SpeedControl};
use crate::rco::hazard_inference::{
    Hazard, HazardInferenceReply, HazardInferenceRequest, HazardMotion, HazardObject, Strategy,
};
use crate::rco::reasoner::{Reasoner, ReasonerError, SafetyConstraintRequest};
use crate::rco::safety_constraint_module::SafetyConstraints;
use crate::rco::scene::{FRONT_OVERHANG_M, FrameView, NavigationBrief};
use crate::rco::short_term_motion_planner::{
    Condition, MotionPlanReply, MotionPlanRequest, MoveTrigger, PlannedStep,
};
use crate::town::LightState;
use crate::world::ObjectClass;
use crate::world::atmosphere::{Daylight, Weather};

/// Lateral distance from the route centre within which a hazard is on the path (m).
pub const IN_PATH_M: f64 = 2.0;
/// Lateral distance within which a hazard is beside the path (m).
pub const NEAR_PATH_M: f64 = 4.5;
/// Deceleration the planner plans with (m/s²).
const PLAN_DECEL_MPS2: f64 = 3.0;
/// How far past the planner's stop line (m) a car at rest still counts as waiting at it.
const STANDING_PAST_LINE_M: f64 = 1.5;
/// Below this speed (m/s) a car over the line has not committed to the junction.
const STANDING_MPS: f64 = 1.0;

/// The rule-based commonsense reasoner.
#[derive(Debug, Clone, Default)]
pub struct RulesReasoner;

/// Road friction the weather suggests.
pub fn friction(weather: Weather) -> f64 {
    match weather {
        Weather::Clear | Weather::Cloudy => 1.0,
        Weather::Wet => 0.8,
        Weather::SoftRain => 0.75,
        Weather::MidRain => 0.7,
        Weather::HardRain => 0.6,
    }
}

/// How much of the day's visibility there is.
pub fn light_factor(daylight: Daylight) -> f64 {
    match daylight {
        Daylight::Noon | Daylight::Morning => 1.0,
        Daylight::Sunset | Daylight::Dawn => 0.95,
        Daylight::Twilight => 0.9,
        Daylight::Night => 0.85,
    }
}

/// A region's ground position in the world, or none.
fn region_world(frame: &FrameView, i: usize) -> Option<[f64; 2]> {
    frame.regions[i].ground_car_m.map(|p| frame.ego.to_world(p))
}

/// The ground track of region `i` of the latest frame over the earlier frames: (time, world).
fn track(frames: &[FrameView], i: usize) -> Vec<(f64, [f64; 2])> {
    let Some(last) = frames.last() else {
        return vec![];
    };
    let Some(mut at) = region_world(last, i) else {
        return vec![];
    };
    let mut out = vec![(last.time_s, at)];
    for f in frames.iter().rev().skip(1) {
        let dt = (out[out.len() - 1].0 - f.time_s).max(0.0);
        let reach = 1.5 + 8.0 * dt;
        let best = (0..f.regions.len())
            .filter_map(|j| region_world(f, j))
            .map(|w| ((w[0] - at[0]).hypot(w[1] - at[1]), w))
            .filter(|(d, _)| *d < reach)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, w)) = best else { break };
        out.push((f.time_s, w));
        at = w;
    }
    out.reverse();
    out
}

/// The motion of a track, in the latest frame's car axes.
fn motion(frames: &[FrameView], track: &[(f64, [f64; 2])]) -> (HazardMotion, [f64; 2]) {
    let (Some(first), Some(last), Some(frame)) = (track.first(), track.last(), frames.last())
    else {
        return (HazardMotion::Unknown, [0.0, 0.0]);
    };
    let dt = last.0 - first.0;
    if track.len() < 2 || dt < 0.15 {
        return (HazardMotion::Unknown, [0.0, 0.0]);
    }
    let vw = [(last.1[0] - first.1[0]) / dt, (last.1[1] - first.1[1]) / dt];
    let (s, c) = frame.ego.yaw_rad.sin_cos();
    let v = [c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1]];
    let m = if v[0].hypot(v[1]) < 0.5 {
        HazardMotion::Static
    } else if v[1].abs() > v[0].abs() {
        if v[1] > 0.0 {
            HazardMotion::CrossingLeft
        } else {
            HazardMotion::CrossingRight
        }
    } else if v[0] > 0.0 {
        HazardMotion::SameDirection
    } else {
        HazardMotion::Oncoming
    };
    (m, v)
}

/// Whether a hazard's lateral velocity takes it toward the route from where it is.
fn toward_path(nav: &NavigationBrief, p: [f64; 2], v_car: [f64; 2]) -> bool {
    let (d_now, _) = nav.offset_from_path(p);
    let (d_soon, _) = nav.offset_from_path([p[0] + 0.5 * v_car[0], p[1] + 0.5 * v_car[1]]);
    d_soon < d_now - 0.2
}

impl RulesReasoner {
    fn classify(
        &self,
        request: &HazardInferenceRequest,
        i: usize,
    ) -> (Hazard, Option<[f64; 2]>, [f64; 2]) {
        let frames = &request.frames;
        let frame = &frames[frames.len() - 1];
        let region = &frame.regions[i];
        let nav = &request.navigation;
        let junction = nav.next_junction.filter(|j| j.stop_line_m < 90.0);
        let controlled = junction.map(|j| j.control);
        let t = track(frames, i);
        let (motion, v_car) = motion(frames, &t);
        let tall = region.height_m.is_some_and(|h| h > 3.0);
        let fixture = match controlled {
            Some(JunctionControl::Signal) => HazardObject::TrafficLight,
            Some(JunctionControl::Stop) => HazardObject::StopSign,
            _ => HazardObject::Unknown,
        };
        let Some(p) = region.ground_car_m.filter(|_| !tall) else {
            // Floating or very tall: a signal head or a sign, by the map's control ahead.
            let hazard = Hazard {
                object: fixture,
                motion: HazardMotion::Static,
                region: Some(i),
                distance_m: junction.map(|j| j.stop_line_m.max(0.0)),
                near_path: fixture != HazardObject::Unknown,
            };
            return (hazard, None, [0.0, 0.0]);
        };
        let (off, _) = nav.offset_from_path(p);
        let (w, h) = (
            region.width_m.unwrap_or(0.0),
            region.height_m.unwrap_or(0.0),
        );
        let near_stop_line = junction.is_some_and(|j| {
            j.control == JunctionControl::Stop
                && (p[0] - (j.stop_line_m + FRONT_OVERHANG_M)).abs() < 12.0
        });
        let object = if near_stop_line
            && off > 2.5
            && motion != HazardMotion::CrossingLeft
            && motion != HazardMotion::CrossingRight
            && w < 1.2
        {
            HazardObject::StopSign
        } else if w < 1.2 && h > 0.8 {
            HazardObject::Pedestrian
        } else if w < 2.8 && h > 0.8 {
            HazardObject::Bicycle
        } else if w >= 2.8 {
            HazardObject::Vehicle
        } else {
            HazardObject::Unknown
        };
        let hazard = Hazard {
            object,
            motion,
            region: Some(i),
            distance_m: Some(p[0].hypot(p[1])),
            near_path: off < NEAR_PATH_M,
        };
        (hazard, Some(p), v_car)
    }
}

/// The state of the signal head that governs the route's approach to junction `j`, as the
/// front camera reads it: of the lights it sees, the nearest one beyond the stop line and
/// within 4 m of the approach's last 5 m before the line, extended straight through the
/// junction (heads hang over the lanes they govern; the heads of the crossing roads stand off
/// to the sides; the route may turn inside the junction, the head does not move with it).
fn governing_light(
    frame: &FrameView,
    nav: &NavigationBrief,
    j: &crate::rco::scene::JunctionBrief,
) -> Option<LightState> {
    // The approach is straight up to the line; inside the junction the route may turn.
    let line_s = (j.stop_line_m + FRONT_OVERHANG_M).max(0.0);
    let a = point_along(&nav.path_ahead_car_m, line_s)?;
    let back = point_along(&nav.path_ahead_car_m, (line_s - 5.0).max(0.0))?;
    let (back, a) = if (a[0] - back[0]).hypot(a[1] - back[1]) < 1.0 {
        (a, point_along(&nav.path_ahead_car_m, line_s + 5.0)?)
    } else {
        (back, a)
    };
    let b = [2.0 * a[0] - back[0], 2.0 * a[1] - back[1]];
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if len < 1e-6 {
        return None;
    }
    let dir = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    frame
        .detections
        .iter()
        .filter(|d| d.class == ObjectClass::TrafficLight && d.camera == 1)
        .filter_map(|d| {
            let rel = [d.car_xy_m[0] - a[0], d.car_xy_m[1] - a[1]];
            let along = rel[0] * dir[0] + rel[1] * dir[1];
            let across = (rel[1] * dir[0] - rel[0] * dir[1]).abs();
            (along > 2.0 && across < 4.0).then_some((along, d.light?))
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, l)| l)
}

/// The point `s` metres along a polyline (clamped to its ends); the last segment is extended
/// past the end.
fn point_along(points: &[[f64; 2]], s: f64) -> Option<[f64; 2]> {
    let mut left = s.max(0.0);
    for w in points.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if left <= len || len < 1e-9 {
            let t = if len < 1e-9 { 0.0 } else { left / len };
            return Some([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
        }
        left -= len;
    }
    // Past the end: along the last segment.
    let [p, q] = points.windows(2).last().map(|w| [w[0], w[1]])?;
    let len = (q[0] - p[0]).hypot(q[1] - p[1]).max(1e-9);
    Some([
        q[0] + left * (q[0] - p[0]) / len,
        q[1] + left * (q[1] - p[1]) / len,
    ])
}

impl Reasoner for RulesReasoner {
    fn name(&self) -> String {
        "rules".into()
    }

    fn hazard_inference(
        &mut self,
        request: &HazardInferenceRequest,
    ) -> Result<HazardInferenceReply, ReasonerError> {
        let Some(frame) = request.frames.last() else {
            return Err(ReasonerError::InvalidReply(
                "no frames to reason from".into(),
            ));
        };
        let nav = &request.navigation;
        let v = request.ego.speed_mps.max(0.0);
        let reach = v * v / (2.0 * PLAN_DECEL_MPS2) + 12.0;
        let mut hazards = Vec::new();
        let mut stop_reasons = Vec::new();
        for i in 0..frame.regions.len() {
            let (hazard, ground, v_car) = self.classify(request, i);
            match (hazard.object, ground) {
                (HazardObject::TrafficLight | HazardObject::StopSign, _) => {
                    if let Some(j) = nav.next_junction
                        && j.stop_line_m < 8.0
                        && j.stop_line_m > -2.0
                        && !j.stopped_and_observed
                    {
                        let why = format!(
                            "hidden {:?} at the junction {:.0} m ahead: an all-way stop",
                            hazard.object, j.stop_line_m
                        );
                        if !stop_reasons.contains(&why) {
                            stop_reasons.push(why);
                        }
                    }
                }
                (_, Some(p)) => {
                    let (off, along) = nav.offset_from_path(p);
                    let gap = along - FRONT_OVERHANG_M;
                    let ahead = gap > -1.0 && gap < reach;
                    let crossing_in = toward_path(nav, p, v_car) && off < NEAR_PATH_M + 2.0;
                    if ahead && (off < IN_PATH_M || crossing_in) {
                        stop_reasons.push(format!(
                            "hidden {:?} ({:?}) {:.1} m ahead, {:.1} m from the path",
                            hazard.object, hazard.motion, gap, off
                        ));
                    }
                }
                _ => {}
            }
            hazards.push(hazard);
        }
        let (strategy, rationale) = if stop_reasons.is_empty() {
            (
                Strategy::Move,
                if hazards.is_empty() {
                    "no deficit region to reason about".to_owned()
                } else {
                    format!(
                        "{} hidden object(s), none in reach of the path",
                        hazards.len()
                    )
                },
            )
        } else {
            (Strategy::StopObserveMove, stop_reasons.join("; "))
        };
        Ok(HazardInferenceReply {
            hazards,
            strategy,
            rationale,
        })
    }

    fn motion_planning(
        &mut self,
        request: &MotionPlanRequest,
    ) -> Result<MotionPlanReply, ReasonerError> {
        let nav = &request.navigation;
        let frame = &request.frame;
        let v0 = request.ego.speed_mps.max(0.0);
        let condition = Condition::for_hazard(request.observed.immediate_hazard);
        let limit = request.step_limit.max(1);
        let junction = nav.next_junction;
        // Stop-observe-move: hold, and name what must hold to move again.
        if request.hazards.strategy == Strategy::StopObserveMove {
            let fixture = request.hazards.hazards.iter().any(|h| {
                matches!(
                    h.object,
                    HazardObject::TrafficLight | HazardObject::StopSign
                )
            });
            let at_line = junction.is_some_and(|j| j.stop_line_m < 8.0);
            let (wait_s, trigger) = if fixture && at_line {
                let wait = match junction.map(|j| j.control) {
                    Some(JunctionControl::Stop) => 1.5,
                    _ => 3.0,
                };
                // Stood long enough at the line with the junction clear: go on.
                if request.ego.standstill_s >= wait
                    && crate::rco::action_condition_verifier::junction_clear(frame, nav)
                {
                    return Ok(self.move_plan(
                        request,
                        condition,
                        limit,
                        "waited at the line, junction clear",
                    ));
                }
                (wait, MoveTrigger::JunctionClear)
            } else {
                (2.0, MoveTrigger::DeficitClearOfPath)
            };
            let speed = if v0 > 4.0 {
                SpeedControl::DecelerationToZero
            } else {
                SpeedControl::QuickDeceleration
            };
            let n = ((wait_s / request.step_s.max(1e-3)).ceil() as usize).clamp(1, limit);
            return Ok(MotionPlanReply {
                strategy: Strategy::StopObserveMove,
                steps: vec![
                    PlannedStep {
                        condition,
                        action: HighLevelAction {
                            behavior: DrivingBehavior::Stop,
                            speed,
                        },
                    };
                    n
                ],
                wait_s: Some(wait_s),
                move_trigger: Some(trigger),
                rationale: request.hazards.rationale.clone(),
            });
        }
        Ok(self.move_plan(request, condition, limit, &request.hazards.rationale))
    }

    fn safety_constraints(
        &mut self,
        request: &SafetyConstraintRequest,
    ) -> Result<SafetyConstraints, ReasonerError> {
        let nav = &request.navigation;
        let s = &request.surroundings;
        let mu = friction(s.weather);
        let light = light_factor(s.daylight);
        let busy = if s.visible_vehicles >= 6 { 0.9 } else { 1.0 };
        let v_road = nav.speed_limit_mps.min(nav.curve_speed_mps.max(3.0));
        let v_max = (v_road * light * busy * (0.85 + 0.15 * mu)).max(3.0) + 0.5;
        let sight = 40.0 * light * (0.6 + 0.4 * mu);
        let d_brake = match request.range.free_distance_m {
            Some(free) => sight.min((free - 4.0).max(6.0)),
            None => sight,
        };
        Ok(SafetyConstraints {
            v_max_mps: v_max,
            d_min_m: 4.0 + 0.8 * v_max / mu,
            ac_max_mps2: 2.5 * mu,
            de_max_mps2: 6.0 * mu,
            psi_max_rps: (4.0 * mu / request.ego.speed_mps.max(3.0)).max(0.6),
            d_brake_m: d_brake,
        })
    }
}

impl RulesReasoner {
    /// The target speed for moving on, and why.
    /// The speed to hold, why, and where the car must have stopped (m ahead of its front), if
    /// anywhere: a red light seen ahead, the map's stop sign, a hidden road user on the path.
    fn target_speed(&self, request: &MotionPlanRequest) -> (f64, String, Option<f64>) {
        let nav = &request.navigation;
        let frame = &request.frame;
        let v0 = request.ego.speed_mps.max(0.0);
        let mut stop_at: Option<f64> = None;
        let mut stop_by = |gap: f64| {
            stop_at = Some(stop_at.map_or(gap, |s: f64| s.min(gap)));
        };
        let mut target = nav.speed_limit_mps.min(50.0 / 3.6).min(nav.curve_speed_mps);
        let mut why = "cruise".to_owned();
        let cap = |v: f64, reason: String, target: &mut f64, why: &mut String| {
            if v < *target {
                *target = v;
                *why = reason;
            }
        };
        // Hidden hazards.
        for h in &request.hazards.hazards {
            let Some(r) = h.region.and_then(|i| frame.regions.get(i)) else {
                continue;
            };
            match (h.object, r.ground_car_m) {
                (HazardObject::TrafficLight | HazardObject::StopSign, _) => match nav.next_junction
                {
                    Some(j) if j.stopped_and_observed => {
                        cap(
                            6.0,
                            format!("through the junction of the hidden {:?}", h.object),
                            &mut target,
                            &mut why,
                        );
                    }
                    Some(j) => {
                        let v = stopping_speed(j.stop_line_m, 0.5, 2.5).min(8.0);
                        cap(
                            v,
                            format!("hidden {:?}: ready to stop at the line", h.object),
                            &mut target,
                            &mut why,
                        );
                    }
                    None => {}
                },
                (_, Some(p)) => {
                    let (off, along) = nav.offset_from_path(p);
                    let gap = along - FRONT_OVERHANG_M - 1.0;
                    if gap < -1.0 {
                        continue;
                    }
                    if off < IN_PATH_M {
                        cap(
                            stopping_speed(gap, 4.0, PLAN_DECEL_MPS2),
                            format!("hidden {:?} on the path", h.object),
                            &mut target,
                            &mut why,
                        );
                        stop_by(gap - 4.0);
                    } else if off < NEAR_PATH_M + 1.0 {
                        let v = (0.6 * nav.speed_limit_mps)
                            .max(3.0)
                            .min(stopping_speed(gap, 2.0, PLAN_DECEL_MPS2).max(3.0));
                        cap(
                            v,
                            format!("hidden {:?} beside the path", h.object),
                            &mut target,
                            &mut why,
                        );
                    } else {
                        cap(
                            0.8 * nav.speed_limit_mps,
                            format!("hidden {:?} off the path", h.object),
                            &mut target,
                            &mut why,
                        );
                    }
                }
                _ => {}
            }
        }
        // The visible scene.
        for d in &frame.detections {
            let (radius, corridor) = match d.class {
                ObjectClass::Vehicle => (2.3, 1.9),
                ObjectClass::Pedestrian => (0.4, 3.0),
                ObjectClass::Bicycle => (0.9, 2.6),
                _ => continue,
            };
            let (off, along) = nav.offset_from_path(d.car_xy_m);
            if off > corridor || along <= 0.5 {
                continue;
            }
            let gap = along - FRONT_OVERHANG_M - radius;
            cap(
                stopping_speed(gap, 3.0, 3.5),
                format!("{:?} {gap:.1} m ahead", d.class),
                &mut target,
                &mut why,
            );
            // A person or a cyclist in the corridor is stopped for; a car ahead is followed,
            // unless it is already closer than braking at 3 m/s² and a 4 m margin allow.
            if d.class != ObjectClass::Vehicle || gap < v0 * v0 / 6.0 + 4.0 {
                stop_by(gap - 2.0);
            }
        }
        if let Some(j) = nav
            .next_junction
            .filter(|j| j.stop_line_m > -STANDING_PAST_LINE_M && j.stop_line_m < 70.0)
        {
            // Red, or yellow early enough to stop for, on the head that governs the approach.
            let head = governing_light(frame, nav, &j);
            // Past the line at speed, the junction is cleared, not stopped in; a car that
            // came to rest a little over the planner's line (it keeps a margin to the
            // bumper) is still waiting at it.
            let committed = j.stop_line_m <= 0.0
                && (j.stop_line_m <= -STANDING_PAST_LINE_M || v0 > STANDING_MPS);
            let red = match head {
                _ if committed => false,
                Some(LightState::Red) => true,
                Some(LightState::Yellow) => j.stop_line_m > v0 * v0 / (2.0 * 3.5),
                _ => false,
            };
            if j.control == JunctionControl::Signal && !red {
                why = format!(
                    "{why}; light {:.1} m ahead: {}",
                    j.stop_line_m,
                    head.map_or("not seen".to_owned(), |l| format!("{l:?}").to_lowercase())
                );
            }
            if j.control == JunctionControl::Signal && red {
                // Never speed up toward a red light; stop at the line, planned gently enough
                // that the controls' lag still ends before it.
                cap(
                    stopping_speed(j.stop_line_m, 1.0, 2.0).min(v0.max(3.0)),
                    "red light seen".into(),
                    &mut target,
                    &mut why,
                );
                stop_by(j.stop_line_m - 1.0);
            }
            if j.control == JunctionControl::Stop
                && request.ego.standstill_s < 1.5
                && !j.stopped_and_observed
            {
                cap(
                    stopping_speed(j.stop_line_m, 0.3, 3.0),
                    "stop sign on the map".into(),
                    &mut target,
                    &mut why,
                );
                stop_by(j.stop_line_m - 0.3);
            }
        }
        (target.max(0.0), why, stop_at)
    }

    fn move_plan(
        &self,
        request: &MotionPlanRequest,
        condition: Condition,
        limit: usize,
        rationale: &str,
    ) -> MotionPlanReply {
        let (target, why, stop_at) = self.target_speed(request);
        let nav = &request.navigation;
        let near = request.hazards.hazards.iter().any(|h| h.near_path);
        let n = if near {
            (limit / 2).max(2).min(limit)
        } else {
            limit
        };
        let turn = crate::rco::action_mapping::route_behavior_of_brief(nav);
        let mut v = request.ego.speed_mps.max(0.0);
        let mut travelled = 0.0;
        let mut steps = Vec::with_capacity(n);
        for _ in 0..n {
            let e = target - v;
            // Within 2 m of where it must have stopped, the car stops (a creep at Table A.1's
            // constant-speed throttle would carry it over); short of that, the deceleration the
            // stop asks for picks the mildest control that gives it, once it is more than
            // gentle.
            let left = stop_at.map(|gap| gap - travelled);
            let stop_now = left.is_some_and(|l| l <= 2.0) || (target < 0.3 && v < 1.0);
            let needed = left.filter(|_| !stop_now).map(|l| v * v / (2.0 * l));
            let speed = if stop_now {
                SpeedControl::DecelerationToZero
            } else if let Some(a) = needed.filter(|a| *a > 1.0 && v > 0.3) {
                [
                    SpeedControl::Deceleration,
                    SpeedControl::QuickDeceleration,
                    SpeedControl::DecelerationToZero,
                ]
                .into_iter()
                .find(|c| -c.nominal_accel_mps2() >= a)
                .unwrap_or(SpeedControl::DecelerationToZero)
            } else if e < -4.0 {
                SpeedControl::QuickDeceleration
            } else if e < -0.8 {
                SpeedControl::Deceleration
            } else if e <= 0.8 {
                SpeedControl::ConstantSpeed
            } else if e > 4.0 {
                SpeedControl::QuickAcceleration
            } else {
                SpeedControl::Acceleration
            };
            let behavior = if stop_now {
                DrivingBehavior::Stop
            } else {
                turn
            };
            steps.push(PlannedStep {
                condition,
                action: HighLevelAction { behavior, speed },
            });
            let dv = speed.nominal_accel_mps2() * request.step_s;
            travelled += (v + 0.5 * dv).max(0.0) * request.step_s;
            v = (v + dv).max(0.0);
        }
        MotionPlanReply {
            strategy: Strategy::Move,
            steps,
            wait_s: None,
            move_trigger: None,
            rationale: format!("{rationale}; target {target:.1} m/s ({why})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deficit::PixelBox;
    use crate::rco::scene::{DetectionBrief, EgoBrief, JunctionBrief, Surroundings};
    use crate::rco::short_term_motion_planner::ObservedConditions;
    use crate::town::network::Turn;

    fn light(x: f64, y: f64, state: LightState) -> DetectionBrief {
        DetectionBrief {
            camera: 1,
            class: ObjectClass::TrafficLight,
            bbox: PixelBox {
                x0: 150,
                y0: 40,
                x1: 158,
                y1: 70,
            },
            car_xy_m: [x, y],
            distance_m: x.hypot(y),
            light: Some(state),
        }
    }

    /// Straight ahead on a signalised approach, the stop line `line_m` ahead, at `v` m/s.
    fn request(line_m: f64, v: f64, lights: Vec<DetectionBrief>) -> MotionPlanRequest {
        let ego = EgoBrief {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
            speed_mps: v,
            accel_x_mps2: 0.0,
            yaw_rate_rps: 0.0,
            standstill_s: 0.0,
        };
        MotionPlanRequest {
            hazards: HazardInferenceReply {
                hazards: vec![],
                strategy: Strategy::Move,
                rationale: "test".into(),
            },
            navigation: NavigationBrief {
                speed_limit_mps: 13.9,
                curve_speed_mps: 40.0,
                target_point_car_m: [8.9, 0.0],
                path_ahead_car_m: (0..=12).map(|i| [5.0 * f64::from(i), 0.0]).collect(),
                next_junction: Some(JunctionBrief {
                    stop_line_m: line_m,
                    entry_m: line_m + 4.0,
                    turn: Turn::Straight,
                    control: JunctionControl::Signal,
                    stopped_and_observed: false,
                }),
                progress_m: 100.0,
                remaining_m: 300.0,
            },
            surroundings: Surroundings::new(Weather::Clear, Daylight::Noon, &[]),
            frame: FrameView {
                index: 1,
                time_s: 0.1,
                ego,
                regions: vec![],
                detections: lights,
                free_distance_m: None,
                calibrations: vec![],
                images: vec![],
            },
            ego,
            observed: ObservedConditions {
                consistent_deficit: true,
                hazard_ratio: 0.0,
                immediate_hazard: false,
            },
            step_limit: 8,
            step_s: 0.2,
        }
    }

    #[test]
    fn the_head_over_the_lane_beyond_the_line_governs() {
        // The line 20 m ahead (22.5 m from the car's origin); the approach's head hangs over
        // the lane 40 m ahead; a crossing road's head stands 11 m to the left; the oncoming
        // approach's head is on the near side.
        let r = request(
            20.0,
            10.0,
            vec![
                light(40.0, -1.0, LightState::Green),
                light(30.0, 11.0, LightState::Red),
                light(18.0, 3.0, LightState::Red),
            ],
        );
        let j = r.navigation.next_junction.expect("a junction");
        assert_eq!(
            governing_light(&r.frame, &r.navigation, &j),
            Some(LightState::Green)
        );
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            !plan.rationale.contains("red light"),
            "a crossing road's red is not ours: {}",
            plan.rationale
        );
        // Only side heads: none governs.
        let r = request(20.0, 10.0, vec![light(30.0, 11.0, LightState::Red)]);
        let j = r.navigation.next_junction.expect("a junction");
        assert_eq!(governing_light(&r.frame, &r.navigation, &j), None);
    }

    #[test]
    fn a_car_at_rest_just_over_the_line_still_waits_for_the_green() {
        // Braking lag left the car at rest 0.2 m past the planner's line (still short of the
        // real one): the red holds.
        let mut r = request(-0.2, 0.0, vec![light(20.0, -1.0, LightState::Red)]);
        r.ego.standstill_s = 1.6;
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            plan.rationale.contains("red light seen"),
            "{}",
            plan.rationale
        );
        assert!(
            plan.steps
                .iter()
                .all(|s| s.action.speed == SpeedControl::DecelerationToZero),
            "{plan:?}"
        );
        // At speed over the line, the junction is cleared rather than stopped in.
        let r = request(-0.5, 8.0, vec![light(20.0, -1.0, LightState::Red)]);
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            !plan.rationale.contains("red light seen"),
            "{}",
            plan.rationale
        );
    }

    #[test]
    fn a_red_light_is_braked_for_as_hard_as_the_line_needs_and_never_sped_toward() {
        // 10 m/s, the line 20 m ahead: 100 / (2 · 19) ≈ 2.6 m/s² needed: quick deceleration
        // (3.5), not the 1.8 of a plain deceleration.
        let r = request(20.0, 10.0, vec![light(40.0, -1.0, LightState::Red)]);
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            plan.rationale.contains("red light seen"),
            "{}",
            plan.rationale
        );
        assert_eq!(
            plan.steps[0].action.speed,
            SpeedControl::QuickDeceleration,
            "{plan:?}"
        );
        // Slow and far from the line: no speeding up toward the red.
        let r = request(55.0, 5.0, vec![light(75.0, -1.0, LightState::Red)]);
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            plan.steps.iter().all(|s| !matches!(
                s.action.speed,
                SpeedControl::Acceleration | SpeedControl::QuickAcceleration
            )),
            "{plan:?}"
        );
        // Green: the plan may go on at the limit.
        let r = request(55.0, 5.0, vec![light(75.0, -1.0, LightState::Green)]);
        let plan = RulesReasoner.motion_planning(&r).expect("a plan");
        assert!(
            plan.steps
                .iter()
                .any(|s| matches!(s.action.speed, SpeedControl::QuickAcceleration)),
            "{plan:?}"
        );
    }
}

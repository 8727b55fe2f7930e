//! The rules reasoner's short-term motion planner: under stop-observe-move, stops with a wait
//! and a move trigger; otherwise a target speed (the limit, the curve, hidden hazards, visible
//! lead objects, the red light on the head that governs the approach, the map's stop signs),
//! rolled forward step by step into Table A.1 speed controls, stopping outright where the car
//! must have stopped.

use super::PLAN_DECEL_MPS2;
use super::junction::Approach;
use crate::agent::{JunctionControl, stopping_speed};
use crate::kinds::ObjectClass;
use crate::rco::action_mapping::{DrivingBehavior, HighLevelAction, SpeedControl};
use crate::rco::hazard_inference::{HazardObject, Strategy};
use crate::rco::reasoner::ReasonerError;
use crate::rco::scene::{FRONT_OVERHANG_M, IN_PATH_M, NEAR_PATH_M};
use crate::rco::short_term_motion_planner::{
    Condition, MotionPlanReply, MotionPlanRequest, MoveTrigger, PlannedStep,
};
use crate::town::LightState;

/// How far past the planner's stop line (m) a car at rest still counts as waiting at it.
const STANDING_PAST_LINE_M: f64 = 1.5;
/// Below this speed (m/s) a car over the line has not committed to the junction.
const STANDING_MPS: f64 = 1.0;

/// The condition-action sequence for the request.
pub(super) fn plan(request: &MotionPlanRequest) -> Result<MotionPlanReply, ReasonerError> {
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
            // A stop sign's full stop, else a signal's all-way stop.
            let stop_sign = match junction.and_then(|j| j.control) {
                Some(c) => c == JunctionControl::Stop,
                None => request
                    .hazards
                    .hazards
                    .iter()
                    .any(|h| h.object == HazardObject::StopSign),
            };
            let wait = if stop_sign { 1.5 } else { 3.0 };
            // Stood long enough at the line with the junction clear: go on.
            if request.ego.standstill_s >= wait
                && crate::rco::action_condition_verifier::junction_clear(frame, nav)
            {
                return Ok(move_plan(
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
    Ok(move_plan(
        request,
        condition,
        limit,
        &request.hazards.rationale,
    ))
}

/// The speed to hold, why, and where the car must have stopped (m ahead of its front), if
/// anywhere.
struct SpeedTarget {
    target: f64,
    why: String,
    stop_at: Option<f64>,
}

impl SpeedTarget {
    /// Lowers the target to `v` (for `reason`) if that is lower.
    fn cap(&mut self, v: f64, reason: String) {
        if v < self.target {
            self.target = v;
            self.why = reason;
        }
    }

    /// The car must have stopped within `gap` metres.
    fn stop_by(&mut self, gap: f64) {
        self.stop_at = Some(self.stop_at.map_or(gap, |s: f64| s.min(gap)));
    }
}

/// The target speed for moving on, why, and where the car must have stopped (m ahead of its
/// front), if anywhere: a red light seen ahead, the map's stop sign, a hidden road user on the
/// path.
fn target_speed(request: &MotionPlanRequest) -> (f64, String, Option<f64>) {
    let nav = &request.navigation;
    let mut s = SpeedTarget {
        target: nav.speed_limit_mps.min(50.0 / 3.6).min(nav.curve_speed_mps),
        why: "cruise".to_owned(),
        stop_at: None,
    };
    hidden_hazards(request, &mut s);
    visible_scene(request, &mut s);
    junction_ahead(request, &mut s);
    (s.target.max(0.0), s.why, s.stop_at)
}

/// Stop short of hidden road users on the path, slow past those beside it, be ready to stop
/// at the line of a hidden light or sign.
fn hidden_hazards(request: &MotionPlanRequest, s: &mut SpeedTarget) {
    let nav = &request.navigation;
    let frame = &request.frame;
    for h in &request.hazards.hazards {
        let Some(r) = h.region.and_then(|i| frame.regions.get(i)) else {
            continue;
        };
        match (h.object, r.ground_car_m) {
            (HazardObject::TrafficLight | HazardObject::StopSign, _) => match nav.next_junction {
                Some(j) if j.stopped_and_observed => {
                    s.cap(
                        6.0,
                        format!("through the junction of the hidden {:?}", h.object),
                    );
                }
                Some(j) => {
                    let v = stopping_speed(j.stop_line_m, 0.5, 2.5).min(8.0);
                    s.cap(
                        v,
                        format!("hidden {:?}: ready to stop at the line", h.object),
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
                    s.cap(
                        stopping_speed(gap, 4.0, PLAN_DECEL_MPS2),
                        format!("hidden {:?} on the path", h.object),
                    );
                    s.stop_by(gap - 4.0);
                } else if off < NEAR_PATH_M + 1.0 {
                    let v = (0.6 * nav.speed_limit_mps)
                        .max(3.0)
                        .min(stopping_speed(gap, 2.0, PLAN_DECEL_MPS2).max(3.0));
                    s.cap(v, format!("hidden {:?} beside the path", h.object));
                } else {
                    s.cap(
                        0.8 * nav.speed_limit_mps,
                        format!("hidden {:?} off the path", h.object),
                    );
                }
            }
            _ => {}
        }
    }
}

/// Follow the visible vehicles ahead; stop for people and cyclists in the corridor.
fn visible_scene(request: &MotionPlanRequest, s: &mut SpeedTarget) {
    let nav = &request.navigation;
    let v0 = request.ego.speed_mps.max(0.0);
    for d in &request.frame.detections {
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
        s.cap(
            stopping_speed(gap, 3.0, 3.5),
            format!("{:?} {gap:.1} m ahead", d.class),
        );
        // A person or a cyclist in the corridor is stopped for; a car ahead is followed,
        // unless it is already closer than braking at 3 m/s² and a 4 m margin allow.
        if d.class != ObjectClass::Vehicle || gap < v0 * v0 / 6.0 + 4.0 {
            s.stop_by(gap - 2.0);
        }
    }
}

/// The red light on the head that governs the approach, and the stop sign at it (seen, or
/// with map priors the map's).
fn junction_ahead(request: &MotionPlanRequest, s: &mut SpeedTarget) {
    let nav = &request.navigation;
    let frame = &request.frame;
    let v0 = request.ego.speed_mps.max(0.0);
    if let Some(j) = nav
        .next_junction
        .filter(|j| j.stop_line_m > -STANDING_PAST_LINE_M && j.stop_line_m < 70.0)
    {
        // Red, or yellow early enough to stop for, on the head that governs the approach.
        let approach = Approach::of(frame, nav, &j);
        let head = approach.light;
        // Past the line at speed, the junction is cleared, not stopped in; a car that
        // came to rest a little over the planner's line (it keeps a margin to the
        // bumper) is still waiting at it.
        let committed =
            j.stop_line_m <= 0.0 && (j.stop_line_m <= -STANDING_PAST_LINE_M || v0 > STANDING_MPS);
        let red = match head {
            _ if committed => false,
            Some(LightState::Red) => true,
            Some(LightState::Yellow) => j.stop_line_m > v0 * v0 / (2.0 * 3.5),
            _ => false,
        };
        if approach.signalised() && !red {
            s.why = format!(
                "{}; light {:.1} m ahead: {}",
                s.why,
                j.stop_line_m,
                head.map_or("not seen".to_owned(), |l| format!("{l:?}").to_lowercase())
            );
        }
        if approach.signalised() && red {
            // Never speed up toward a red light; stop at the line, planned gently enough
            // that the controls' lag still ends before it.
            let why = match j.light_last_read.filter(|_| approach.light_remembered) {
                Some(m) => format!("red light remembered, read {:.0} s ago", m.age_s),
                None => "red light seen".into(),
            };
            s.cap(
                stopping_speed(j.stop_line_m, 1.0, 2.0).min(v0.max(3.0)),
                why,
            );
            s.stop_by(j.stop_line_m - 1.0);
        }
        if approach.stop_controlled() && request.ego.standstill_s < 1.5 && !j.stopped_and_observed {
            let seen = if approach.stale_red {
                "all-way stop: a red read long ago, the head out of view"
            } else if approach.map.is_some() {
                "stop sign on the map"
            } else {
                "stop sign seen"
            };
            s.cap(stopping_speed(j.stop_line_m, 0.3, 3.0), seen.into());
            s.stop_by(j.stop_line_m - 0.3);
        }
    }
}

fn move_plan(
    request: &MotionPlanRequest,
    condition: Condition,
    limit: usize,
    rationale: &str,
) -> MotionPlanReply {
    let (target, why, stop_at) = target_speed(request);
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

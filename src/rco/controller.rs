//! The LLM-RCO control override: the plan/act machine of the paper's Section 3.
//!
//! - **Override.** Each perception frame, deficit regions are found in the painted pixels; the
//!   first one seen hands control from the base agent to LLM-RCO, and `release_frames` frames
//!   in a row without any hand it back.
//! - **Plan** when S is empty or the verifier denies a condition: hazard inference over the past
//!   k frames (every `history_stride`-th), then the short-term motion planner; a stop-observe-move
//!   plan fills its wait with stops, and after the wait its move trigger is checked every tick
//!   (up to `max_extra_wait_s` more) before the next plan.
//! - **Act** every tick: the next pair's condition is verified against frames newer than its
//!   plan (a plan made on the current frame already saw it: the paper's real-time replanning
//!   under inconsistent deficits); the action is mapped to pedals once per step and held for
//!   `step_s`, steering by PID toward the next target point; then the safety constraints,
//!   regenerated every `constraint_period_s`, transform it.
//! - **Faults.** A reasoner error or an invalid reply brakes fully for `fallback_s` and replans;
//!   the error is counted and traced, never fatal.

use std::collections::VecDeque;
use std::sync::Arc;

use crate::agent::Observation;
use crate::perception::Detection;
use crate::rco::RcoConfig;
use crate::rco::action_condition_verifier::{
    self as verifier, FrameConditions, assess, move_trigger_holds,
};
use crate::rco::action_mapping::{
    DrivingBehavior, SteeringPid, action_pedals, behavior_agrees, route_direction,
};
use crate::rco::hazard_inference::{HazardInferenceReply, HazardInferenceRequest, Strategy};
use crate::rco::range::free_distance_m;
use crate::rco::reasoner::{RangeBrief, Reasoner, SafetyConstraintRequest};
use crate::rco::safety_constraint_module::{self as sc, Measurements, SafetyConstraints};
use crate::rco::scene::{
    CameraCalibration, DeficitRegion, DetectionBrief, EgoBrief, FrameView, NavigationBrief,
    RgbImage, Surroundings,
};
use crate::rco::short_term_motion_planner::{
    MotionPlanRequest, MoveTrigger, ObservedConditions, PlannedStep,
};
use crate::rco::trace::{RcoStats, TickTrace};
use crate::render::CameraFrame;
use crate::vehicle::{Action, EgoState};
use crate::world::atmosphere::{Daylight, Weather};

/// One camera's frame as handed to [`Rco::observe`].
#[derive(Debug, Clone, Copy)]
pub struct CameraInput<'a> {
    /// Calibration at this frame.
    pub calibration: CameraCalibration,
    /// The frame, deficit painted in.
    pub frame: &'a CameraFrame,
}

#[derive(Debug, Clone)]
struct ActivePlan {
    strategy: Strategy,
    made_on_frame: u64,
    wait_until_s: f64,
    give_up_s: f64,
    trigger: Option<MoveTrigger>,
    wait_step: Option<PlannedStep>,
}

#[derive(Debug, Clone, Copy)]
struct RunningStep {
    step: PlannedStep,
    until_s: f64,
    throttle: f64,
    brake: f64,
    made_on_frame: u64,
}

/// LLM-RCO for one episode.
pub struct Rco {
    config: RcoConfig,
    reasoner: Box<dyn Reasoner>,
    weather: Weather,
    daylight: Daylight,
    history: VecDeque<FrameView>,
    conditions: FrameConditions,
    frame_index: u64,
    overriding: bool,
    frames_clear: u32,
    sequence: VecDeque<PlannedStep>,
    plan: Option<ActivePlan>,
    running: Option<RunningStep>,
    prev_step_throttle: f64,
    constraints: Option<(SafetyConstraints, f64)>,
    fallback_until_s: f64,
    pid: SteeringPid,
    standstill_since_s: Option<f64>,
    /// Route distance of the junction entry where a stop-observe-move ended with the junction
    /// clear.
    observed_junction_s: Option<f64>,
    stats: RcoStats,
    trace: Vec<TickTrace>,
    reason: String,
}

impl std::fmt::Debug for Rco {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rco")
            .field("reasoner", &self.reasoner.name())
            .field("overriding", &self.overriding)
            .field("sequence", &self.sequence.len())
            .finish_non_exhaustive()
    }
}

/// Constraints used when none could be generated yet: the speed limit, 10 m following
/// distance, 2 m/s² acceleration, 6 m/s² deceleration, 0.6 rad/s yaw rate, 30 m braking.
pub fn fallback_constraints(speed_limit_mps: f64) -> SafetyConstraints {
    SafetyConstraints {
        v_max_mps: speed_limit_mps.max(3.0),
        d_min_m: 10.0,
        ac_max_mps2: 2.0,
        de_max_mps2: 6.0,
        psi_max_rps: 0.6,
        d_brake_m: 30.0,
    }
}

/// Route distance of a junction's entry, from a brief made at `progress_m`.
fn brief_route_s(brief: &NavigationBrief, j: crate::rco::scene::JunctionBrief) -> f64 {
    brief.progress_m + j.entry_m
}

impl Rco {
    /// LLM-RCO with `reasoner`, for an episode in `weather` and `daylight`.
    pub fn new(
        config: RcoConfig,
        reasoner: Box<dyn Reasoner>,
        weather: Weather,
        daylight: Daylight,
    ) -> Self {
        let stats = RcoStats::new(reasoner.name());
        Self {
            config,
            reasoner,
            weather,
            daylight,
            history: VecDeque::new(),
            conditions: FrameConditions {
                inconsistency: None,
                max_shift_px: 0.0,
                hazard_ratio: 0.0,
                immediate_hazard: false,
            },
            frame_index: 0,
            overriding: false,
            frames_clear: 0,
            sequence: VecDeque::new(),
            plan: None,
            running: None,
            prev_step_throttle: 0.0,
            constraints: None,
            fallback_until_s: f64::NEG_INFINITY,
            pid: SteeringPid::default(),
            standstill_since_s: None,
            observed_junction_s: None,
            stats,
            trace: Vec::new(),
            reason: String::new(),
        }
    }

    /// Whether LLM-RCO has control.
    pub fn overriding(&self) -> bool {
        self.overriding
    }

    /// The counts so far.
    pub fn stats(&self) -> &RcoStats {
        &self.stats
    }

    /// The reasoner's LLM ledger, if it makes LLM calls.
    pub fn llm_stats(&self) -> Option<crate::llm::LlmStats> {
        self.reasoner.llm_stats()
    }

    /// Starts (or stops) keeping the reasoner's LLM exchanges (for the recording).
    pub fn keep_exchanges(&mut self, on: bool) {
        self.reasoner.keep_exchanges(on);
    }

    /// The reasoner's LLM exchanges since the last call.
    pub fn take_exchanges(&mut self) -> Vec<crate::rco::ReasonerExchange> {
        self.reasoner.take_exchanges()
    }

    /// The decision trace so far.
    pub fn trace(&self) -> &[TickTrace] {
        &self.trace
    }

    /// The latest frame's conditions.
    pub fn conditions(&self) -> &FrameConditions {
        &self.conditions
    }

    /// The latest frame.
    pub fn latest_frame(&self) -> Option<&FrameView> {
        self.history.back()
    }

    /// A one-line account of the last decision.
    pub fn last_reason(&self) -> &str {
        &self.reason
    }

    /// Builds the frame view of one perception frame: regions from the pixels, their ground
    /// geometry, the free distance ahead.
    pub fn frame_view(
        &self,
        index: u64,
        time_s: f64,
        ego: &EgoState,
        cameras: &[CameraInput<'_>],
        detections: &[Detection],
    ) -> FrameView {
        let mut regions = Vec::new();
        for (camera, input) in cameras.iter().enumerate() {
            let f = input.frame;
            let cal = &input.calibration;
            for bbox in self.config.detector.regions(&f.rgb, f.width, f.height) {
                let u = (f64::from(bbox.x0) + f64::from(bbox.x1)) / 2.0 - 0.5;
                let v = f64::from(bbox.y1) - 1.0;
                let ground = cal.ground_point(u, v, 80.0);
                // Apparent size at the ground point's depth along the optical axis.
                let depth = ground.map(|p| {
                    let d = [p[0] - cal.pos_m[0], p[1] - cal.pos_m[1], -cal.pos_m[2]];
                    -(cal.rot[2] * d[0] + cal.rot[5] * d[1] + cal.rot[8] * d[2])
                });
                let scale = depth.map(|z| z / cal.focal_px);
                regions.push(DeficitRegion {
                    camera,
                    bbox,
                    area_fraction: bbox.area() as f64 / (f64::from(f.width) * f64::from(f.height)),
                    ground_car_m: ground,
                    width_m: scale.map(|s| s * f64::from(bbox.x1 - bbox.x0)),
                    height_m: scale.map(|s| s * f64::from(bbox.y1 - bbox.y0)),
                });
            }
        }
        let free_distance_m = cameras.get(1).and_then(|front| {
            let boxes: Vec<_> = regions
                .iter()
                .filter(|r| r.camera == 1)
                .map(|r| r.bbox)
                .collect();
            free_distance_m(&front.frame.depth_m, &front.calibration, &boxes)
        });
        let mut ego_brief = EgoBrief::from(ego);
        ego_brief.standstill_s = self.standstill_s(time_s);
        FrameView {
            index,
            time_s,
            ego: ego_brief,
            regions,
            detections: detections.iter().map(DetectionBrief::from).collect(),
            free_distance_m,
            calibrations: cameras.iter().map(|c| c.calibration).collect(),
            images: cameras
                .iter()
                .map(|c| {
                    Arc::new(RgbImage {
                        width: c.frame.width,
                        height: c.frame.height,
                        rgb: c.frame.rgb.clone(),
                    })
                })
                .collect(),
        }
    }

    /// Takes in one perception frame (all three cameras).
    pub fn observe(
        &mut self,
        time_s: f64,
        ego: &EgoState,
        cameras: &[CameraInput<'_>],
        detections: &[Detection],
    ) {
        let view = self.frame_view(self.frame_index, time_s, ego, cameras, detections);
        self.observe_view(view);
    }

    /// Takes in one prepared frame view.
    pub fn observe_view(&mut self, view: FrameView) {
        self.frame_index = view.index + 1;
        self.conditions = assess(self.history.back(), &view, &self.config.verifier);
        if view.regions.is_empty() {
            self.frames_clear += 1;
            if self.overriding && self.frames_clear >= self.config.release_frames {
                self.overriding = false;
                self.sequence.clear();
                self.plan = None;
                self.running = None;
                self.reason = format!(
                    "no deficit for {} frames: control back to the base agent",
                    self.frames_clear
                );
            }
        } else {
            self.frames_clear = 0;
            if !self.overriding {
                self.overriding = true;
                self.stats.handovers += 1;
                self.sequence.clear();
                self.plan = None;
                self.running = None;
                self.pid.reset();
            }
        }
        self.history.push_back(view);
        let keep = self.config.history_frames.max(1) * self.config.history_stride.max(1) + 1;
        while self.history.len() > keep {
            self.history.pop_front();
        }
    }

    fn standstill_s(&self, t: f64) -> f64 {
        self.standstill_since_s.map_or(0.0, |s| (t - s).max(0.0))
    }

    /// The past k frames for hazard inference, oldest first, every `history_stride`-th.
    fn sampled_history(&self) -> Vec<FrameView> {
        let stride = self.config.history_stride.max(1);
        let mut out: Vec<FrameView> = self
            .history
            .iter()
            .rev()
            .step_by(stride)
            .take(self.config.history_frames.max(1))
            .cloned()
            .collect();
        out.reverse();
        out
    }

    /// This tick's action: the base agent's while not overriding, LLM-RCO's while overriding.
    pub fn act(&mut self, obs: &Observation<'_>, base: Action) -> Action {
        let t = obs.time_s;
        if obs.ego.speed_mps.abs() < 0.1 {
            self.standstill_since_s.get_or_insert(t);
        } else {
            self.standstill_since_s = None;
        }
        if !self.overriding {
            return base;
        }
        let Some(frame) = self.history.back().cloned() else {
            return base;
        };
        self.stats.override_ticks += 1;
        let nav = obs.navigation;
        let ego = obs.ego;
        let mut ego_brief = EgoBrief::from(&ego);
        ego_brief.standstill_s = self.standstill_s(t);
        let target = self.pid.target_point(nav, &ego);
        let mut brief = NavigationBrief::new(nav, &ego, target);
        if let (Some(j), Some(seen)) = (brief.next_junction.as_mut(), self.observed_junction_s) {
            j.stopped_and_observed = (nav.progress_m + j.entry_m - seen).abs() < 1.0;
        }
        let surroundings = Surroundings::new(self.weather, self.daylight, &frame.detections);
        let mut tick = TickTrace {
            time_s: t,
            planned: None,
            plan_detail: None,
            denied: None,
            step: None,
            constraints: vec![],
            direction_ignored: false,
            fallback: None,
            action: [0.0; 3],
        };
        let steer = self.pid.steer(nav, &ego, obs.dt_s);
        let modules = self.config.modules;
        let mut action = if t < self.fallback_until_s {
            // The risk-averse fallback: deceleration to zero (Table A.1), then replan.
            self.stats.fallback_ticks += 1;
            tick.fallback = Some("decelerating to zero after a reasoner failure".into());
            Action {
                throttle: 0.0,
                brake: 0.8,
                steer,
            }
        } else if !modules.short_term_planner {
            base
        } else {
            self.act_on_plan(
                t,
                &frame,
                &brief,
                &surroundings,
                ego_brief,
                steer,
                &mut tick,
                nav,
            )
        };
        if modules.safety_constraints {
            let sc = self.refresh_constraints(t, &brief, &surroundings, &frame, ego_brief);
            let m = Measurements {
                speed_mps: ego.speed_mps,
                accel_x_mps2: ego.accel_x_mps2,
                yaw_rate_rps: ego.yaw_rate_rps,
                d_follow_m: frame.free_distance_m,
            };
            let (out, fired) = sc::apply(action, &sc, &m, self.config.gains);
            for c in fired.list() {
                *self.stats.constraint_triggers.entry(c.key()).or_default() += 1;
            }
            tick.constraints = fired.list();
            action = out;
        }
        tick.action = [action.throttle, action.brake, action.steer];
        if let Some(p) = &tick.planned {
            self.reason = p.clone();
        } else if let Some(d) = &tick.denied {
            self.reason = d.clone();
        }
        if self.config.trace {
            self.trace.push(tick);
        }
        action
    }

    #[allow(clippy::too_many_arguments)]
    fn act_on_plan(
        &mut self,
        t: f64,
        frame: &FrameView,
        brief: &NavigationBrief,
        surroundings: &Surroundings,
        ego: EgoBrief,
        steer: f64,
        tick: &mut TickTrace,
        nav: &crate::agent::Navigation,
    ) -> Action {
        let verify = self.config.modules.verifier;
        // The running step: re-verified against frames newer than its plan.
        if let Some(r) = self.running {
            let fresh = frame.index > r.made_on_frame;
            let denial = (verify && fresh)
                .then(|| verifier::verify(r.step.condition, &self.conditions).err())
                .flatten();
            if let Some(d) = denial {
                self.deny(d, tick);
            } else if t >= r.until_s {
                self.running = None;
            }
        }
        if self.running.is_none() {
            self.next_step(t, frame, brief, surroundings, ego, tick, nav);
        }
        let Some(r) = self.running else {
            // No step: planning failed this tick; decelerate to zero like the fallback.
            return Action {
                throttle: 0.0,
                brake: 0.8,
                steer,
            };
        };
        if self
            .plan
            .as_ref()
            .is_some_and(|p| p.strategy == Strategy::StopObserveMove)
            && r.step.action.behavior == DrivingBehavior::Stop
        {
            self.stats.wait_ticks += 1;
        }
        // Steering always follows the route; a direction change the route does not make here
        // was flagged when the step started and is not executed.
        Action {
            throttle: r.throttle,
            brake: r.brake,
            steer,
        }
    }

    fn deny(&mut self, d: verifier::Denial, tick: &mut TickTrace) {
        *self.stats.verifier_denials.entry(d.key()).or_default() += 1;
        tick.denied = Some(format!("{d:?}"));
        self.sequence.clear();
        self.plan = None;
        self.running = None;
        self.stats.replans += 1;
    }

    /// Starts the next step of S, planning first if S is empty.
    #[allow(clippy::too_many_arguments)]
    fn next_step(
        &mut self,
        t: f64,
        frame: &FrameView,
        brief: &NavigationBrief,
        surroundings: &Surroundings,
        ego: EgoBrief,
        tick: &mut TickTrace,
        nav: &crate::agent::Navigation,
    ) {
        if self.sequence.is_empty() {
            let mut refill = None;
            if let Some(p) = &self.plan
                && p.strategy == Strategy::StopObserveMove
            {
                let waiting = t < p.wait_until_s;
                let trigger_met = !self.config.modules.verifier
                    || p.trigger
                        .is_none_or(|tr| move_trigger_holds(tr, frame, brief, &self.conditions));
                if waiting || (!trigger_met && t < p.give_up_s) {
                    refill = p.wait_step;
                } else if trigger_met
                    && p.trigger == Some(MoveTrigger::JunctionClear)
                    && let Some(j) = brief.next_junction
                {
                    self.observed_junction_s = Some(brief_route_s(brief, j));
                }
            }
            match refill {
                Some(step) => self.sequence.push_back(step),
                None => self.make_plan(t, frame, brief, surroundings, ego, tick),
            }
        }
        let Some(step) = self.sequence.pop_front() else {
            return;
        };
        let (throttle, brake) = action_pedals(step.action, self.prev_step_throttle, ego.speed_mps);
        self.prev_step_throttle = throttle;
        *self
            .stats
            .speed_controls
            .entry(step.action.speed.key())
            .or_default() += 1;
        tick.step = Some(step.action);
        if !behavior_agrees(step.action.behavior, route_direction(nav)) {
            tick.direction_ignored = true;
            self.stats.directions_ignored += 1;
        }
        self.running = Some(RunningStep {
            step,
            until_s: t + self.config.step_s - 1e-9,
            throttle,
            brake,
            made_on_frame: self.plan.as_ref().map_or(frame.index, |p| p.made_on_frame),
        });
    }

    fn make_plan(
        &mut self,
        t: f64,
        frame: &FrameView,
        brief: &NavigationBrief,
        surroundings: &Surroundings,
        ego: EgoBrief,
        tick: &mut TickTrace,
    ) {
        let hazards = if self.config.modules.hazard_inference {
            let request = HazardInferenceRequest {
                frames: self.sampled_history(),
                navigation: brief.clone(),
                surroundings: *surroundings,
                ego,
            };
            match self.reasoner.hazard_inference(&request).and_then(|r| {
                r.validate(frame.regions.len())
                    .map(|()| r)
                    .map_err(crate::rco::reasoner::ReasonerError::InvalidReply)
            }) {
                Ok(r) => r,
                Err(e) => return self.fall_back(t, format!("hazard inference: {e}"), tick),
            }
        } else {
            HazardInferenceReply {
                hazards: vec![],
                strategy: Strategy::Move,
                rationale: "hazard inference off".into(),
            }
        };
        let request = MotionPlanRequest {
            hazards,
            navigation: brief.clone(),
            surroundings: *surroundings,
            frame: frame.clone(),
            ego,
            observed: ObservedConditions {
                consistent_deficit: self.conditions.consistent(),
                hazard_ratio: self.conditions.hazard_ratio,
                immediate_hazard: self.conditions.immediate_hazard,
            },
            step_limit: self.config.step_limit,
            step_s: self.config.step_s,
        };
        let plan = self.reasoner.motion_planning(&request).and_then(|r| {
            let why = r.rationale.clone();
            r.into_plan(self.config.step_limit, self.config.step_s)
                .map(|p| (p, why))
                .map_err(crate::rco::reasoner::ReasonerError::InvalidReply)
        });
        let (plan, planner_rationale) = match plan {
            Ok(p) => p,
            Err(e) => return self.fall_back(t, format!("motion planning: {e}"), tick),
        };
        self.stats.plans += 1;
        *self
            .stats
            .strategies
            .entry(plan.strategy.key())
            .or_default() += 1;
        self.stats.truncated_steps += plan.truncated as u64;
        tick.planned = Some(format!(
            "{} plan, {} step(s): {}",
            plan.strategy.key(),
            plan.steps.len(),
            request.hazards.rationale
        ));
        tick.plan_detail = Some(crate::rco::trace::plan_detail(
            &request.hazards,
            &plan,
            &planner_rationale,
        ));
        self.plan = Some(ActivePlan {
            strategy: plan.strategy,
            made_on_frame: frame.index,
            wait_until_s: t + plan.wait_s,
            give_up_s: t + plan.wait_s + self.config.max_extra_wait_s,
            trigger: plan.move_trigger,
            wait_step: (plan.strategy == Strategy::StopObserveMove)
                .then(|| plan.steps.first().copied())
                .flatten(),
        });
        self.sequence = plan.steps.into();
    }

    fn fall_back(&mut self, t: f64, why: String, tick: &mut TickTrace) {
        self.stats.reasoner_errors += 1;
        self.fallback_until_s = t + self.config.fallback_s;
        self.sequence.clear();
        self.plan = None;
        self.running = None;
        log::warn!("LLM-RCO: {why}; braking and replanning");
        tick.fallback = Some(why);
    }

    fn refresh_constraints(
        &mut self,
        t: f64,
        brief: &NavigationBrief,
        surroundings: &Surroundings,
        frame: &FrameView,
        ego: EgoBrief,
    ) -> SafetyConstraints {
        let due = self
            .constraints
            .is_none_or(|(_, at)| t - at >= self.config.constraint_period_s);
        if due {
            let request = SafetyConstraintRequest {
                navigation: brief.clone(),
                surroundings: *surroundings,
                range: RangeBrief {
                    free_distance_m: frame.free_distance_m,
                },
                ego,
            };
            match self.reasoner.safety_constraints(&request).and_then(|c| {
                c.validate()
                    .map(|()| c)
                    .map_err(crate::rco::reasoner::ReasonerError::InvalidReply)
            }) {
                Ok(c) => {
                    self.stats.constraint_generations += 1;
                    self.constraints = Some((c, t));
                }
                Err(e) => {
                    self.stats.reasoner_errors += 1;
                    log::warn!("LLM-RCO: safety constraints: {e}; keeping the last ones");
                    let keep = self
                        .constraints
                        .map_or(fallback_constraints(brief.speed_limit_mps), |(c, _)| c);
                    self.constraints = Some((keep, t));
                }
            }
        }
        self.constraints
            .map_or(fallback_constraints(brief.speed_limit_mps), |(c, _)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::Navigation;
    use crate::control::LanePath;
    use crate::deficit::PixelBox;
    use crate::rco::action_mapping::{HighLevelAction, SpeedControl};
    use crate::rco::hazard_inference::HazardInferenceReply;
    use crate::rco::reasoner::ReasonerError;
    use crate::rco::short_term_motion_planner::{Condition, MotionPlanReply};
    use std::sync::{Arc, Mutex};

    /// A scripted reasoner: plans from a queue, counts calls.
    struct Scripted {
        plans: Arc<Mutex<VecDeque<Result<MotionPlanReply, ReasonerError>>>>,
        calls: Arc<Mutex<(u32, u32, u32)>>,
    }

    impl Reasoner for Scripted {
        fn name(&self) -> String {
            "scripted".into()
        }
        fn hazard_inference(
            &mut self,
            _: &HazardInferenceRequest,
        ) -> Result<HazardInferenceReply, ReasonerError> {
            self.calls.lock().unwrap().0 += 1;
            Ok(HazardInferenceReply {
                hazards: vec![],
                strategy: Strategy::Move,
                rationale: "scripted".into(),
            })
        }
        fn motion_planning(
            &mut self,
            _: &MotionPlanRequest,
        ) -> Result<MotionPlanReply, ReasonerError> {
            self.calls.lock().unwrap().1 += 1;
            self.plans
                .lock()
                .unwrap()
                .pop_front()
                .unwrap_or_else(|| Ok(move_plan(SpeedControl::ConstantSpeed, 3)))
        }
        fn safety_constraints(
            &mut self,
            _: &SafetyConstraintRequest,
        ) -> Result<SafetyConstraints, ReasonerError> {
            self.calls.lock().unwrap().2 += 1;
            Ok(fallback_constraints(20.0))
        }
    }

    fn move_plan(speed: SpeedControl, n: usize) -> MotionPlanReply {
        MotionPlanReply {
            strategy: Strategy::Move,
            steps: vec![
                PlannedStep {
                    condition: Condition::ConsistentNoImmediateHazard,
                    action: HighLevelAction {
                        behavior: DrivingBehavior::MoveForward,
                        speed,
                    },
                };
                n
            ],
            wait_s: None,
            move_trigger: None,
            rationale: String::new(),
        }
    }

    type Calls = Arc<Mutex<(u32, u32, u32)>>;

    fn rco(plans: Vec<Result<MotionPlanReply, ReasonerError>>, config: RcoConfig) -> (Rco, Calls) {
        let calls = Arc::new(Mutex::new((0, 0, 0)));
        let r = Scripted {
            plans: Arc::new(Mutex::new(plans.into())),
            calls: calls.clone(),
        };
        (
            Rco::new(config, Box::new(r), Weather::Clear, Daylight::Noon),
            calls,
        )
    }

    fn config() -> RcoConfig {
        RcoConfig {
            step_s: 0.05,
            step_limit: 4,
            ..Default::default()
        }
    }

    fn frame(index: u64, boxes: &[PixelBox]) -> FrameView {
        let cal = CameraCalibration {
            pos_m: [1.3, 0.0, 1.4],
            rot: [0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            focal_px: 134.0,
            width: 320,
            height: 240,
        };
        FrameView {
            index,
            time_s: index as f64 * 0.1,
            ego: EgoBrief {
                x_m: 0.0,
                y_m: 0.0,
                yaw_rad: 0.0,
                speed_mps: 5.0,
                accel_x_mps2: 0.0,
                yaw_rate_rps: 0.0,
                standstill_s: 0.0,
            },
            regions: boxes
                .iter()
                .map(|&bbox| DeficitRegion {
                    camera: 1,
                    bbox,
                    area_fraction: bbox.area() as f64 / 76800.0,
                    ground_car_m: None,
                    width_m: None,
                    height_m: None,
                })
                .collect(),
            detections: vec![],
            free_distance_m: None,
            calibrations: vec![cal; 3],
            images: vec![],
        }
    }

    const SMALL: PixelBox = PixelBox {
        x0: 150,
        y0: 60,
        x1: 160,
        y1: 80,
    };

    fn nav() -> Navigation {
        Navigation {
            path: LanePath::new(vec![[-10.0, 0.0], [300.0, 0.0]], false),
            progress_m: 10.0,
            speed_limit_mps: 13.9,
            junctions: vec![],
        }
    }

    fn ego() -> EgoState {
        EgoState {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
            speed_mps: 5.0,
            lateral_speed_mps: 0.0,
            yaw_rate_rps: 0.0,
            accel_x_mps2: 0.0,
            accel_y_mps2: 0.0,
        }
    }

    const BASE: Action = Action {
        throttle: 0.33,
        brake: 0.0,
        steer: 0.0,
    };

    fn tick(r: &mut Rco, t: f64) -> Action {
        let nav = nav();
        let obs = Observation {
            time_s: t,
            dt_s: 0.05,
            ego: ego(),
            detections: &[],
            navigation: &nav,
            privileged: None,
        };
        r.act(&obs, BASE)
    }

    #[test]
    fn no_deficit_leaves_the_base_agent_in_control() {
        let (mut r, calls) = rco(vec![], config());
        r.observe_view(frame(0, &[]));
        assert_eq!(tick(&mut r, 0.0), BASE);
        assert_eq!(*calls.lock().unwrap(), (0, 0, 0));
        assert_eq!(r.stats().override_ticks, 0);
    }

    #[test]
    fn an_empty_sequence_plans_and_the_steps_run_in_order() {
        let (mut r, calls) = rco(vec![Ok(move_plan(SpeedControl::Acceleration, 3))], config());
        r.observe_view(frame(0, &[SMALL]));
        assert!(r.overriding());
        let a = tick(&mut r, 0.0);
        assert_eq!(r.stats().plans, 1);
        assert_eq!(calls.lock().unwrap().0, 1, "hazard inference ran");
        // Acceleration from a previous throttle of 0: 0.2, then 0.4, 0.6.
        assert!((a.throttle - 0.2).abs() < 1e-9, "{a:?}");
        assert!((tick(&mut r, 0.05).throttle - 0.4).abs() < 1e-9);
        assert!((tick(&mut r, 0.10).throttle - 0.6).abs() < 1e-9);
        // S is empty: the next tick plans again (the scripted default: constant speed).
        let a = tick(&mut r, 0.15);
        assert_eq!(r.stats().plans, 2);
        assert_eq!(r.stats().replans, 0);
        assert!((a.throttle - 0.7).abs() < 1e-9);
        assert_eq!(r.stats().speed_controls["acceleration"], 3);
    }

    #[test]
    fn a_denied_condition_discards_s_and_replans() {
        let (mut r, _) = rco(
            vec![Ok(move_plan(SpeedControl::ConstantSpeed, 4))],
            config(),
        );
        r.observe_view(frame(0, &[SMALL]));
        tick(&mut r, 0.0);
        // A new frame with a second region: the count changed, the condition fails.
        r.observe_view(frame(
            1,
            &[
                SMALL,
                PixelBox {
                    x0: 10,
                    y0: 10,
                    x1: 30,
                    y1: 30,
                },
            ],
        ));
        tick(&mut r, 0.05);
        assert_eq!(r.stats().replans, 1);
        assert_eq!(r.stats().verifier_denials["inconsistent_deficit"], 1);
        assert_eq!(r.stats().plans, 2);
        let t = r.trace();
        assert!(
            t[1].denied
                .as_deref()
                .is_some_and(|d| d.contains("CountChanged"))
        );
        // With the verifier off the same change goes unchecked.
        let mut c = config();
        c.modules.verifier = false;
        let (mut r, _) = rco(vec![Ok(move_plan(SpeedControl::ConstantSpeed, 4))], c);
        r.observe_view(frame(0, &[SMALL]));
        tick(&mut r, 0.0);
        r.observe_view(frame(
            1,
            &[
                SMALL,
                PixelBox {
                    x0: 10,
                    y0: 10,
                    x1: 30,
                    y1: 30,
                },
            ],
        ));
        tick(&mut r, 0.05);
        assert_eq!(r.stats().replans, 0);
    }

    #[test]
    fn the_wait_emits_only_stops_until_it_is_over() {
        let wait = MotionPlanReply {
            strategy: Strategy::StopObserveMove,
            steps: vec![],
            wait_s: Some(0.5),
            move_trigger: Some(MoveTrigger::NoImmediateHazard),
            rationale: String::new(),
        };
        let (mut r, calls) = rco(vec![Ok(wait)], config());
        r.observe_view(frame(0, &[SMALL]));
        // 0.5 s of 0.05 s steps, more than the step limit of 4: the wait refills S with stops.
        for i in 0..10 {
            let a = tick(&mut r, f64::from(i) * 0.05);
            assert_eq!(a.throttle, 0.0, "tick {i}");
            assert!(a.brake >= 0.8 - 1e-9, "tick {i}: {a:?}");
        }
        assert_eq!(calls.lock().unwrap().1, 1, "one plan for the whole wait");
        assert_eq!(r.stats().wait_ticks, 10);
        // Wait over, trigger holds (no immediate hazard): a new plan.
        tick(&mut r, 0.5);
        assert_eq!(calls.lock().unwrap().1, 2);
    }

    #[test]
    fn the_step_limit_is_respected() {
        let (mut r, _) = rco(
            vec![Ok(move_plan(SpeedControl::ConstantSpeed, 10))],
            config(),
        );
        r.observe_view(frame(0, &[SMALL]));
        for i in 0..4 {
            tick(&mut r, f64::from(i) * 0.05);
        }
        assert_eq!(r.stats().plans, 1);
        assert_eq!(r.stats().truncated_steps, 6);
        tick(&mut r, 0.2);
        assert_eq!(r.stats().plans, 2, "S held at most 4 steps");
    }

    #[test]
    fn a_reasoner_error_brakes_then_replans() {
        let (mut r, _) = rco(
            vec![
                Err(ReasonerError::InvalidReply("not JSON".into())),
                Ok(move_plan(SpeedControl::ConstantSpeed, 2)),
            ],
            config(),
        );
        r.observe_view(frame(0, &[SMALL]));
        let a = tick(&mut r, 0.0);
        assert_eq!(r.stats().reasoner_errors, 1);
        assert_eq!((a.throttle, a.brake), (0.0, 0.8));
        assert!(
            r.trace()[0]
                .fallback
                .as_deref()
                .is_some_and(|f| f.contains("not JSON"))
        );
        // Still decelerating to zero within fallback_s (0.5 s).
        let a = tick(&mut r, 0.3);
        assert_eq!((a.throttle, a.brake), (0.0, 0.8));
        assert_eq!(r.stats().fallback_ticks, 1);
        // Then a new plan.
        let a = tick(&mut r, 0.55);
        assert!((a.throttle - 0.7).abs() < 1e-9, "{a:?}");
    }

    #[test]
    fn control_returns_after_the_release_frames() {
        let (mut r, _) = rco(vec![], config());
        r.observe_view(frame(0, &[SMALL]));
        for i in 1..10 {
            r.observe_view(frame(i, &[]));
            assert!(r.overriding(), "frame {i}");
        }
        r.observe_view(frame(10, &[]));
        assert!(!r.overriding());
        assert_eq!(tick(&mut r, 1.0), BASE);
        assert_eq!(r.stats().handovers, 1);
    }

    #[test]
    fn ablating_the_planner_passes_the_base_action_through_the_constraints() {
        let mut c = config();
        c.modules.short_term_planner = false;
        c.modules.safety_constraints = false;
        let (mut r, calls) = rco(vec![], c);
        r.observe_view(frame(0, &[SMALL]));
        assert_eq!(tick(&mut r, 0.0), BASE);
        assert_eq!(*calls.lock().unwrap(), (0, 0, 0));
    }
}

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

use crate::agent::Observation;
use crate::kinds::atmosphere::{Daylight, Weather};
use crate::perception::{CameraView, Detection};
use crate::rco::RcoConfig;
use crate::rco::action_condition_verifier::{FrameConditions, assess};
use crate::rco::action_mapping::SteeringPid;
use crate::rco::hazard_inference::Strategy;
use crate::rco::reasoner::Reasoner;
use crate::rco::safety_constraint_module::{self as sc, Measurements, SafetyConstraints};
use crate::rco::scene::{EgoBrief, FrameView, NavigationBrief, Surroundings};
use crate::rco::short_term_motion_planner::{MoveTrigger, PlannedStep};
use crate::rco::signal_heads::SignalMemory;
use crate::rco::trace::{RcoStats, TickTrace};
use crate::vehicle::{Action, EgoState};

mod constraints;
mod frame_view;
mod plan_act;
#[cfg(test)]
mod tests;

pub use constraints::fallback_constraints;

/// A change of who drives, as [`Rco::observe`] reports it.
#[derive(Debug, Clone, PartialEq)]
pub enum Handover {
    /// A deficit is seen: LLM-RCO takes over.
    ToRco,
    /// No deficit for the release frames: control goes back to the base agent.
    ToBase {
        /// Why.
        reason: String,
    },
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
    /// The throttle sent at the last control tick, whoever drove (Table A.1's throttle_{t−1}).
    last_throttle: f64,
    /// The control period (s), from the last tick.
    control_dt_s: f64,
    constraints: Option<(SafetyConstraints, f64)>,
    fallback_until_s: f64,
    pid: SteeringPid,
    standstill_since_s: Option<f64>,
    /// Route distance of the junction entry where a stop-observe-move ended with the junction
    /// clear.
    observed_junction_s: Option<f64>,
    /// The last state read on a head governing the approach.
    signal_memory: SignalMemory,
    stats: RcoStats,
    trace: Vec<TickTrace>,
    /// The record of the last overriding tick, if the last `act` overrode.
    this_tick: Option<TickTrace>,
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
            last_throttle: 0.0,
            control_dt_s: 0.05,
            constraints: None,
            fallback_until_s: f64::NEG_INFINITY,
            pid: SteeringPid::default(),
            standstill_since_s: None,
            observed_junction_s: None,
            signal_memory: SignalMemory::default(),
            stats,
            trace: Vec::new(),
            this_tick: None,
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

    /// The reasoner's ledger of calls, if it makes any.
    pub fn ledger(&self) -> Option<crate::rco::ledger::ReasonerLedger> {
        self.reasoner.ledger()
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

    /// What the last [`Rco::act`] did while overriding: its plan, denial, fallback, step and
    /// the constraints that fired; none when it left the base agent in control.
    pub fn this_tick(&self) -> Option<&TickTrace> {
        self.this_tick.as_ref()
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

    /// Takes in one perception frame (all three cameras); says when control changes hands.
    pub fn observe(
        &mut self,
        time_s: f64,
        ego: &EgoState,
        cameras: &[CameraView],
        detections: &[Detection],
        stop_line_m: Option<f64>,
    ) -> Option<Handover> {
        let view = self.frame_view(
            self.frame_index,
            time_s,
            ego,
            cameras,
            detections,
            stop_line_m,
        );
        self.observe_view(view)
    }

    /// Takes in one prepared frame view; says when control changes hands.
    pub fn observe_view(&mut self, view: FrameView) -> Option<Handover> {
        let mut handover = None;
        self.frame_index = view.index + 1;
        self.conditions = assess(self.history.back(), &view, &self.config.verifier);
        if view.regions.is_empty() {
            self.frames_clear += 1;
            if self.overriding && self.frames_clear >= self.config.release_frames {
                self.overriding = false;
                self.end_plan("released");
                self.sequence.clear();
                self.plan = None;
                self.running = None;
                self.reason = format!(
                    "no deficit for {} frames: control back to the base agent",
                    self.frames_clear
                );
                handover = Some(Handover::ToBase {
                    reason: self.reason.clone(),
                });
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
                handover = Some(Handover::ToRco);
            }
        }
        self.history.push_back(view);
        while self.history_overfull() {
            self.history.pop_front();
        }
        handover
    }

    fn standstill_s(&self, t: f64) -> f64 {
        self.standstill_since_s.map_or(0.0, |s| (t - s).max(0.0))
    }

    /// This tick's action: the base agent's while not overriding, LLM-RCO's while overriding.
    pub fn act(&mut self, obs: &Observation<'_>, base: Action) -> Action {
        self.this_tick = None;
        self.control_dt_s = obs.dt_s;
        let t = obs.time_s;
        if obs.ego.speed_mps.abs() < 0.1 {
            self.standstill_since_s.get_or_insert(t);
        } else {
            self.standstill_since_s = None;
        }
        let nav = obs.navigation;
        let ego = obs.ego;
        if !self.overriding {
            // The signal memory is fed every new frame, whoever drives: a red read on the
            // approach must still hold when control passes to LLM-RCO at the line. Only a
            // new frame needs the brief.
            if let Some(frame) = self.history.back()
                && self.signal_memory.is_new(frame.index)
            {
                let target = self.pid.target_point(nav, &ego);
                let brief = NavigationBrief::new(nav, &ego, target);
                feed_signal_memory(&mut self.signal_memory, frame, &brief, t);
            }
            self.last_throttle = base.throttle;
            return base;
        }
        let Some(frame) = self.history.back().cloned() else {
            self.last_throttle = base.throttle;
            return base;
        };
        let target = self.pid.target_point(nav, &ego);
        let mut brief = NavigationBrief::new(nav, &ego, target);
        self.remember_signal(&frame, &mut brief, t);
        self.stats.override_ticks += 1;
        let mut ego_brief = EgoBrief::from(&ego);
        ego_brief.standstill_s = self.standstill_s(t);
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
            self.trace.push(tick.clone());
        }
        self.this_tick = Some(tick);
        self.last_throttle = action.throttle;
        action
    }

    /// Feeds a new `frame` to the signal memory and tells `brief`'s next junction what it
    /// remembers once the governing head is out of view.
    fn remember_signal(&mut self, frame: &FrameView, brief: &mut NavigationBrief, t: f64) {
        if self.signal_memory.is_new(frame.index) {
            feed_signal_memory(&mut self.signal_memory, frame, brief, t);
        }
        if let Some(j) = brief.next_junction.as_mut() {
            let junction_s = brief.progress_m + j.entry_m;
            j.light_last_read = self.signal_memory.recall(junction_s, t, frame.index);
        }
    }

    /// Counts how the current plan, if any, ended.
    fn end_plan(&mut self, why: &'static str) {
        if self.plan.is_some() {
            *self.stats.plan_ends.entry(why).or_default() += 1;
        }
    }

    /// The duration of one step of S (s): the configured one, else one control step.
    fn step_s(&self) -> f64 {
        self.config.step_s.unwrap_or(self.control_dt_s)
    }
}

/// Feeds `frame` to `memory` for the junction ahead in `brief`, if any.
fn feed_signal_memory(
    memory: &mut SignalMemory,
    frame: &FrameView,
    brief: &NavigationBrief,
    t: f64,
) {
    if let Some(j) = brief.next_junction {
        memory.observe(frame, brief, &j, brief.progress_m + j.entry_m, t);
    }
}

//! Unit tests of the plan/act machine with a scripted reasoner: planning on an empty S, denials,
//! waits, the step limit, fallbacks, hand-back and ablations.

use std::collections::VecDeque;

use super::*;
use crate::agent::Navigation;
use crate::control::LanePath;
use crate::deficit::PixelBox;
use crate::rco::action_mapping::DrivingBehavior;
use crate::rco::action_mapping::{HighLevelAction, SpeedControl};
use crate::rco::hazard_inference::HazardInferenceReply;
use crate::rco::hazard_inference::HazardInferenceRequest;
use crate::rco::reasoner::ReasonerError;
use crate::rco::reasoner::SafetyConstraintRequest;
use crate::rco::scene::DeficitRegion;
use crate::rco::short_term_motion_planner::MotionPlanRequest;
use crate::rco::short_term_motion_planner::{Condition, MotionPlanReply};
use crate::render::Pinhole;
use std::sync::{Arc, Mutex};

/// A scripted reasoner: plans from a queue, counts calls, keeps the times of the frames each
/// hazard inference was shown.
struct Scripted {
    plans: Arc<Mutex<VecDeque<Result<MotionPlanReply, ReasonerError>>>>,
    calls: Arc<Mutex<(u32, u32, u32)>>,
    shown: Arc<Mutex<Vec<Vec<f64>>>>,
    /// The next junction of each motion-planning request.
    junctions: Arc<Mutex<Vec<Option<crate::rco::scene::JunctionBrief>>>>,
}

impl Reasoner for Scripted {
    fn name(&self) -> String {
        "scripted".into()
    }
    fn hazard_inference(
        &mut self,
        request: &HazardInferenceRequest,
    ) -> Result<HazardInferenceReply, ReasonerError> {
        self.calls.lock().unwrap().0 += 1;
        self.shown
            .lock()
            .unwrap()
            .push(request.frames.iter().map(|f| f.time_s).collect());
        Ok(HazardInferenceReply {
            hazards: vec![],
            strategy: Strategy::Move,
            rationale: "scripted".into(),
        })
    }
    fn motion_planning(
        &mut self,
        request: &MotionPlanRequest,
    ) -> Result<MotionPlanReply, ReasonerError> {
        self.calls.lock().unwrap().1 += 1;
        self.junctions
            .lock()
            .unwrap()
            .push(request.navigation.next_junction);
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
    let (r, calls, _) = rco_shown(plans, config);
    (r, calls)
}

type Shown = Arc<Mutex<Vec<Vec<f64>>>>;

fn rco_shown(
    plans: Vec<Result<MotionPlanReply, ReasonerError>>,
    config: RcoConfig,
) -> (Rco, Calls, Shown) {
    let calls = Arc::new(Mutex::new((0, 0, 0)));
    let shown = Arc::new(Mutex::new(Vec::new()));
    let r = Scripted {
        plans: Arc::new(Mutex::new(plans.into())),
        calls: calls.clone(),
        shown: shown.clone(),
        junctions: Arc::default(),
    };
    (
        Rco::new(config, Box::new(r), Weather::Clear, Daylight::Noon),
        calls,
        shown,
    )
}

fn config() -> RcoConfig {
    RcoConfig {
        step_s: Some(0.05),
        step_limit: 4,
        ..Default::default()
    }
}

fn frame(index: u64, boxes: &[PixelBox]) -> FrameView {
    let cal = Pinhole::test_front();
    FrameView {
        index,
        time_s: index as f64 * 0.1,
        ego: EgoBrief {
            speed_mps: 5.0,
            ..Default::default()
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
        stop_line_m: None,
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
        lanes_beside: vec![],
        crosswalks_s_m: vec![],
        lane_width_m: 3.5,
        junctions: vec![],
    }
}

fn ego() -> EgoState {
    EgoState {
        speed_mps: 5.0,
        ..Default::default()
    }
}

const BASE: Action = Action {
    throttle: 0.33,
    brake: 0.0,
    steer: 0.0,
};

fn tick(r: &mut Rco, t: f64) -> Action {
    tick_with(r, t, BASE)
}

fn tick_with(r: &mut Rco, t: f64, base: Action) -> Action {
    let nav = nav();
    let obs = Observation {
        time_s: t,
        dt_s: 0.05,
        ego: ego(),
        detections: &[],
        perception_frame: 0,
        views: &[],
        stop_line_m: None,
        navigation: &nav,
        privileged: None,
    };
    r.act(&obs, base)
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

#[test]
fn a_stop_observe_move_wait_given_without_steps_waits_instead_of_replanning() {
    // The reply names a 1 s wait and no steps; no immediate hazard is observed.
    let wait = MotionPlanReply {
        strategy: Strategy::StopObserveMove,
        steps: vec![],
        wait_s: Some(1.0),
        move_trigger: Some(MoveTrigger::DeficitGone),
        rationale: "wait".into(),
    };
    let (mut r, calls) = rco(vec![Ok(wait)], config());
    for k in 0..20u64 {
        if k % 2 == 0 {
            r.observe_view(frame(k / 2, &[SMALL]));
        }
        let a = tick(&mut r, k as f64 * 0.05);
        assert!(a.brake > 0.0 && a.throttle == 0.0, "tick {k}: {a:?}");
    }
    assert_eq!(calls.lock().unwrap().1, 1, "one plan for the whole wait");
    assert_eq!(r.stats().replans, 0);
    assert_eq!(r.stats().wait_ticks, 20);
}

#[test]
fn hazard_inference_is_shown_frames_a_second_apart_by_default() {
    let mut c = config();
    c.step_s = None;
    let (mut r, _, shown) = rco_shown(vec![], c);
    // Five seconds of frames at 10 Hz, then a deficit appears.
    for i in 0..50u64 {
        r.observe_view(frame(i, &[]));
    }
    r.observe_view(frame(50, &[SMALL]));
    tick(&mut r, 5.0);
    let times = shown.lock().unwrap()[0].clone();
    let want = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert_eq!(times.len(), 5, "{times:?}");
    for (t, w) in times.iter().zip(want) {
        assert!((t - w).abs() < 1e-6, "{times:?}");
    }
}

#[test]
fn one_pair_runs_per_control_step_and_the_plan_ends_are_counted() {
    let mut c = config();
    c.step_s = None;
    let (mut r, _) = rco(vec![Ok(move_plan(SpeedControl::Acceleration, 3))], c);
    r.observe_view(frame(0, &[SMALL]));
    for k in 0..3 {
        tick(&mut r, f64::from(k) * 0.05);
    }
    assert_eq!(
        r.stats().speed_controls["acceleration"],
        3,
        "one pair per 0.05 s tick"
    );
    // S is empty: the next tick ends the plan as exhausted and plans again.
    tick(&mut r, 0.15);
    assert_eq!(r.stats().plans, 2);
    assert_eq!(r.stats().plan_ends["exhausted"], 1);
}

#[test]
fn the_previous_throttle_of_table_a1_is_the_one_sent_last_whoever_drove() {
    let (mut r, _) = rco(vec![Ok(move_plan(SpeedControl::Acceleration, 3))], config());
    r.observe_view(frame(0, &[]));
    // The base agent drives with throttle 0.5; then a deficit hands control over.
    let base = Action {
        throttle: 0.5,
        brake: 0.0,
        steer: 0.0,
    };
    assert_eq!(tick_with(&mut r, 0.0, base), base);
    r.observe_view(frame(1, &[SMALL]));
    let a = tick_with(&mut r, 0.05, base);
    assert!((a.throttle - 0.7).abs() < 1e-9, "0.5 + 0.2: {a:?}");
}

#[test]
fn a_red_read_while_the_base_agent_drove_reaches_the_planner_once_the_head_is_out_of_view() {
    let junctions = Arc::new(Mutex::new(Vec::new()));
    let mut r = Rco::new(
        config(),
        Box::new(Scripted {
            plans: Arc::default(),
            calls: Arc::default(),
            shown: Arc::default(),
            junctions: junctions.clone(),
        }),
        Weather::Clear,
        Daylight::Noon,
    );
    // A junction 30 m ahead of the car (the route starts 10 m behind it).
    let mut nav = nav();
    nav.junctions.push(crate::agent::JunctionAhead {
        s_m: 44.0,
        stop_line_s_m: 40.0,
        turn: crate::town::Turn::Straight,
        control: None,
        centre: [40.0, 0.0],
        radius_m: 8.0,
        roundabout: false,
    });
    fn obs(t: f64, nav: &Navigation) -> Observation<'_> {
        Observation {
            time_s: t,
            dt_s: 0.05,
            ego: ego(),
            detections: &[],
            perception_frame: 0,
            views: &[],
            stop_line_m: None,
            navigation: nav,
            privileged: None,
        }
    }
    // No deficit: the base agent drives while the head over the lane beyond the line shows red.
    let mut seen = frame(0, &[]);
    seen.detections
        .push(crate::rco::scene::DetectionBrief::test_head(
            45.0,
            -1.0,
            Some(crate::town::LightState::Red),
        ));
    r.observe_view(seen);
    assert_eq!(r.act(&obs(0.0, &nav), BASE), BASE);
    // A deficit appears; the head is out of view: LLM-RCO plans with the red it read.
    r.observe_view(frame(1, &[SMALL]));
    r.act(&obs(0.1, &nav), BASE);
    let planned = junctions.lock().unwrap().clone();
    let j = planned
        .first()
        .copied()
        .flatten()
        .expect("the planner was told of the junction");
    let read = j.light_last_read.expect("the red read is remembered");
    assert_eq!(read.state, crate::town::LightState::Red);
    assert!((read.age_s - 0.1).abs() < 1e-9, "{read:?}");
}

//! Unit tests of the rules reasoner's planner: which signal head governs, waiting at the
//! line, braking for reds.

use super::junction::governing_light;
use super::*;
use crate::agent::JunctionControl;
use crate::deficit::PixelBox;
use crate::kinds::ObjectClass;
use crate::kinds::atmosphere::{Daylight, Weather};
use crate::rco::action_mapping::{DrivingBehavior, SpeedControl};
use crate::rco::hazard_inference::{HazardInferenceReply, Strategy};
use crate::rco::scene::{DetectionBrief, EgoBrief, JunctionBrief, LightSighting, Surroundings};
use crate::rco::scene::{FrameView, NavigationBrief};
use crate::rco::short_term_motion_planner::MotionPlanRequest;
use crate::rco::short_term_motion_planner::ObservedConditions;
use crate::rco::signal_heads::RED_MEMORY_S;
use crate::town::LightState;
use crate::town::network::Turn;

fn light(x: f64, y: f64, state: LightState) -> DetectionBrief {
    DetectionBrief::test_head(x, y, Some(state))
}

/// Straight ahead on a signalised approach, the stop line `line_m` ahead, at `v` m/s.
fn request(line_m: f64, v: f64, lights: Vec<DetectionBrief>) -> MotionPlanRequest {
    let ego = EgoBrief {
        speed_mps: v,
        ..Default::default()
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
                control: Some(JunctionControl::Signal),
                stopped_and_observed: false,
                light_last_read: None,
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
            stop_line_m: None,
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

/// The request of `request` with no map priors: the junction's control is not known.
fn unmapped(line_m: f64, v: f64, detections: Vec<DetectionBrief>) -> MotionPlanRequest {
    let mut r = request(line_m, v, detections);
    if let Some(j) = r.navigation.next_junction.as_mut() {
        j.control = None;
    }
    r
}

#[test]
fn without_map_priors_the_brief_says_nothing_of_the_control() {
    let r = unmapped(20.0, 10.0, vec![]);
    let json = serde_json::to_string(&r.navigation).unwrap();
    assert!(!json.contains("control"), "{json}");
    let mapped = serde_json::to_string(&request(20.0, 10.0, vec![]).navigation).unwrap();
    assert!(mapped.contains("\"control\":\"signal\""), "{mapped}");
}

#[test]
fn without_map_priors_a_seen_head_is_obeyed_and_an_unseen_one_is_not_imagined() {
    // A red head over the lane: stop for it, as with the map.
    let r = unmapped(20.0, 10.0, vec![light(40.0, -1.0, LightState::Red)]);
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(
        plan.rationale.contains("red light seen"),
        "{}",
        plan.rationale
    );
    // Nothing seen: no light is assumed (the map would have said "not seen").
    let r = unmapped(20.0, 10.0, vec![]);
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(!plan.rationale.contains("light"), "{}", plan.rationale);
}

#[test]
fn without_map_priors_a_seen_stop_sign_is_stopped_at() {
    let sign = DetectionBrief {
        camera: 1,
        class: ObjectClass::StopSign,
        bbox: PixelBox {
            x0: 230,
            y0: 90,
            x1: 236,
            y1: 100,
        },
        car_xy_m: [12.0, -4.5],
        distance_m: 12.8,
        light: None,
    };
    let r = unmapped(10.0, 8.0, vec![sign]);
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(
        plan.rationale.contains("stop sign seen"),
        "{}",
        plan.rationale
    );
    assert!(
        plan.steps.iter().all(|s| !matches!(
            s.action.speed,
            SpeedControl::Acceleration | SpeedControl::QuickAcceleration
        )),
        "{plan:?}"
    );
}

/// A hazard-inference request of one frame with one deficit region, the junction's control
/// unknown (`unmapped`) or from the map.
fn hazard_request(
    region: crate::rco::scene::DeficitRegion,
    control: Option<JunctionControl>,
) -> crate::rco::hazard_inference::HazardInferenceRequest {
    let mut mp = request(3.0, 0.5, vec![]);
    if let Some(j) = mp.navigation.next_junction.as_mut() {
        j.control = control;
    }
    mp.frame.regions = vec![region];
    crate::rco::hazard_inference::HazardInferenceRequest {
        frames: vec![mp.frame.clone()],
        navigation: mp.navigation,
        surroundings: mp.surroundings,
        ego: mp.ego,
    }
}

#[test]
fn without_map_priors_a_tall_mask_at_the_junction_is_a_hidden_signal() {
    use crate::rco::hazard_inference::HazardObject;
    use crate::rco::scene::DeficitRegion;
    // A 6 m tall mask standing at the far side of the junction 3 m ahead.
    let tall = DeficitRegion {
        camera: 1,
        bbox: PixelBox {
            x0: 140,
            y0: 20,
            x1: 200,
            y1: 110,
        },
        area_fraction: 0.07,
        ground_car_m: Some([22.0, 2.0]),
        width_m: Some(6.0),
        height_m: Some(6.5),
    };
    let reply = RulesReasoner
        .hazard_inference(&hazard_request(tall, None))
        .expect("a reply");
    assert_eq!(reply.hazards[0].object, HazardObject::TrafficLight);
    assert_eq!(
        reply.strategy,
        Strategy::StopObserveMove,
        "{}",
        reply.rationale
    );
    // The map's word, when it is given, wins: an uncontrolled approach has no light.
    let reply = RulesReasoner
        .hazard_inference(&hazard_request(tall, Some(JunctionControl::None)))
        .expect("a reply");
    assert_eq!(reply.hazards[0].object, HazardObject::Unknown);
}

#[test]
fn a_cyclist_crossing_in_from_well_beside_the_road_is_stopped_for_when_it_will_meet_the_car() {
    use crate::rco::hazard_inference::HazardObject;
    use crate::rco::scene::DeficitRegion;
    // The car at 10 m/s; a bicycle-sized mask 8 m right of the path and 18 m ahead, which a
    // second earlier stood 12.5 m right of it: it closes on the path at 4.5 m/s and is in the
    // lane in about 1.3 s, when the car (1.6 s from the crossing point) gets there.
    let bike = |car: [f64; 2]| DeficitRegion {
        camera: 1,
        bbox: PixelBox {
            x0: 200,
            y0: 90,
            x1: 230,
            y1: 120,
        },
        area_fraction: 0.01,
        ground_car_m: Some(car),
        width_m: Some(1.8),
        height_m: Some(1.7),
    };
    let mut request = hazard_request(bike([18.0, -8.0]), None);
    request.ego.speed_mps = 10.0;
    request.navigation.next_junction = None;
    let mut now = request.frames[0].clone();
    now.ego.speed_mps = 10.0;
    now.ego.x_m = 10.0;
    now.time_s = 1.0;
    let mut before = now.clone();
    before.ego.x_m = 0.0;
    before.time_s = 0.0;
    // The same world point 1 s earlier, from where the car then stood: 28 m ahead.
    before.regions = vec![bike([28.0, -12.5])];
    request.frames = vec![before.clone(), now.clone()];
    let reply = RulesReasoner.hazard_inference(&request).expect("a reply");
    assert_eq!(reply.hazards[0].object, HazardObject::Bicycle);
    assert_eq!(
        reply.strategy,
        Strategy::StopObserveMove,
        "{}",
        reply.rationale
    );
    // The same cyclist standing still there is no hazard to the path.
    before.regions = vec![bike([28.0, -8.0])];
    request.frames = vec![before, now];
    let reply = RulesReasoner.hazard_inference(&request).expect("a reply");
    assert_eq!(reply.strategy, Strategy::Move, "{}", reply.rationale);
}

/// `unmapped` with a light read on the approach `age_s` ago and the head now out of view.
fn remembering(line_m: f64, v: f64, state: LightState, age_s: f64) -> MotionPlanRequest {
    let mut r = unmapped(line_m, v, vec![]);
    if let Some(j) = r.navigation.next_junction.as_mut() {
        j.light_last_read = Some(LightSighting { state, age_s });
    }
    r
}

#[test]
fn a_red_read_on_the_approach_holds_once_the_head_is_out_of_view() {
    // At rest at the line, the head above the cameras' view: the red read 5 s ago holds.
    let mut r = remembering(0.5, 0.0, LightState::Red, 5.0);
    r.ego.standstill_s = 5.0;
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(
        plan.rationale.contains("red light remembered"),
        "{}",
        plan.rationale
    );
    assert!(
        plan.steps
            .iter()
            .all(|s| s.action.behavior == DrivingBehavior::Stop),
        "{plan:?}"
    );
    // Nothing remembered and nothing seen: the car moves off (the regression this memory
    // fixes).
    let mut r = unmapped(0.5, 0.0, vec![]);
    r.ego.standstill_s = 5.0;
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(
        plan.steps
            .iter()
            .any(|s| s.action.behavior != DrivingBehavior::Stop),
        "{plan:?}"
    );
    // A yellow read and lost is followed by a red: still stopped for when it can be.
    let r = remembering(25.0, 8.0, LightState::Yellow, 3.0);
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(plan.rationale.contains("red light"), "{}", plan.rationale);
    // A head seen in the frame wins over the memory.
    let mut r = remembering(0.5, 0.0, LightState::Red, 5.0);
    r.frame
        .detections
        .push(light(20.0, -1.0, LightState::Green));
    r.ego.standstill_s = 5.0;
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(!plan.rationale.contains("red light"), "{}", plan.rationale);
}

#[test]
fn a_stale_red_memory_makes_the_junction_an_all_way_stop() {
    // Rolling toward the line with a red read long ago: stop at the line first.
    let r = remembering(6.0, 3.0, LightState::Red, RED_MEMORY_S + 1.0);
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(!plan.rationale.contains("red light"), "{}", plan.rationale);
    assert!(
        plan.rationale.contains("all-way stop"),
        "{}",
        plan.rationale
    );
    // Stopped there long enough with the junction clear: it goes.
    let mut r = remembering(0.5, 0.0, LightState::Red, RED_MEMORY_S + 1.0);
    r.ego.standstill_s = RED_MEMORY_S;
    let plan = RulesReasoner.motion_planning(&r).expect("a plan");
    assert!(
        plan.steps
            .iter()
            .any(|s| s.action.behavior != DrivingBehavior::Stop),
        "{plan:?}"
    );
}

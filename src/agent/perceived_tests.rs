//! The base agents' decisions on hand-made observations: people in and beside the lane, and
//! the wait at a stop sign for a vehicle crossing the junction.

use super::*;
use crate::agent::{JunctionAhead, JunctionControl, Navigation};
use crate::control::LanePath;
use crate::deficit::PixelBox;
use crate::perception::Detection;
use crate::town::network::Turn;
use crate::vehicle::EgoState;

fn sedan() -> SedanParams {
    SedanParams {
        mass_kg: 1500.0,
        yaw_inertia_kg_m2: 2500.0,
        cg_to_front_m: 1.3,
        cg_to_rear_m: 1.6,
        drive_power_w: 100_000.0,
        drive_force_max_n: 6000.0,
        brake_force_max_n: 13_000.0,
        brake_front_share: 0.6,
        max_steer_rad: 0.6,
        steer_rate_rad_per_s: 1.0,
        cornering_stiffness_front_n_per_rad: 80_000.0,
        cornering_stiffness_rear_n_per_rad: 80_000.0,
        drag_area_m2: 0.7,
        rolling_coefficient: 0.015,
    }
}

fn pedestrian(x: f64, y: f64) -> Detection {
    Detection {
        camera: 1,
        class: ObjectClass::Pedestrian,
        bbox: PixelBox {
            x0: 150,
            y0: 100,
            x1: 160,
            y1: 140,
        },
        pixels: 300,
        car_xy_m: [x, y],
        distance_m: x.hypot(y),
        bearing_rad: y.atan2(x),
        light: None,
        lamp_pixels: 0,
    }
}

/// One tick of a `style` agent at 5 m/s on a straight road, seeing `detections`.
fn act(style: Style, detections: &[Detection]) -> (Action, String) {
    act_in_lane(style, 3.5, detections)
}

/// [`act`] in a town whose lanes are `lane_width_m` wide.
fn act_in_lane(style: Style, lane_width_m: f64, detections: &[Detection]) -> (Action, String) {
    let nav = Navigation {
        path: LanePath::new(vec![[-10.0, 0.0], [300.0, 0.0]], false),
        progress_m: 10.0,
        speed_limit_mps: 13.9,
        lanes_beside: vec![],
        crosswalks_s_m: vec![],
        lane_width_m,
        junctions: vec![],
    };
    let obs = Observation {
        time_s: 1.0,
        dt_s: 0.05,
        ego: EgoState {
            speed_mps: 5.0,
            ..Default::default()
        },
        detections,
        perception_frame: 0,
        views: &[],
        stop_line_m: None,
        navigation: &nav,
        privileged: None,
    };
    let mut agent = PerceivedAgent::new(style, &sedan());
    let action = agent.act(&obs);
    (action, agent.last_reason().to_owned())
}

#[test]
fn a_person_in_the_lane_is_stopped_for_and_one_on_the_kerb_is_passed_slowly() {
    for style in [Style::Aggressive, Style::Cautious] {
        // In the lane, 6 m ahead of the car's centre: hard braking.
        let (a, why) = act(style, &[pedestrian(6.0, -1.0)]);
        assert!(
            a.brake > 0.99 && a.throttle == 0.0,
            "{style:?}: {a:?} ({why})"
        );
        // On the kerb beside the lane, as close: slowed for (to 3 m/s), not stopped for.
        let (a, why) = act(style, &[pedestrian(6.0, -2.8)]);
        assert!(why.contains("passing a pedestrian"), "{style:?}: {why}");
        assert!(a.brake <= 0.5, "{style:?}: {a:?} ({why})");
    }
}

#[test]
fn whether_a_person_is_in_the_lane_follows_the_towns_lane_width() {
    for style in [Style::Aggressive, Style::Cautious] {
        // 2.1 m out: in a 3.5 m lane (half of it and a person's radius: 2.15 m) ...
        let (a, why) = act_in_lane(style, 3.5, &[pedestrian(6.0, -2.1)]);
        assert!(a.brake > 0.99, "{style:?}: {a:?} ({why})");
        // ... but on the pavement beside a 3 m lane (1.9 m), as in `oldtown`.
        let (a, why) = act_in_lane(style, 3.0, &[pedestrian(6.0, -2.1)]);
        assert!(why.contains("passing a pedestrian"), "{style:?}: {why}");
        assert!(a.brake <= 0.5, "{style:?}: {a:?} ({why})");
        let (a, why) = act_in_lane(style, 3.0, &[pedestrian(6.0, -1.8)]);
        assert!(a.brake > 0.99, "{style:?}: {a:?} ({why})");
    }
}

fn seen(class: ObjectClass, x: f64, y: f64) -> Detection {
    Detection {
        class,
        ..pedestrian(x, y)
    }
}

/// A `style` agent standing at a stop line with a junction (centre 8 m ahead, clearance 6 m)
/// beyond it, for `seconds`, seeing the sign and what `cross` puts in each frame at `t`;
/// returns the last action and why.
fn wait_at_stop_sign(
    style: Style,
    seconds: f64,
    cross: impl Fn(f64) -> Vec<Detection>,
) -> (Action, String) {
    let nav = Navigation {
        path: LanePath::new(vec![[-10.0, 0.0], [300.0, 0.0]], false),
        progress_m: 10.0,
        speed_limit_mps: 13.9,
        lanes_beside: vec![],
        crosswalks_s_m: vec![],
        lane_width_m: 3.5,
        junctions: vec![JunctionAhead {
            s_m: 13.0,
            stop_line_s_m: 10.0 + FRONT_BUMPER_M + 0.5,
            turn: Turn::Straight,
            control: Some(JunctionControl::Stop),
            centre: [8.0, 0.0],
            radius_m: 6.0,
            roundabout: false,
        }],
    };
    drive_frames(style, &nav, 0.0, seconds, |t| {
        let mut detections = vec![seen(ObjectClass::StopSign, 3.0, -3.0)];
        detections.extend(cross(t));
        detections
    })
}

/// A `style` agent driven for `seconds` of 20 Hz ticks at `speed_mps` (its pose fixed at the
/// origin), with 10 Hz frames whose detections `frame_at` gives for each frame's time; returns
/// the last action and why.
fn drive_frames(
    style: Style,
    nav: &Navigation,
    speed_mps: f64,
    seconds: f64,
    frame_at: impl Fn(f64) -> Vec<Detection>,
) -> (Action, String) {
    let mut agent = PerceivedAgent::new(style, &sedan());
    let mut out = (Action::FULL_BRAKE, String::new());
    let ticks = (seconds / 0.05).round() as u64;
    for k in 0..=ticks {
        // Frames at 10 Hz: every other tick.
        let frame = k / 2;
        let detections = frame_at(frame as f64 * 0.1);
        let obs = Observation {
            time_s: k as f64 * 0.05,
            dt_s: 0.05,
            ego: EgoState {
                speed_mps,
                ..Default::default()
            },
            detections: &detections,
            perception_frame: frame,
            views: &[],
            stop_line_m: None,
            navigation: nav,
            privileged: None,
        };
        out = (agent.act(&obs), agent.last_reason().to_owned());
    }
    out
}

#[test]
fn after_the_stop_the_car_waits_for_a_vehicle_crossing_the_junction() {
    for style in [Style::Aggressive, Style::Cautious] {
        // Nothing coming: it goes after its 1.5 s stop.
        let (a, why) = wait_at_stop_sign(style, 2.0, |_| vec![]);
        assert!(a.throttle > 0.0, "{style:?}: {a:?} ({why})");
        // A car crossing from the right at 8 m/s, through the junction's centre at t = 2 s.
        let crossing = |t: f64| vec![seen(ObjectClass::Vehicle, 8.0, -16.0 + 8.0 * t)];
        let (a, why) = wait_at_stop_sign(style, 2.0, crossing);
        assert!(
            why.starts_with("yielding at a stop sign"),
            "{style:?}: {why}"
        );
        assert_eq!(a.throttle, 0.0, "{style:?}: {a:?}");
        // Once it has crossed and gone (past the junction, driving away), the car goes.
        let (a, why) = wait_at_stop_sign(style, 4.0, crossing);
        assert!(a.throttle > 0.0, "{style:?}: {a:?} ({why})");
        // A car waiting at its own line on the cross street does not hold the car up.
        let (a, why) =
            wait_at_stop_sign(style, 2.0, |_| vec![seen(ObjectClass::Vehicle, 8.0, -9.0)]);
        assert!(a.throttle > 0.0, "{style:?}: {a:?} ({why})");
    }
}

#[test]
fn the_cautious_agent_brakes_for_a_cyclist_that_will_cross_its_lane() {
    let nav = Navigation {
        path: LanePath::new(vec![[-10.0, 0.0], [300.0, 0.0]], false),
        progress_m: 10.0,
        speed_limit_mps: 13.9,
        lanes_beside: vec![],
        crosswalks_s_m: vec![],
        lane_width_m: 3.5,
        junctions: vec![],
    };
    // From the right, 7 m ahead, toward the lane at 5 m/s: 3.5 m right of it at 0.5 s.
    let drive = |style| {
        drive_frames(style, &nav, 5.0, 0.5, |t| {
            vec![seen(ObjectClass::Bicycle, 7.0, -6.0 + 5.0 * t)]
        })
    };
    let (a, why) = drive(Style::Cautious);
    // Its predicted place in 1 s, 7 m ahead of the centre: 4.1 m from the bumper, inside
    // the safety controller's margin (max(3 m, 5 m/s × 1 s)).
    assert!(why.contains("free distance 4.1 m"), "{why}");
    assert!(a.brake > 0.99, "{a:?} ({why})");
    // Where it is now it is outside the corridor: the aggressive agent, which does not
    // predict, drives on.
    let (a, why) = drive(Style::Aggressive);
    assert!(a.brake == 0.0, "{a:?} ({why})");
}

/// A `style` agent standing 1 m before a roundabout's entry (ring centre 20 m ahead, clearance
/// 15 m), for `seconds`, seeing what `ring` puts in each frame at `t`.
fn wait_at_roundabout(
    style: Style,
    seconds: f64,
    ring: impl Fn(f64) -> Vec<Detection>,
) -> (Action, String) {
    let nav = Navigation {
        path: LanePath::new(vec![[-10.0, 0.0], [300.0, 0.0]], false),
        progress_m: 10.0,
        speed_limit_mps: 11.1,
        lanes_beside: vec![],
        crosswalks_s_m: vec![],
        lane_width_m: 3.5,
        junctions: vec![JunctionAhead {
            s_m: 10.0 + FRONT_BUMPER_M + 1.0,
            stop_line_s_m: 9.0 + FRONT_BUMPER_M,
            turn: Turn::Straight,
            control: Some(JunctionControl::None),
            centre: [20.0 + FRONT_BUMPER_M, 0.0],
            radius_m: 15.0,
            roundabout: true,
        }],
    };
    drive_frames(style, &nav, 0.0, seconds, ring)
}

#[test]
fn before_a_roundabout_the_car_gives_way_to_a_vehicle_on_the_ring() {
    for style in [Style::Aggressive, Style::Cautious] {
        // An empty ring: it goes.
        let (a, why) = wait_at_roundabout(style, 1.0, |_| vec![]);
        assert!(a.throttle > 0.0, "{style:?}: {a:?} ({why})");
        // A car circulating on the ring, 9 m from its centre, coming round from the left.
        let circulating = |t: f64| {
            let angle = std::f64::consts::FRAC_PI_2 - 0.6 * t;
            let c = 20.0 + FRONT_BUMPER_M;
            vec![seen(
                ObjectClass::Vehicle,
                c + 9.0 * angle.cos(),
                9.0 * angle.sin(),
            )]
        };
        let (a, why) = wait_at_roundabout(style, 1.0, circulating);
        assert!(
            why.starts_with("giving way at a roundabout"),
            "{style:?}: {why}"
        );
        assert_eq!(a.throttle, 0.0, "{style:?}: {a:?}");
        // A car standing at another entry does not hold it up.
        let (a, why) = wait_at_roundabout(style, 1.0, |_| {
            vec![seen(ObjectClass::Vehicle, 20.0 + FRONT_BUMPER_M, 16.0)]
        });
        assert!(a.throttle > 0.0, "{style:?}: {a:?} ({why})");
    }
}

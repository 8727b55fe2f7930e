//! Passing a standing vehicle: when a pass starts, what holds it back, and its path.

use super::*;
use crate::agent::{JunctionAhead, LaneBeside};
use crate::control::LanePath;
use crate::town::Turn;

/// A straight route east along y = 0, with a lane 3.5 m to its left all the way.
fn nav(progress_m: f64) -> Navigation {
    Navigation {
        path: LanePath::new(vec![[0.0, 0.0], [400.0, 0.0]], false),
        progress_m,
        speed_limit_mps: 13.9,
        junctions: vec![],
        crosswalks_s_m: vec![],
        lane_width_m: 3.5,
        lanes_beside: vec![LaneBeside {
            from_s_m: 0.0,
            to_s_m: 400.0,
            offset_m: 3.5,
        }],
    }
}

fn ego_at(x_m: f64) -> EgoState {
    EgoState {
        x_m,
        ..EgoState::default()
    }
}

fn car(at: [f64; 2], vx_mps: f64) -> RoadUser {
    RoadUser {
        at,
        velocity_mps: [vx_mps, 0.0],
        size_m: [4.5, 1.8],
    }
}

/// Holds short of the car standing at x = 100 until it has stood long enough, then passes.
fn waits_then_passes(users: &[RoadUser]) -> (Passing, Advice) {
    let mut p = Passing::default();
    let first = p.advise(&nav(80.0), &ego_at(80.0), 0.0, users);
    let (_, gap) = first.hold.expect("holds short of it");
    assert!(
        (gap - (100.0 - 2.25 - 80.0 - FRONT_BUMPER_M)).abs() < 0.1,
        "{gap}"
    );
    assert!(first.navigation.is_none());
    // Seen every half second while the car stands behind it.
    for k in 1..12 {
        let later = p.advise(&nav(80.0), &ego_at(80.0), 0.5 * f64::from(k), users);
        assert!(later.hold.is_some() && later.navigation.is_none());
    }
    let go = p.advise(&nav(80.0), &ego_at(80.0), STOOD_S + 0.1, users);
    (p, go)
}

#[test]
fn a_car_standing_in_the_lane_is_passed_in_the_lane_beside_after_it_has_stood() {
    let standing = [car([100.0, 0.0], 0.0)];
    let (mut p, go) = waits_then_passes(&standing);
    let nav_go = go.navigation.expect("the pass starts");
    assert!(p.passing());
    assert_eq!(go.speed_cap_mps, Some(PASS_MPS));
    // Beside the car the path is the lane beside; it starts where the car is and ends on the
    // route again.
    let beside = nav_go.path.project([100.0, 3.5]).expect("projects");
    assert!(beside.lateral_m.abs() < 0.05, "{beside:?}");
    assert!(nav_go.path.project([80.0, 0.0]).unwrap().lateral_m.abs() < 0.05);
    assert!(nav_go.path.project([140.0, 0.0]).unwrap().lateral_m.abs() < 0.05);
    // Past the car and back in its lane, the route's own navigation returns.
    let done = p.advise(&nav(130.0), &ego_at(130.0), 20.0, &standing);
    assert!(done.navigation.is_none() && !p.passing());
}

#[test]
fn no_pass_while_the_lane_beside_is_taken() {
    // A car coming up from 30 m behind at 15 m/s in the lane beside.
    let users = [car([100.0, 0.0], 0.0), car([50.0, 3.5], 15.0)];
    let (_, go) = waits_then_passes(&users);
    assert!(go.navigation.is_none() && go.hold.is_some());
    // One standing in it beside the car too.
    let users = [car([100.0, 0.0], 0.0), car([104.0, 3.5], 0.0)];
    let (_, go) = waits_then_passes(&users);
    assert!(go.navigation.is_none() && go.hold.is_some());
    // One far ahead in it is no reason to wait.
    let users = [car([100.0, 0.0], 0.0), car([200.0, 3.5], 10.0)];
    let (_, go) = waits_then_passes(&users);
    assert!(go.navigation.is_some());
}

#[test]
fn a_queue_a_car_at_a_junction_or_crosswalk_a_moving_car_or_a_road_without_a_lane_beside_is_not_passed()
 {
    let mut p = Passing::default();
    let queue = [car([100.0, 0.0], 0.0), car([108.0, 0.0], 0.0)];
    for t in [0.0, 10.0] {
        let a = p.advise(&nav(80.0), &ego_at(80.0), t, &queue);
        assert!(a.hold.is_none() && a.navigation.is_none(), "a queue's tail");
    }
    let mut at_junction = nav(80.0);
    // The car stands at the junction's line: its rear 12 m before the junction.
    at_junction.junctions.push(JunctionAhead {
        s_m: 110.0,
        stop_line_s_m: 106.0,
        turn: Turn::Straight,
        control: None,
        centre: [120.0, 0.0],
        radius_m: 10.0,
        roundabout: false,
    });
    let one = [car([100.0, 0.0], 0.0)];
    for t in [0.0, 10.0] {
        let a = p.advise(&at_junction, &ego_at(80.0), t, &one);
        assert!(
            a.hold.is_none() && a.navigation.is_none(),
            "waiting at a junction"
        );
    }
    // Before a crosswalk (a mid-block one: no junction), where it may be waiting for people.
    let mut at_crosswalk = nav(80.0);
    at_crosswalk.crosswalks_s_m.push(108.0);
    for t in [0.0, 10.0] {
        let a = p.advise(&at_crosswalk, &ego_at(80.0), t, &one);
        assert!(a.hold.is_none() && a.navigation.is_none(), "at a crosswalk");
    }
    let moving = [car([100.0, 0.0], 3.0)];
    assert!(
        p.advise(&nav(80.0), &ego_at(80.0), 0.0, &moving)
            .hold
            .is_none()
    );
    let mut one_lane = nav(80.0);
    one_lane.lanes_beside.clear();
    for t in [0.0, 10.0] {
        let a = p.advise(&one_lane, &ego_at(80.0), t, &one);
        assert!(
            a.hold.is_none() && a.navigation.is_none(),
            "no lane to pass in"
        );
    }
}

#[test]
fn a_car_seen_standing_again_after_a_second_unseen_starts_its_clock_again() {
    let mut p = Passing::default();
    let one = [car([100.0, 0.0], 0.0)];
    p.advise(&nav(80.0), &ego_at(80.0), 0.0, &one);
    // Unseen for two seconds (occluded), then seen again: it has not stood 6 s in view.
    p.advise(&nav(80.0), &ego_at(80.0), 2.0, &[]);
    let a = p.advise(&nav(80.0), &ego_at(80.0), STOOD_S + 0.5, &one);
    assert!(a.navigation.is_none() && a.hold.is_some());
}

#[test]
fn a_car_standing_close_behind_it_pulls_out_on_a_tighter_ramp_and_not_closer_than_4_m() {
    let one = [car([100.0, 0.0], 0.0)];
    // The ego's front 5 m from the car's rear (it braked late for it).
    let close = 100.0 - 2.25 - 5.0 - FRONT_BUMPER_M;
    let mut p = Passing::default();
    let mut last = Advice::default();
    for k in 0..14 {
        last = p.advise(&nav(close), &ego_at(close), 0.5 * f64::from(k), &one);
    }
    let moved = last.navigation.expect("it pulls out");
    // Abreast of the car's rear it is most of the way across.
    let at_rear = moved.path.point_at(100.0 - 2.25);
    assert!(at_rear[1] > 3.0, "{at_rear:?}");
    // 3 m from it, it waits (for ever: the leaderboard's blocked rule ends the route).
    let closer = 100.0 - 2.25 - 3.0 - FRONT_BUMPER_M;
    let mut p = Passing::default();
    for k in 0..30 {
        let a = p.advise(&nav(closer), &ego_at(closer), 0.5 * f64::from(k), &one);
        assert!(a.navigation.is_none() && a.hold.is_some());
    }
}

#[test]
fn a_watched_car_whose_measured_speed_jitters_is_still_held_for_and_passed_once_it_measures_standing()
 {
    let standing = [car([100.0, 0.0], 0.0)];
    // Its track's speed jumps to 1.7 m/s for a few frames (a detection that jitters).
    let jitter = [car([100.0, 0.0], 1.7)];
    // The expert's exact speeds: a car moving at 1.7 m/s does not stand.
    let mut p = Passing::default();
    p.advise(&nav(60.0), &ego_at(60.0), 0.0, &standing);
    let expert = p.advise(&nav(60.0), &ego_at(60.0), 0.1, &jitter);
    assert!(expert.hold.is_none());
    let mut p = Passing::measured();
    assert!(
        p.advise(&nav(60.0), &ego_at(60.0), 0.0, &standing)
            .hold
            .is_some()
    );
    for k in 1..=4 {
        let a = p.advise(&nav(60.0), &ego_at(60.0), 0.1 * f64::from(k), &jitter);
        assert!(a.hold.is_some(), "the hold lapsed at a jittered frame {k}");
    }
    for k in 5..60 {
        let a = p.advise(&nav(60.0), &ego_at(60.0), 0.1 * f64::from(k), &standing);
        assert!(a.hold.is_some() && a.navigation.is_none());
    }
    // Its clock was not restarted by the jitter, but a pass starts only on a standing frame.
    let a = p.advise(&nav(60.0), &ego_at(60.0), STOOD_S + 0.1, &jitter);
    assert!(a.navigation.is_none() && a.hold.is_some());
    let a = p.advise(&nav(60.0), &ego_at(60.0), STOOD_S + 0.2, &standing);
    assert!(a.navigation.is_some(), "it passes");
    // A car first seen at that speed is not a candidate; nor is one that drives off.
    let mut p = Passing::measured();
    assert!(
        p.advise(&nav(60.0), &ego_at(60.0), 0.0, &jitter)
            .hold
            .is_none()
    );
    let mut p = Passing::measured();
    p.advise(&nav(60.0), &ego_at(60.0), 0.0, &standing);
    let off = [car([100.0, 0.0], 3.0)];
    assert!(
        p.advise(&nav(60.0), &ego_at(60.0), 0.1, &off)
            .hold
            .is_none()
    );
}

//! The stuck-driver removal: the clocks (speed and a non-green signal restart them, until the
//! driver has stood through a whole green; the one idle longest goes first, ten seconds
//! between removals, scenario actors kept), and in a real town a driver queued behind a
//! parked ego for 90 s leaves the world.

use super::*;
use crate::traffic::{Density, test_rig};
use crate::vehicle::Action;

fn idle(actor: usize, speed_mps: f64) -> DriverIdle {
    DriverIdle {
        actor,
        speed_mps,
        light: None,
    }
}

fn at_light(actor: usize, light: LightState) -> DriverIdle {
    DriverIdle {
        light: Some(light),
        ..idle(actor, 0.0)
    }
}

#[test]
fn a_driver_standing_ninety_seconds_is_removed_and_not_before() {
    let mut w = StuckWatch::default();
    assert_eq!(w.update(0.0, &[idle(3, 0.0)]), None);
    assert_eq!(w.update(89.9, &[idle(3, 0.5)]), None);
    assert_eq!(w.update(90.0, &[idle(3, 0.5)]), Some(3));
    w.record(3, "vehicle_3", 90.0, [1.0, 2.0], false);
    assert_eq!(w.removed().len(), 1);
    assert_eq!(w.removed()[0].actor, "vehicle_3");
    assert!((w.removed()[0].idle_s - 90.0).abs() < 1e-9);
    assert_eq!(w.removed()[0].position_m, [1.0, 2.0]);
}

#[test]
fn moving_or_waiting_at_a_red_light_restarts_the_clock() {
    let mut w = StuckWatch::default();
    w.update(0.0, &[idle(0, 0.0)]);
    w.update(50.0, &[idle(0, 0.9)]);
    assert_eq!(w.update(139.0, &[idle(0, 0.0)]), None);
    w.update(139.5, &[at_light(0, LightState::Red)]);
    assert_eq!(w.update(229.0, &[idle(0, 0.0)]), None);
    assert_eq!(w.update(229.5, &[idle(0, 0.0)]), Some(0));
}

/// A driver at the head of a queue that does not go on green (a left turn that never gets a
/// gap): the reds before its first green excuse it, but once it has stood through a whole
/// green its clock counts from when it came to a stand.
#[test]
fn a_driver_that_stood_through_a_green_is_not_excused_by_the_reds() {
    use LightState::{Green, Red, Yellow};
    let mut w = StuckWatch::default();
    // Arrives at a red at 10 s; the red lasts past 90 s of standing.
    for t in [10.0, 50.0, 100.0, 109.0] {
        assert_eq!(w.update(t, &[at_light(0, Red)]), None, "red at {t} s");
    }
    // The green (110-135 s) it stands through: still the light's wait while it lasts.
    assert_eq!(w.update(110.0, &[at_light(0, Green)]), None);
    assert_eq!(w.update(134.9, &[at_light(0, Green)]), None);
    assert_eq!(
        w.update(135.0, &[at_light(0, Yellow)]),
        Some(0),
        "the green is over: it has stood 125 s"
    );
    w.record(0, "vehicle_0", 135.0, [0.0, 0.0], true);
    assert!((w.removed()[0].idle_s - 125.0).abs() < 1e-9);

    // Stood through a green early: removed 90 s after it stopped, red or not.
    let mut w = StuckWatch::default();
    w.update(0.0, &[at_light(1, Red)]);
    w.update(10.0, &[at_light(1, Green)]);
    w.update(35.0, &[at_light(1, Red)]);
    assert_eq!(w.update(89.9, &[at_light(1, Red)]), None);
    assert_eq!(w.update(90.0, &[at_light(1, Red)]), Some(1));

    // Moving starts afresh: the next red is the light's again.
    let mut w = StuckWatch::default();
    w.update(0.0, &[at_light(2, Red)]);
    w.update(10.0, &[at_light(2, Green)]);
    w.update(35.0, &[at_light(2, Red)]);
    w.update(36.0, &[idle(2, 2.0)]);
    for t in [40.0, 100.0, 150.0] {
        assert_eq!(w.update(t, &[at_light(2, Red)]), None, "red at {t} s");
    }
    // A green it arrived in does not count as one it stood through.
    let mut w = StuckWatch::default();
    w.update(0.0, &[at_light(3, Green)]);
    for t in [5.0, 60.0, 95.0] {
        assert_eq!(w.update(t, &[at_light(3, Red)]), None, "red at {t} s");
    }
}

#[test]
fn the_longest_idle_goes_first_and_removals_are_ten_seconds_apart() {
    let mut w = StuckWatch::default();
    w.update(0.0, &[idle(1, 0.0), idle(2, 5.0)]);
    w.update(5.0, &[idle(1, 0.0), idle(2, 0.0)]);
    assert_eq!(w.update(95.0, &[idle(1, 0.0), idle(2, 0.0)]), Some(1));
    w.record(1, "vehicle_1", 95.0, [0.0, 0.0], false);
    assert_eq!(w.update(100.0, &[idle(2, 0.0)]), None, "too soon after");
    assert_eq!(w.update(105.0, &[idle(2, 0.0)]), Some(2));
}

#[test]
fn scenario_drivers_wait_longer_and_drivers_that_left_keep_no_clock() {
    let mut w = StuckWatch::default();
    w.be_patient_with(4);
    w.update(0.0, &[idle(4, 0.0), idle(5, 0.0)]);
    assert_eq!(
        w.update(100.0, &[idle(4, 0.0)]),
        None,
        "5 left; 4 is a scenario's: 100 s is not yet stuck"
    );
    assert_eq!(w.update(120.0, &[idle(4, 0.0)]), Some(4), "120 s is");
    w.update(130.0, &[idle(5, 0.0)]);
    assert_eq!(w.update(200.0, &[idle(5, 0.0)]), None, "5 starts afresh");
    assert_eq!(w.update(220.0, &[idle(5, 0.0)]), Some(5));
}

/// A background driver sent down a lane toward the ego parked on it stops behind the ego and
/// leaves the world 90 s after it came to a stand.
#[test]
fn a_driver_queued_behind_a_parked_ego_leaves_after_ninety_seconds() {
    let mut rig = test_rig::arterial(3);
    let lane = rig.long_lane(90.0, |l| {
        !matches!(l.end_control, EndControl::Signal { .. })
    });
    let (at, _) = rig.park_ego(lane, 50.0);
    let mut traffic = rig.traffic(Density::Low, 3, at);
    let follower = test_rig::send_car(&mut traffic, lane, 5.0, 8.0);
    let test_rig::Rig { town, mut sim, .. } = rig;
    let net = &town.network;
    let path = &net.lanes[lane].path;
    let mut last_moving_s = 0.0;
    let mut removed_at = None;
    while sim.time_s() < 150.0 && removed_at.is_none() {
        let ego = sim.ego_state();
        traffic.step(&mut sim, &ego);
        sim.step(Action::FULL_BRAKE).expect("physics");
        match &traffic.actors[follower].motion {
            Motion::Drive(d) => {
                let gap = path.project(d.pose(net).0).map_or(0.0, |p| 50.0 - p.s_m);
                assert!(gap > 4.0, "the driver stops behind the ego ({gap:.1} m)");
                if d.speed_mps > STOPPED_SPEED_MPS {
                    last_moving_s = sim.time_s();
                }
            }
            _ => removed_at = Some(sim.time_s()),
        }
    }
    let removed_at = removed_at.expect("the queued driver was removed");
    let stood = removed_at - last_moving_s;
    assert!(
        (STUCK_AFTER_S..STUCK_AFTER_S + 0.2).contains(&stood),
        "removed after standing {stood:.2} s"
    );
    let record = traffic
        .stuck_removals()
        .iter()
        .find(|r| r.actor == traffic.actors[follower].name)
        .expect("the removal is reported");
    assert!(record.idle_s >= STUCK_AFTER_S);
    assert!(
        !record.at_signal,
        "the lane chosen does not end at a signal"
    );
    let stood = net.lanes[lane]
        .path
        .point_at(path.project(record.position_m).map_or(0.0, |p| p.s_m));
    assert!(
        (stood[0] - record.position_m[0]).hypot(stood[1] - record.position_m[1]) < 1.0,
        "it stood on its lane: {:?}",
        record.position_m
    );
    assert!(traffic.actor_pose(follower).is_none(), "out of the world");
}

/// A background driver queued behind the ego parked on a lane that ends at a signal: the reds
/// before its first green excuse it, and it leaves the world once it has stood through a whole
/// green and 90 s (counted from when it stopped), whichever comes later.
#[test]
fn a_driver_queued_at_a_signal_behind_a_parked_ego_leaves_after_standing_through_a_green() {
    let mut rig = test_rig::arterial(3);
    let lane = rig.long_lane(90.0, |l| matches!(l.end_control, EndControl::Signal { .. }));
    let EndControl::Signal { signal, approach } = rig.town.network.lanes[lane].end_control else {
        unreachable!("chosen for its signal");
    };
    let (at, _) = rig.park_ego(lane, 60.0);
    let mut traffic = rig.traffic(Density::Low, 3, at);
    let follower = test_rig::send_car(&mut traffic, lane, 5.0, 8.0);
    let test_rig::Rig { mut sim, .. } = rig;
    let mut stopped_at: Option<f64> = None;
    let mut saw_red = false;
    let mut green_began = false;
    let mut green_ended_at = None;
    let mut removed_at = None;
    while sim.time_s() < 400.0 && removed_at.is_none() {
        let ego = sim.ego_state();
        traffic.step(&mut sim, &ego);
        sim.step(Action::FULL_BRAKE).expect("physics");
        let t = sim.time_s();
        let green = traffic.light_states()[signal][approach] == LightState::Green;
        match &traffic.actors[follower].motion {
            Motion::Drive(d) if d.speed_mps > STOPPED_SPEED_MPS => {
                (stopped_at, saw_red, green_began, green_ended_at) = (None, false, false, None);
            }
            Motion::Drive(_) => {
                stopped_at.get_or_insert(t);
                // A green counts once it began while the driver stood.
                saw_red |= !green;
                green_began |= green && saw_red;
                if !green && green_began && green_ended_at.is_none() {
                    green_ended_at = Some(t);
                }
            }
            _ => removed_at = Some(t),
        }
    }
    let removed_at = removed_at.expect("the queued driver was removed");
    let stopped_at = stopped_at.expect("it stood");
    let green_ended_at = green_ended_at.expect("it stood through a whole green first");
    let due = (stopped_at + STUCK_AFTER_S).max(green_ended_at);
    eprintln!(
        "stopped {stopped_at:.2} s, green over {green_ended_at:.2} s, removed {removed_at:.2} s"
    );
    assert!(
        (due - 0.1..due + 0.3).contains(&removed_at),
        "removed at {removed_at:.2} s; stopped at {stopped_at:.2} s, green over at \
         {green_ended_at:.2} s"
    );
    let record = traffic
        .stuck_removals()
        .iter()
        .find(|r| r.actor == traffic.actors[follower].name)
        .expect("the removal is reported");
    assert!(record.at_signal, "its lane ends at a signal");
}

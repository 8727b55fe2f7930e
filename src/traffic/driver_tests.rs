//! The drivers' conduct toward the ego: immediate toward an ego that obeyed, late toward one
//! that entered against the signal, braking bounded; and a scenario's orders (running a red,
//! an emergency stop, a pull-out from the kerb).

use rand::SeedableRng;

use super::*;
use crate::town::Town;

use crate::traffic::test_rig::FixedView as View;

/// A car at 10 m/s on a long driving lane, and the lane.
fn car(net: &Network) -> (Driver, usize) {
    let lane = net
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Driving && l.path.length_m() > 60.0)
        .expect("a long lane")
        .id;
    let driver = crate::traffic::test_rig::test_car(lane, 5.0, 10.0);
    (driver, lane)
}

/// The ego standing across the car's lane 18 m ahead.
fn ego_across(net: &Network, driver: &Driver, lane: usize) -> Vec<Obstacle> {
    let path = &net.lanes[lane].path;
    let at = path.point_at(driver.s_m + 18.0);
    let next = path.point_at(driver.s_m + 19.0);
    let heading = (next[1] - at[1]).atan2(next[0] - at[0]) + std::f64::consts::FRAC_PI_2;
    vec![Obstacle {
        at,
        speed_mps: 0.0,
        heading_rad: heading,
        radius_m: 1.0,
        who: EGO,
    }]
}

fn accel_at(driver: &mut Driver, net: &Network, view: &View, ego: &[Obstacle], t: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    decide(driver, 0, net, view, ego, t, &mut rng);
    driver.accel_mps2
}

#[test]
fn an_ego_that_obeyed_is_braked_for_at_once() {
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, lane) = car(net);
    let ego = ego_across(net, &d, lane);
    let a = accel_at(
        &mut d,
        net,
        &View {
            violating: false,
            red: false,
            parked: None,
        },
        &ego,
        0.0,
    );
    assert!(a < -3.0, "brakes at once: {a}");
}

#[test]
fn an_ego_that_ran_the_light_is_braked_for_after_the_reaction_time_and_no_harder_than_a_car_can() {
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, lane) = car(net);
    let ego = ego_across(net, &d, lane);
    let view = View {
        violating: true,
        red: false,
        parked: None,
    };
    let first = accel_at(&mut d, net, &view, &ego, 10.0);
    assert!(first > -0.5, "not yet seen: {first}");
    let still = accel_at(&mut d, net, &view, &ego, 10.0 + REACTION_S * 0.9);
    assert!(still > -0.5, "within the reaction time: {still}");
    let then = accel_at(&mut d, net, &view, &ego, 10.0 + REACTION_S);
    assert!(then < -3.0, "brakes after it: {then}");
    assert!(then >= -MAX_BRAKE_MPS2[0], "bounded: {then}");
}

#[test]
fn an_ego_ahead_in_the_same_direction_is_followed_at_once_even_after_a_red() {
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, lane) = car(net);
    let mut ego = ego_across(net, &d, lane);
    ego[0].heading_rad -= std::f64::consts::FRAC_PI_2;
    let a = accel_at(
        &mut d,
        net,
        &View {
            violating: true,
            red: false,
            parked: None,
        },
        &ego,
        0.0,
    );
    assert!(a < -3.0, "brakes at once: {a}");
}

/// A car at 9 m/s 30 m before the end of a signalised approach, and the lane.
fn car_at_a_signal(net: &Network) -> (Driver, usize) {
    let (mut d, _) = car(net);
    let lane = net
        .lanes
        .iter()
        .find(|l| {
            l.kind == LaneKind::Driving
                && l.path.length_m() > 60.0
                && matches!(l.end_control, EndControl::Signal { .. })
        })
        .expect("a signalised approach")
        .id;
    d.route = vec![lane];
    d.s_m = net.lanes[lane].path.length_m() - 30.0;
    d.speed_mps = 9.0;
    (d, lane)
}

#[test]
fn a_driver_ordered_to_run_the_red_keeps_going_and_sees_the_ego_late() {
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let red = View {
        violating: false,
        red: true,
        parked: None,
    };
    let (mut lawful, _) = car_at_a_signal(net);
    let a = accel_at(&mut lawful, net, &red, &[], 0.0);
    assert!(a < -1.0, "a lawful driver brakes for its red: {a}");
    let (mut runner, lane) = car_at_a_signal(net);
    runner.orders.runs_controls = true;
    let a = accel_at(&mut runner, net, &red, &[], 0.0);
    assert!(a > -0.1, "the runner does not: {a}");
    // It expects nobody across its path: an ego there, though it obeyed, is seen late.
    let ego = ego_across(net, &runner, lane);
    let first = accel_at(&mut runner, net, &red, &ego, 5.0);
    assert!(first > -0.5, "not yet seen: {first}");
    let then = accel_at(&mut runner, net, &red, &ego, 5.0 + REACTION_S);
    assert!(then < -3.0, "brakes after the reaction time: {then}");
}

#[test]
fn an_emergency_stop_brakes_fully_stands_its_hold_and_then_drives_on() {
    use crate::traffic::orders::EmergencyStop;
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, _) = car(net);
    d.speed_cap_mps = Some(10.0);
    d.orders.emergency_stop = Some(EmergencyStop::new(2.0));
    let view = View {
        violating: false,
        red: false,
        parked: None,
    };
    let dt = 0.05;
    let mut t = 0.0;
    let mut stopped_at = None;
    while d.orders.emergency_stop.is_some() && t < 10.0 {
        let a = accel_at(&mut d, net, &view, &[], t);
        if d.orders.emergency_stop.is_some() {
            assert!(
                (a + MAX_BRAKE_MPS2[0]).abs() < 1e-9,
                "full braking until the hold is over: {a} at {t:.2} s"
            );
        }
        integrate(&mut d, net, dt);
        if d.speed_mps == 0.0 && stopped_at.is_none() {
            stopped_at = Some(t);
        }
        t += dt;
    }
    let stopped_at = stopped_at.expect("it stopped");
    assert!(
        (stopped_at - 10.0 / MAX_BRAKE_MPS2[0]).abs() < 0.1,
        "10 m/s to 0 at 7 m/s²: {stopped_at:.2} s"
    );
    assert!(
        (t - stopped_at - 2.0).abs() < 0.2,
        "stood its hold: {:.2} s",
        t - stopped_at
    );
    assert_eq!(d.speed_cap_mps, None, "drives on as anyone else");
    assert!(accel_at(&mut d, net, &view, &[], t) > 0.5, "and pulls away");
}

#[test]
fn a_pull_out_starts_at_the_kerb_and_ends_smoothly_on_the_lane_centre() {
    use crate::traffic::orders::PullOut;
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, lane) = car(net);
    let out = PullOut {
        offset_m: 6.0,
        from_s_m: d.s_m,
        over_m: 12.0,
    };
    assert_eq!(out.offset_at(d.s_m), (6.0, 0.0));
    assert_eq!(out.offset_at(d.s_m + 12.0), (0.0, 0.0));
    let (mid, slope) = out.offset_at(d.s_m + 6.0);
    assert!((mid - 3.0).abs() < 1e-9 && slope < 0.0, "{mid} {slope}");
    d.orders.pull_out = Some(out);
    let path = &net.lanes[lane].path;
    let lateral = |d: &Driver| {
        path.project(d.pose(net).0)
            .map_or(f64::NAN, |p| p.lateral_m)
    };
    assert!((lateral(&d).abs() - 6.0).abs() < 1e-6, "{}", lateral(&d));
    let mut last = lateral(&d).abs();
    for _ in 0..26 {
        advance(&mut d, net, 0.5);
        let now = lateral(&d).abs();
        assert!(
            now <= last + 1e-9,
            "it only closes on the centre: {now} after {last}"
        );
        last = now;
    }
    assert!(
        d.orders.pull_out.is_none() && last < 1e-6,
        "on the centre: {last}"
    );
}

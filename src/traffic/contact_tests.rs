//! The contact rules: a scripted actor holds from its first contact until the car is clear
//! and leaves after five seconds of waiting; in a real town a crossing cyclist that runs into
//! a standing car does not shove it and is removed (and reported), and a driver that runs into
//! the car's rear stops dead instead of pushing it down the lane.

use super::*;
use crate::kinds::ObjectClass;
use crate::traffic::{Density, Motion, test_rig};
use crate::vehicle::Action;
use crate::vehicle::FRONT_BUMPER_M;

fn ego_at(x_m: f64, y_m: f64) -> EgoState {
    EgoState {
        x_m,
        y_m,
        ..EgoState::default()
    }
}

#[test]
fn a_scripted_actor_holds_from_contact_until_the_car_is_clear() {
    let ego = ego_at(0.0, 0.0);
    let mut since = None;
    let beside = [0.0, 1.2];
    assert_eq!(
        scripted_move(&mut since, false, beside, 0.5, &ego, 1.0),
        ScriptedMove::Advance
    );
    assert_eq!(
        scripted_move(&mut since, true, beside, 0.5, &ego, 2.0),
        ScriptedMove::Hold
    );
    assert_eq!(
        scripted_move(&mut since, false, beside, 0.5, &ego, 3.0),
        ScriptedMove::Hold,
        "no contact now, but the car is still within half a metre"
    );
    let clear = [0.0, 1.0 + 0.5 + CLEAR_M + 0.01];
    assert_eq!(
        scripted_move(&mut since, false, clear, 0.5, &ego, 4.0),
        ScriptedMove::Advance
    );
    assert_eq!(since, None);
}

#[test]
fn a_scripted_actor_held_five_seconds_leaves() {
    let ego = ego_at(0.0, 0.0);
    let mut since = None;
    let at = [2.0, 0.0];
    scripted_move(&mut since, true, at, 0.4, &ego, 10.0);
    assert_eq!(
        scripted_move(
            &mut since,
            true,
            at,
            0.4,
            &ego,
            10.0 + GIVE_UP_AFTER_S - 0.01
        ),
        ScriptedMove::Hold
    );
    assert_eq!(
        scripted_move(&mut since, false, at, 0.4, &ego, 10.0 + GIVE_UP_AFTER_S),
        ScriptedMove::Leave
    );
}

#[test]
fn a_driver_ran_into_the_car_only_when_the_car_is_ahead_of_it() {
    let ego = ego_at(10.0, 0.0);
    assert!(driver_ran_into_ego([5.0, 0.0], 0.0, &ego), "from behind");
    assert!(
        !driver_ran_into_ego([14.0, 0.0], 0.0, &ego),
        "the car ran into its rear"
    );
    assert!(
        driver_ran_into_ego([10.0, -4.0], std::f64::consts::FRAC_PI_2, &ego),
        "from the side, heading at it"
    );
}

fn touches(sim: &crate::sim::Simulation, body: usize) -> bool {
    sim.bodies_touching_ego().contains(&body)
}

/// A cyclist scripted across a standing car stops at its flank instead of shoving it, and
/// leaves the world five seconds later, reported.
#[test]
fn a_crossing_cyclist_that_hits_a_standing_car_stops_and_then_leaves() {
    let mut rig = test_rig::arterial(1);
    let lane = rig.long_lane(60.0, |_| true);
    let (at, yaw) = rig.park_ego(lane, 30.0);
    let mut traffic = rig.traffic(Density::None, 1, at);
    let mut sim = rig.sim;
    let bike = traffic.reserved(ObjectClass::Bicycle, 1)[0];
    // From 8 m on the car's right, across it, to 8 m on its left, at 5 m/s.
    let left = [-yaw.sin(), yaw.cos()];
    let side = |k: f64| [at[0] + k * left[0], at[1] + k * left[1]];
    traffic.activate(
        bike,
        Motion::Scripted {
            path: crate::control::LanePath::new(vec![side(-8.0), side(8.0)], false),
            s_m: 0.0,
            speed_mps: 5.0,
            held_since_s: None,
            leaves_at_end: false,
        },
    );
    let body = traffic.actors[bike].body;
    let mut first_contact_s = None;
    while sim.time_s() < 9.0 {
        let ego = sim.ego_state();
        traffic.step(&mut sim, &ego);
        sim.step(Action::FULL_BRAKE).expect("physics");
        if touches(&sim, body) {
            first_contact_s.get_or_insert(sim.time_s());
        }
        if let Motion::Scripted { s_m, .. } = &traffic.actors[bike].motion {
            assert!(
                *s_m < 8.0,
                "it stopped on the car's right, at {s_m:.2} m of 16"
            );
        }
    }
    let first = first_contact_s.expect("the cyclist touched the car");
    let ego = sim.ego_state();
    let moved = ((ego.x_m - at[0]).powi(2) + (ego.y_m - at[1]).powi(2)).sqrt();
    assert!(moved < 0.1, "the car was pushed {moved:.2} m");
    assert!(matches!(traffic.actors[bike].motion, Motion::Inactive));
    let removal = traffic.contact_removals().first().expect("reported");
    assert_eq!(removal.actor, traffic.actors[bike].name);
    assert!(
        (removal.t_s - first - GIVE_UP_AFTER_S).abs() < 0.05,
        "left {:.2} s after the first contact",
        removal.t_s - first
    );
}

/// A driver placed against a standing car's rear, still rolling, stops at the contact: the
/// car is not pushed down the lane while the driver brakes.
#[test]
fn a_driver_that_runs_into_the_cars_rear_stops_dead() {
    let mut rig = test_rig::arterial(2);
    let lane = rig.long_lane(90.0, |_| true);
    let (at, _) = rig.park_ego(lane, 50.0);
    let mut traffic = rig.traffic(Density::Low, 2, at);
    // Its front 0.1 m into the ego's rear (the shell centre sits behind the body origin),
    // still rolling at 3 m/s.
    let shell_back_m = stepping::EGO_SIZE_M[0] / 2.0 - FRONT_BUMPER_M;
    let rear_s = 50.0 - shell_back_m - stepping::EGO_SIZE_M[0] / 2.0;
    let car = test_rig::send_car(&mut traffic, lane, rear_s, 3.0);
    if let Motion::Drive(d) = &mut traffic.actors[car].motion {
        d.s_m -= d.length_m / 2.0 - 0.1;
    }
    let mut sim = rig.sim;
    let body = traffic.actors[car].body;
    let mut s_at_contact = None;
    while sim.time_s() < 3.0 {
        let ego = sim.ego_state();
        traffic.step(&mut sim, &ego);
        sim.step(Action::FULL_BRAKE).expect("physics");
        if let Motion::Drive(d) = &traffic.actors[car].motion
            && touches(&sim, body)
        {
            s_at_contact.get_or_insert(d.s_m);
        }
    }
    let Motion::Drive(d) = &traffic.actors[car].motion else {
        unreachable!("still driving");
    };
    let after = d.s_m - s_at_contact.expect("it touched the car");
    // Braking as hard as it can instead, it went on 0.6 m and pushed the car 0.74 m.
    assert!(after < 0.05, "it went on {after:.2} m after the contact");
    let ego = sim.ego_state();
    let moved = ((ego.x_m - at[0]).powi(2) + (ego.y_m - at[1]).powi(2)).sqrt();
    assert!(moved < 0.4, "the car was pushed {moved:.2} m");
}

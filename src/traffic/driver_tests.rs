//! The drivers' conduct toward the ego: immediate toward an ego that obeyed, late toward one
//! that entered against the signal, braking bounded.

use rand::SeedableRng;

use super::*;
use crate::town::Town;

struct View {
    violating: bool,
}

impl TrafficView for View {
    fn light(&self, _: usize, _: usize) -> LightState {
        LightState::Green
    }
    fn junction_free(&self, _: usize, _: usize) -> bool {
        true
    }
    fn crosswalk_busy(&self, _: usize) -> bool {
        false
    }
    fn ego_has_turn(&self, _: usize, _: f64, _: f64) -> bool {
        false
    }
    fn ego_violating(&self) -> bool {
        self.violating
    }
}

/// A car at 10 m/s on a long driving lane, and the lane.
fn car(net: &Network) -> (Driver, usize) {
    let lane = net
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Driving && l.path.length_m() > 60.0)
        .expect("a long lane")
        .id;
    let driver = Driver {
        route: vec![lane],
        s_m: 5.0,
        speed_mps: 10.0,
        length_m: 4.5,
        width_m: 1.8,
        bicycle: false,
        idm: Idm {
            time_gap_s: 1.4,
            accel_mps2: 1.6,
            decel_mps2: 2.5,
            min_gap_m: 2.5,
            speed_factor: 1.0,
        },
        stop: StopProgress::Approaching,
        reservation: None,
        speed_cap_mps: None,
        accel_mps2: 0.0,
        ego_cut_in_since_s: None,
    };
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
    let a = accel_at(&mut d, net, &View { violating: false }, &ego, 0.0);
    assert!(a < -3.0, "brakes at once: {a}");
}

#[test]
fn an_ego_that_ran_the_light_is_braked_for_after_the_reaction_time_and_no_harder_than_a_car_can() {
    let town = Town::load("downtown").expect("town");
    let net = &town.network;
    let (mut d, lane) = car(net);
    let ego = ego_across(net, &d, lane);
    let view = View { violating: true };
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
    let a = accel_at(&mut d, net, &View { violating: true }, &ego, 0.0);
    assert!(a < -3.0, "brakes at once: {a}");
}

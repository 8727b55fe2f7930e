//! `parking_cut_in`: a car stands at the kerb at the scenario's distance (in the parking strip
//! where there is one, else up on the sidewalk, where the other scenarios park their van); when
//! the ego is [`LEAD_S`] away at its speed it pulls out into the ego's lane at
//! [`START_MPS`], reaching the lane's centre over [`MERGE_M`], and drives on as any other
//! driver (CARLA's `ParkingCutIn`).

use super::slow_lead_vehicle::route_lanes;
use super::{Fired, Item, Moment, kerb_offset, piece_at, route_pose};
use crate::route::Route;
use crate::town::Town;
use crate::town::network::v2;
use crate::traffic::{Motion, PullOut, ScenarioOrders, Traffic};

/// How long before the ego reaches the car it pulls out (s).
const LEAD_S: f64 = 2.5;
/// Its speed as it pulls out (m/s).
const START_MPS: f64 = 3.0;
/// Distance over which it reaches the lane's centre (m).
const MERGE_M: f64 = 12.0;

/// Parks the car at the kerb.
pub(super) fn setup(item: &Item, route: &Route, town: &Town, traffic: &mut Traffic) {
    if let Some(&car) = item.vehicles.first() {
        let (_, _, _, offset) = kerb_offset(route, town, item.at_m);
        let (p, h) = route_pose(route, item.at_m);
        let at = v2::add(p, v2::scale(v2::right([h.cos(), h.sin()]), offset));
        traffic.activate(car, Motion::Parked { at, yaw_rad: h });
    }
}

/// Pulls the car out when the ego is close enough; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    let &car = item.vehicles.first()?;
    // The car's rear is half a length behind its centre.
    let to_car = item.at_m - 2.3 - m.progress_m;
    if to_car > (m.ego_speed_mps * LEAD_S + 6.0).max(12.0) {
        return None;
    }
    if !matches!(
        traffic.actors.get(car).map(|a| &a.motion),
        Some(Motion::Parked { .. })
    ) {
        // Gone (it was driven into and left the world): nothing to pull out.
        return Some(Fired::new("the parked car is gone".into(), &[]));
    }
    let (k, _, s0) = piece_at(m.route, item.at_m);
    let (_, _, _, offset) = kerb_offset(m.route, m.town, item.at_m);
    let mut driver = traffic.new_driver(car, route_lanes(m.route, m.town, k), s0, START_MPS, None);
    driver.orders = ScenarioOrders {
        pull_out: Some(PullOut {
            offset_m: offset,
            from_s_m: s0,
            over_m: MERGE_M,
        }),
        ..ScenarioOrders::default()
    };
    traffic.activate(car, Motion::Drive(driver));
    Some(Fired::new(
        format!(
            "a parked car pulls out into the ego's lane at {:.0} m",
            item.at_m
        ),
        &[car],
    ))
}

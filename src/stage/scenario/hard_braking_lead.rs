//! `hard_braking_lead`: when the ego is [`SPAWN_AHEAD_M`] before the scenario's distance, a car
//! joins the route's lane there (once nobody is within 10 m of the spot) and drives ahead of the
//! ego at [`LEAD_SPEED_SHARE`] of the ego's speed (at least 4 m/s, at most the lane's limit), as
//! CARLA's `FollowLeadingVehicle` spawns its lead at the trigger. Once the ego has closed to a
//! 1.5 s gap (at least 10 m), or the car has gone [`BRAKE_BY_M`] without that, it brakes as
//! hard as it can (the drivers' emergency deceleration), stands [`HOLD_S`], and drives on as
//! any other driver.

use super::slow_lead_vehicle::route_lanes;
use super::{Fired, Item, Moment, piece_at, route_pose};
use crate::town::network::v2;
use crate::traffic::{EmergencyStop, Motion, ScenarioOrders, Traffic};

/// How far ahead of the ego the lead joins the route (m).
const SPAWN_AHEAD_M: f64 = 40.0;
/// The lead's speed as a share of the ego's, so the ego closes up on it.
const LEAD_SPEED_SHARE: f64 = 0.6;
/// The most the lead drives before it brakes, whatever the gap (m).
const BRAKE_BY_M: f64 = 50.0;
/// How long it stands after its stop (s).
const HOLD_S: f64 = 5.0;
/// Half a car's length (m): from its centre to its rear bumper.
const HALF_LENGTH_M: f64 = 2.25;

/// Places the lead when the ego is close enough and the spot is free; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    if item.at_m - m.progress_m > SPAWN_AHEAD_M {
        return None;
    }
    let &car = item.vehicles.first()?;
    let (spot, _) = route_pose(m.route, item.at_m);
    let taken = (0..traffic.actors.len())
        .filter(|&i| i != car)
        .filter_map(|i| traffic.actor_pose(i))
        .any(|(p, _, _)| v2::dist(p, spot) < 10.0);
    if taken {
        return (item.at_m < m.progress_m + 15.0)
            .then(|| Fired::new("no room for the lead vehicle: not placed".into(), &[]));
    }
    let (k, lane, s0) = piece_at(m.route, item.at_m);
    let limit = m.town.network.lanes[lane].speed_limit_mps;
    let speed = (LEAD_SPEED_SHARE * m.ego_speed_mps).clamp(4.0, limit.max(4.0));
    let driver = traffic.new_driver(car, route_lanes(m.route, m.town, k), s0, speed, Some(speed));
    traffic.activate(car, Motion::Drive(driver));
    Some(Fired::new(
        format!("a lead vehicle joins the route at {:.0} m", item.at_m),
        &[car],
    ))
}

/// Orders the lead's emergency stop once the ego follows close enough; what happened, if it
/// did (or that the lead left the route first).
pub(super) fn brake(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    let &car = item.vehicles.first()?;
    let Some((p, _, _)) = traffic.actor_pose(car) else {
        return Some(Fired::new(
            "the lead vehicle left before braking".into(),
            &[],
        ));
    };
    let path = &m.route.plan.path;
    let on_route = path
        .project_between(p, item.at_m - 5.0, item.at_m + BRAKE_BY_M + 20.0)
        .filter(|q| q.lateral_m.abs() < 2.5);
    let Some(q) = on_route else {
        return Some(Fired::new(
            "the lead vehicle left the route before braking".into(),
            &[],
        ));
    };
    let gap = q.s_m - HALF_LENGTH_M - m.progress_m;
    let close = gap <= (1.5 * m.ego_speed_mps).max(10.0);
    if !close && q.s_m < item.at_m + BRAKE_BY_M {
        return None;
    }
    let Some(Motion::Drive(d)) = traffic.actors.get_mut(car).map(|a| &mut a.motion) else {
        return None;
    };
    d.orders = ScenarioOrders {
        emergency_stop: Some(EmergencyStop::new(HOLD_S)),
        ..d.orders
    };
    Some(Fired::new(
        format!("the lead vehicle brakes hard {gap:.0} m ahead of the ego"),
        &[car],
    ))
}

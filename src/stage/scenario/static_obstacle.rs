//! `static_obstacle`: a broken-down car stands in the ego's lane at the scenario's distance from
//! the start of the episode, on a road with another lane in the ego's direction (the route's
//! validation makes sure). Nothing moves: the ego passes it in the lane beside when that lane is
//! clear, or waits behind it (CARLA's `Accident`, `ConstructionObstacle`, `ParkedObstacle`).
//! NPC drivers pass it the same way (`traffic::lane_change`).

use super::{Fired, Item, Moment, route_pose};
use crate::route::Route;
use crate::traffic::{Motion, Traffic};

/// How far before the car the ego's approach is logged (m).
const NOTICE_M: f64 = 80.0;

/// Stands the car in the lane, along it.
pub(super) fn setup(item: &Item, route: &Route, traffic: &mut Traffic) {
    if let Some(&car) = item.vehicles.first() {
        let (at, yaw_rad) = route_pose(route, item.at_m);
        traffic.activate(car, Motion::Parked { at, yaw_rad });
    }
}

/// Logs the ego's approach to the car; what happened, once the ego is near.
pub(super) fn trigger(item: &Item, m: &Moment<'_>) -> Option<Fired> {
    let &car = item.vehicles.first()?;
    (item.at_m - m.progress_m <= NOTICE_M).then(|| {
        Fired::new(
            format!(
                "the ego nears a broken-down car standing in its lane at {:.0} m",
                item.at_m
            ),
            &[car],
        )
    })
}

//! `dynamic_object_crossing`: a van stands at the kerb 7 m before the scenario's distance (in
//! the parking strip, else on the sidewalk); a pedestrian behind it steps out across the road
//! at 1.8 m/s, timed to reach the ego's lane as the ego does.

use super::{Item, Moment, kerb_offset, route_pose};
use crate::route::Route;
use crate::town::Town;
use crate::town::network::v2;
use crate::traffic::{Motion, Traffic};

/// Parks the van that hides the pedestrian.
pub(super) fn setup(item: &Item, route: &Route, town: &Town, traffic: &mut Traffic) {
    if let Some(&van) = item.vehicles.first() {
        let (_, _, _, van_offset) = kerb_offset(route, town, item.at_m);
        let (p, h) = route_pose(route, item.at_m - 7.0);
        let right = v2::right([h.cos(), h.sin()]);
        let at = v2::add(p, v2::scale(right, van_offset));
        traffic.activate(van, Motion::Parked { at, yaw_rad: h });
    }
}

/// Sends the pedestrian out when the ego is close enough; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<String> {
    let (route, town, progress_m, ego_speed_mps) = (m.route, m.town, m.progress_m, m.ego_speed_mps);
    // Timed so that the pedestrian reaches the ego's lane as the ego does.
    let (kerb, far, walk, van_offset) = kerb_offset(route, town, item.at_m);
    let start_lateral = (kerb + walk * 0.5).max(van_offset + 1.5);
    let lead = (ego_speed_mps * ((start_lateral - 1.2) / 1.8 + 0.5)).max(14.0);
    if item.at_m - progress_m <= lead
        && let Some(&ped) = item.pedestrians.first()
    {
        let (p, h) = route_pose(route, item.at_m);
        let right = v2::right([h.cos(), h.sin()]);
        let start = v2::add(
            p,
            v2::scale(right, (kerb + walk * 0.5).max(van_offset + 1.5)),
        );
        let end = v2::sub(p, v2::scale(right, far + walk * 0.5));
        traffic.activate(
            ped,
            Motion::Scripted {
                path: crate::control::LanePath::new(vec![start, end], false),
                s_m: 0.0,
                speed_mps: 1.8,
                held_since_s: None,
                leaves_at_end: false,
            },
        );
        return Some(format!(
            "pedestrian steps out from behind the van at {:.0} m",
            item.at_m
        ));
    }

    None
}

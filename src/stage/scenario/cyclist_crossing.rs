//! `cyclist_crossing`: at the first junction after the scenario's distance, a cyclist crosses
//! the ego's path from the right at 5 m/s, timed to arrive with the ego, and leaves the world
//! at the far side (where it would otherwise stand in the road).

use super::{Item, Moment, route_pose};
use crate::town::network::v2;
use crate::traffic::{Motion, Traffic};

/// Sends the cyclist across when the ego is close enough; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<String> {
    let (route, progress_m, ego_speed_mps) = (m.route, m.progress_m, m.ego_speed_mps);
    let net = &m.town.network;
    let j = route.staging_junction(item.kind, item.at_m, net)?;
    let node = &net.nodes[j.node];
    let span = node.radius_m + 14.0;
    // Timed so that the cyclist reaches the ego's lane as the ego reaches the
    // crossing line (2 m before the junction's centre).
    let (p_entry, h_entry) = route_pose(route, j.s_m);
    let right_entry = v2::right([h_entry.cos(), h_entry.sin()]);
    let lane_offset = v2::dot(v2::sub(p_entry, node.spec.at), right_entry);
    let to_crossing = v2::norm(v2::sub(
        v2::add(
            node.spec.at,
            v2::scale([h_entry.cos(), h_entry.sin()], -2.0),
        ),
        p_entry,
    ));
    let lead = (ego_speed_mps.max(4.0) * (span - lane_offset) / 5.0 - to_crossing).max(6.0);
    if j.s_m - progress_m <= lead
        && let Some(&bike) = item.bicycles.first()
    {
        let (_, h) = route_pose(route, j.s_m);
        let dir = [h.cos(), h.sin()];
        let right = v2::right(dir);
        let centre = v2::add(node.spec.at, v2::scale(dir, -2.0));
        let start = v2::add(centre, v2::scale(right, span));
        let end = v2::sub(centre, v2::scale(right, span));
        traffic.activate(
            bike,
            Motion::Scripted {
                path: crate::control::LanePath::new(vec![start, end], false),
                s_m: 0.0,
                speed_mps: 5.0,
                held_since_s: None,
                leaves_at_end: true,
            },
        );
        return Some(format!("cyclist crosses junction {}", node.spec.id));
    }

    None
}

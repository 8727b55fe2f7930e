//! `stop_cross_traffic`: at the first stop-controlled junction after the scenario's distance,
//! two vehicles arrive on the crossing roads when the ego is 70 m away.

use super::{Item, Moment, route_pose};
use crate::town::network::{LaneKind, v2};
use crate::traffic::{Motion, Traffic};

/// Sends the cross traffic when the ego is 70 m away; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<String> {
    let (route, progress_m) = (m.route, m.progress_m);
    let net = &m.town.network;
    let j = route.staging_junction(item.kind, item.at_m, net)?;
    if j.s_m - progress_m <= 70.0 {
        let incoming_road = net.lanes[j.incoming_lane].road;
        let (_, h) = route_pose(route, j.s_m);
        let dir = [h.cos(), h.sin()];
        // Lanes arriving at the junction on roads crossing the ego's.
        let mut cross: Vec<usize> = net
            .lanes
            .iter()
            .filter(|l| {
                l.kind == LaneKind::Driving
                    && l.node == j.node
                    && l.road != incoming_road
                    && l.index == 0
            })
            .filter(|l| {
                let pts = l.path.points();
                let (a, b) = (pts[0], pts[pts.len() - 1]);
                v2::dot(v2::unit(v2::sub(b, a)), dir).abs() < 0.5
            })
            .map(|l| l.id)
            .collect();
        cross.sort_unstable();
        for (k, &v) in item.vehicles.iter().enumerate() {
            let Some(&lane) = cross.get(k % cross.len().max(1)) else {
                break;
            };
            let len = net.lanes[lane].path.length_m();
            let driver = traffic.new_driver(
                v,
                vec![lane],
                (len - 30.0 - 9.0 * (k / cross.len().max(1)) as f64).max(0.0),
                6.0,
                None,
            );
            traffic.activate(v, Motion::Drive(driver));
        }
        return Some(format!(
            "cross traffic arrives at {}",
            net.nodes[j.node].spec.id
        ));
    }

    None
}

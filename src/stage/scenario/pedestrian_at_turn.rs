//! `pedestrian_at_turn`: at the first junction after the scenario's distance where the route
//! turns left or right, a pedestrian crosses the road the ego turns into: on that road's
//! crosswalk at the junction where it has one, else 3 m into the road past the junction's
//! clearance. It is sent as the ego enters the junction, from the kerb on the ego's side of the
//! exit road, at the pace (1–2 m/s, a walk to a brisk stride) that brings it to the ego's lane
//! as the ego gets there at its speed (at least 3 m/s) (CARLA's `VehicleTurningRoutePedestrian`).
//! Like every scripted crosser it does not yield.

use super::{Fired, Item, Moment};
use crate::route::Route;
use crate::town::network::{Network, v2};
use crate::traffic::{Motion, Traffic};

/// The slowest and fastest pace (m/s).
const PACE_MPS: [f64; 2] = [1.0, 2.0];
/// How far beyond each kerb the walk starts and ends (m).
const BEYOND_KERB_M: f64 = 1.0;

/// Where the pedestrian crosses: the centre of the crossing line, the unit direction across the
/// road, half its length kerb to kerb, and the route distance where the ego's path meets it.
struct Crossing {
    centre: [f64; 2],
    across: [f64; 2],
    half_length_m: f64,
    ego_s_m: f64,
}

/// Sends the pedestrian when the ego is close enough; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    let net = &m.town.network;
    let j = m.route.staging_junction(item.kind, item.at_m, net)?;
    if m.progress_m < j.s_m - 2.0 {
        return None;
    }
    let crossing = crossing_on_exit(m.route, net, j.connector)?;
    let &ped = item.pedestrians.first()?;
    let ego_lane_at = m.route.plan.path.point_at(crossing.ego_s_m);
    let ego_side = v2::dot(v2::sub(ego_lane_at, crossing.centre), crossing.across);
    // From the kerb on the ego's side of the road, across the ego's lane.
    let toward = if ego_side >= 0.0 {
        v2::scale(crossing.across, -1.0)
    } else {
        crossing.across
    };
    let reach = crossing.half_length_m + BEYOND_KERB_M;
    let walk_to_lane = (reach - ego_side.abs()).max(1.0);
    let ego_time = (crossing.ego_s_m - m.progress_m).max(0.0) / m.ego_speed_mps.max(3.0);
    let pace = (walk_to_lane / ego_time.max(0.1)).clamp(PACE_MPS[0], PACE_MPS[1]);
    let start = v2::sub(crossing.centre, v2::scale(toward, reach));
    let end = v2::add(crossing.centre, v2::scale(toward, reach));
    traffic.activate(
        ped,
        Motion::Scripted {
            path: crate::control::LanePath::new(vec![start, end], false),
            s_m: 0.0,
            speed_mps: pace,
            held_since_s: None,
            leaves_at_end: false,
        },
    );
    Some(Fired::new(
        format!(
            "a pedestrian crosses the road the ego turns into at {}",
            net.nodes[j.node].spec.id
        ),
        &[ped],
    ))
}

/// The crossing on the road the route leaves junction connector `connector` by.
fn crossing_on_exit(route: &Route, net: &Network, connector: usize) -> Option<Crossing> {
    let k = route.plan.pieces.iter().position(|p| p.lane == connector)?;
    let exit = route.plan.pieces.get(k + 1)?;
    let lane = &net.lanes[exit.lane];
    let road = &net.roads[lane.road?];
    let exit_start_s = route.plan.piece_s_m[k + 1] - exit.from_s_m;
    let node_at = net.nodes[net.lanes[connector].node].spec.at;
    // The crosswalk on the exit road nearest the junction, if it is at the junction.
    let walk = net
        .crosswalks
        .iter()
        .filter(|c| Some(c.road) == lane.road)
        .map(|c| (v2::dist(c.centre, node_at), c))
        .filter(|(d, _)| *d < net.nodes[net.lanes[connector].node].radius_m + 8.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| (c.centre, c.across, c.half_length_m));
    let (centre, across, half) = match walk {
        Some(w) => w,
        None => {
            let p = lane.path.point_at(3.0);
            let q = lane.path.point_at(4.0);
            let along = v2::unit(v2::sub(q, p));
            let across = v2::right(along);
            // Back from the lane's centre to the road's centre line.
            let own =
                crate::town::network::lane_offset_m(road, net.lane_width_m, lane.kind, lane.index);
            (
                v2::sub(p, v2::scale(across, own)),
                across,
                road.half_width_m,
            )
        }
    };
    let on_lane = lane.path.project(centre)?;
    Some(Crossing {
        centre,
        across,
        half_length_m: half,
        ego_s_m: exit_start_s + on_lane.s_m,
    })
}

//! Route validation and planning: each waypoint is matched to a driving lane, each leg to a
//! connected lane path (with lane changes where the road has several lanes), and each leg's
//! junction turns are checked against its command. A broken route is an error naming the
//! file and the waypoint.

use std::collections::BinaryHeap;

use serde::Serialize;

use super::spec::{Command, RouteSpec};
use crate::control::LanePath;
use crate::town::network::{LaneKind, Network, Turn};

/// A route error.
#[derive(Debug, thiserror::Error)]
#[error("route {path}: {place}: {message}")]
pub struct RouteError {
    /// The route file.
    pub path: String,
    /// Where: `waypoint 3 (120.0, 45.5)` or `the route`.
    pub place: String,
    /// What is wrong.
    pub message: String,
}

/// One piece of a planned route: a lane from one arc length to another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoutePiece {
    /// Lane.
    pub lane: usize,
    /// Start arc length (m).
    pub from_s_m: f64,
    /// End arc length (m).
    pub to_s_m: f64,
}

/// A junction the route passes through.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RouteJunction {
    /// The node.
    pub node: usize,
    /// Route distance where the route enters the junction (m).
    pub s_m: f64,
    /// The lane the route arrives on.
    pub incoming_lane: usize,
    /// The connector taken.
    pub connector: usize,
    /// The turn.
    pub turn: Turn,
}

/// A validated route.
#[derive(Debug, Clone)]
pub struct RoutePlan {
    /// Junctions (three or more roads) along the route, in order.
    pub junctions: Vec<RouteJunction>,
    /// Route distance where each piece starts (m).
    pub piece_s_m: Vec<f64>,
    /// The lane pieces in order (a lane change starts the next lane where the last one ended).
    pub pieces: Vec<RoutePiece>,
    /// The centre line the ego should follow.
    pub path: LanePath,
    /// Junction turns along the route: (node, turn).
    pub turns: Vec<(usize, Turn)>,
    /// Route distance of each waypoint (m).
    pub waypoint_s_m: Vec<f64>,
}

impl RoutePlan {
    /// Route length (m).
    pub fn length_m(&self) -> f64 {
        self.path.length_m()
    }
}

const LANE_CHANGE_COST_M: f64 = 15.0;

/// Shortest leg between two waypoints on the same lane (m).
const MIN_LEG_M: f64 = 1.0;

/// Most waypoints in a route.
const MAX_WAYPOINTS: usize = 200;

/// Shortest route (m): a route must lead somewhere to be driven and scored.
const MIN_ROUTE_M: f64 = 10.0;

/// Shortest lane sequence from `from` to `to`, over successors and lane changes.
fn search(net: &Network, from: usize, to: usize) -> Option<Vec<usize>> {
    #[derive(PartialEq)]
    struct Item(f64, usize);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
        }
    }
    let mut dist = vec![f64::INFINITY; net.lanes.len()];
    let mut prev = vec![usize::MAX; net.lanes.len()];
    let mut heap = BinaryHeap::new();
    // Leave the start lane first (a target behind the start on the same lane needs a loop).
    for &v in net.lanes[from]
        .successors
        .iter()
        .chain(net.lanes[from].left.iter())
        .chain(net.lanes[from].right.iter())
    {
        let cost = if net.lanes[from].successors.contains(&v) {
            net.lanes[v].path.length_m()
        } else {
            LANE_CHANGE_COST_M
        };
        if cost < dist[v] {
            dist[v] = cost;
            prev[v] = from;
            heap.push(Item(cost, v));
        }
    }
    while let Some(Item(d, u)) = heap.pop() {
        if u == to {
            break;
        }
        if d > dist[u] {
            continue;
        }
        let l = &net.lanes[u];
        let moves = l
            .successors
            .iter()
            .map(|&v| (v, net.lanes[v].path.length_m()))
            .chain(
                l.left
                    .iter()
                    .chain(l.right.iter())
                    .map(|&v| (v, LANE_CHANGE_COST_M)),
            );
        for (v, c) in moves {
            if d + c < dist[v] {
                dist[v] = d + c;
                prev[v] = u;
                heap.push(Item(d + c, v));
            }
        }
    }
    if !dist[to].is_finite() {
        return None;
    }
    let mut path = vec![to];
    let mut cur = to;
    while cur != from {
        cur = prev[cur];
        if cur == usize::MAX {
            return None;
        }
        path.push(cur);
    }
    path.reverse();
    Some(path)
}

/// Validates `spec` (read from `path`) on `net` and plans it.
///
/// # Errors
/// [`RouteError`] naming the file and the waypoint.
pub fn plan(spec: &RouteSpec, path: &str, net: &Network) -> Result<RoutePlan, RouteError> {
    let err = |place: String, message: String| RouteError {
        path: path.to_owned(),
        place,
        message,
    };
    if spec.waypoints.len() < 2 {
        return Err(err(
            "the route".into(),
            "needs at least two waypoints".into(),
        ));
    }
    if spec.waypoints.len() > MAX_WAYPOINTS {
        return Err(err(
            "the route".into(),
            format!(
                "has {} waypoints: at most {MAX_WAYPOINTS}",
                spec.waypoints.len()
            ),
        ));
    }
    if let Some(i) = spec
        .waypoints
        .iter()
        .position(|w| !w.at.iter().all(|v| v.is_finite()))
    {
        return Err(err(
            waypoint_place(spec, i),
            "`at` must be two finite numbers".into(),
        ));
    }
    let matched = match_waypoints(spec, net).map_err(|(place, message)| err(place, message))?;
    let mut pieces: Vec<RoutePiece> = Vec::new();
    let mut turns = Vec::new();
    for i in 0..matched.len() - 1 {
        let (a, sa) = matched[i];
        let (b, sb) = matched[i + 1];
        if a == b && (sb - sa).abs() < MIN_LEG_M {
            return Err(err(
                waypoint_place(spec, i + 1),
                format!(
                    "is where waypoint {i} is (less than {MIN_LEG_M} m along the lane): a leg must lead somewhere"
                ),
            ));
        }
        let lanes = if a == b && sb >= sa {
            vec![a]
        } else {
            search(net, a, b).ok_or_else(|| {
                err(
                    waypoint_place(spec, i + 1),
                    format!("no connected lane path from waypoint {i}"),
                )
            })?
        };
        let leg_turns = check_leg_turns(spec, net, i + 1, &lanes)
            .map_err(|message| err(waypoint_place(spec, i + 1), message))?;
        turns.extend(leg_turns);
        leg_pieces(net, &lanes, sa, sb, &mut pieces);
    }
    let (path_line, piece_s_m) = centre_line(net, &pieces);
    let length = path_line.length_m();
    if length.is_nan() || length < MIN_ROUTE_M {
        return Err(err(
            "the route".into(),
            format!(
                "is {:.1} m long: a route must be at least {MIN_ROUTE_M} m",
                path_line.length_m()
            ),
        ));
    }
    let junctions = route_junctions(net, &pieces, &piece_s_m);
    // Waypoint distances measured on the centre line.
    let waypoint_s_m = spec
        .waypoints
        .iter()
        .map(|w| path_line.project(w.at).map_or(0.0, |p| p.s_m))
        .collect();
    check_scenarios(spec, &path_line).map_err(|(place, message)| err(place, message))?;
    Ok(RoutePlan {
        junctions,
        piece_s_m,
        pieces,
        path: path_line,
        turns,
        waypoint_s_m,
    })
}

/// How a waypoint is named in errors.
fn waypoint_place(spec: &RouteSpec, i: usize) -> String {
    format!(
        "waypoint {i} ({:.1}, {:.1})",
        spec.waypoints[i].at[0], spec.waypoints[i].at[1]
    )
}

/// Each waypoint on the nearest driving lane (lanes are 3.5 m apart, so within 2 m of a lane
/// centre there is one): (lane, arc length); or the place and why not.
fn match_waypoints(spec: &RouteSpec, net: &Network) -> Result<Vec<(usize, f64)>, (String, String)> {
    let mut matched = Vec::new();
    for i in 0..spec.waypoints.len() {
        let Some((lane, proj)) = net.nearest_lane(spec.waypoints[i].at, None, 2.0, false) else {
            return Err((
                waypoint_place(spec, i),
                "is not within 2 m of a driving lane's centre".into(),
            ));
        };
        matched.push((lane, proj.s_m));
    }
    Ok(matched)
}

/// The junction turns of the leg to waypoint `to` (at real junctions: three or more roads),
/// checked against its command: its last junction must make the turn the command names, and
/// every earlier one go straight.
fn check_leg_turns(
    spec: &RouteSpec,
    net: &Network,
    to: usize,
    lanes: &[usize],
) -> Result<Vec<(usize, Turn)>, String> {
    let leg_turns: Vec<(usize, Turn)> = lanes
        .iter()
        .filter(|&&l| {
            net.lanes[l].kind == LaneKind::Connector && net.nodes[net.lanes[l].node].arms.len() >= 3
        })
        .filter_map(|&l| net.lanes[l].turn.map(|t| (net.lanes[l].node, t)))
        .collect();
    let command = spec.waypoints[to].command;
    let expected_last = match command {
        Command::FollowLane => None,
        Command::Left => Some(Turn::Left),
        Command::Right => Some(Turn::Right),
        Command::Straight => Some(Turn::Straight),
    };
    let (last, earlier) = match expected_last {
        Some(_) => (
            leg_turns.last().map(|t| t.1),
            &leg_turns[..leg_turns.len().saturating_sub(1)],
        ),
        None => (None, &leg_turns[..]),
    };
    if let Some(want) = expected_last
        && last != Some(want)
    {
        return Err(format!(
            "the command is {command:?} but the leg's last junction turn is {}",
            last.map_or("none (no junction)".to_owned(), |t| format!("{t:?}"))
        ));
    }
    if let Some((node, t)) = earlier.iter().find(|(_, t)| *t != Turn::Straight) {
        return Err(format!(
            "the leg turns {t:?} at junction {} before its last junction; add a waypoint there",
            net.nodes[*node].spec.id
        ));
    }
    Ok(leg_turns)
}

/// Appends the pieces of a leg over `lanes`: the first lane from `sa` (or from where a lane
/// change lands), the last to `sb`.
fn leg_pieces(net: &Network, lanes: &[usize], sa: f64, sb: f64, pieces: &mut Vec<RoutePiece>) {
    let mut entry_s = sa;
    for (k, &l) in lanes.iter().enumerate() {
        let len = net.lanes[l].path.length_m();
        let next = lanes.get(k + 1).copied();
        let is_change =
            next.is_some_and(|n| net.lanes[l].left == Some(n) || net.lanes[l].right == Some(n));
        let exit_s = if k + 1 == lanes.len() {
            sb
        } else if is_change {
            // Change lanes halfway along what is left of this lane.
            (entry_s + (len - entry_s) * 0.4).min(len)
        } else {
            len
        };
        if exit_s > entry_s || k + 1 == lanes.len() {
            let from = entry_s.min(exit_s);
            match pieces.last_mut() {
                // A waypoint in the middle of a lane: the leg after it goes on along the same
                // piece.
                Some(p) if p.lane == l && (p.to_s_m - from).abs() < 1e-9 => {
                    p.to_s_m = p.to_s_m.max(exit_s);
                }
                _ => pieces.push(RoutePiece {
                    lane: l,
                    from_s_m: from,
                    to_s_m: exit_s,
                }),
            }
        }
        entry_s = if is_change {
            (exit_s + 8.0).min(next.map_or(len, |n| net.lanes[n].path.length_m()))
        } else {
            0.0
        };
    }
}

/// The centre line: the pieces' points, joined (a lane change becomes a short diagonal); and
/// where each piece starts along it.
fn centre_line(net: &Network, pieces: &[RoutePiece]) -> (LanePath, Vec<f64>) {
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut piece_s_m = Vec::with_capacity(pieces.len());
    let mut acc = 0.0;
    for p in pieces {
        if let Some(last) = points.last() {
            let first = net.lanes[p.lane].path.point_at(p.from_s_m);
            acc += ((first[0] - last[0]).powi(2) + (first[1] - last[1]).powi(2)).sqrt();
        }
        piece_s_m.push(acc);
        acc += p.to_s_m - p.from_s_m;
        let lane = &net.lanes[p.lane].path;
        let n = ((p.to_s_m - p.from_s_m) / 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let s = p.from_s_m + (p.to_s_m - p.from_s_m) * k as f64 / n as f64;
            let q = lane.point_at(s);
            if points
                .last()
                .is_none_or(|l| (l[0] - q[0]).abs() + (l[1] - q[1]).abs() > 1e-6)
            {
                points.push(q);
            }
        }
    }
    (LanePath::new(points, false), piece_s_m)
}

/// The junctions the route passes (connectors at nodes of three or more roads).
fn route_junctions(net: &Network, pieces: &[RoutePiece], piece_s_m: &[f64]) -> Vec<RouteJunction> {
    pieces
        .iter()
        .enumerate()
        .filter(|(k, p)| {
            *k > 0
                && net.lanes[p.lane].kind == LaneKind::Connector
                && net.nodes[net.lanes[p.lane].node].arms.len() >= 3
        })
        .filter_map(|(k, p)| {
            let l = &net.lanes[p.lane];
            Some(RouteJunction {
                node: l.node,
                s_m: piece_s_m[k],
                incoming_lane: pieces[k - 1].lane,
                connector: p.lane,
                turn: l.turn?,
            })
        })
        .collect()
}

/// Every scenario lies on the route, 20 m from either end at least.
fn check_scenarios(spec: &RouteSpec, path_line: &LanePath) -> Result<(), (String, String)> {
    for (k, sc) in spec.scenarios.iter().enumerate() {
        if !(20.0..=path_line.length_m() - 20.0).contains(&sc.at_m) {
            return Err((
                format!("scenario {k} ({})", sc.kind.label()),
                format!(
                    "at_m = {} is outside the route (20 m .. {:.0} m)",
                    sc.at_m,
                    path_line.length_m() - 20.0
                ),
            ));
        }
    }
    Ok(())
}

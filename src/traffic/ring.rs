//! Who may enter a roundabout. A driver about to take a connector round the ring gives way to
//! every driver whose way round passes its entry and would reach it before the entering one
//! has cleared it, with [`MARGIN_S`] to spare (on the ring upstream, or entering from the arm
//! before with its reservation), and waits for one merging ahead of it onto its way. The
//! others on the ring are left to car following: the roundabout's connectors all conflict,
//! but holding one does not keep the whole ring.

use std::collections::BTreeMap;

use crate::town::network::Network;
use crate::town::network::roundabout::ring_radius_m;

/// Time to spare between the entering driver clearing its entry and one coming round reaching
/// it (s).
const MARGIN_S: f64 = 1.5;
/// The speed an entering driver is taken to average from its line to clear of its entry
/// (m/s): it may start from a stand.
const ENTERING_MPS: f64 = 3.5;
/// The slowest speed one coming round is taken to keep (m/s).
const COMING_MIN_MPS: f64 = 2.0;
/// A vehicle's length, front to rear, for clearing a point (m).
const LENGTH_M: f64 = 4.8;
/// How far past a point the rear of a driver must be before it is out of the way (m).
const PAST_M: f64 = 2.0;
/// Closer than this to a path, a point is on it (m).
const ON_PATH_M: f64 = 2.0;

/// Where connector `lane` joins its roundabout's ring: its first point on the ring's radius.
fn entry_point(net: &Network, lane: usize) -> Option<[f64; 2]> {
    let l = net.lanes.get(lane)?;
    let node = net.nodes.get(l.node)?;
    let (c, r) = (node.spec.at, ring_radius_m(node.spec.island_radius_m));
    l.path
        .points()
        .iter()
        .copied()
        .find(|p| ((p[0] - c[0]).hypot(p[1] - c[1]) - r).abs() < 0.05)
}

/// The arc length on connector `on` where it passes point `p`, if it does.
fn passes(net: &Network, on: usize, p: [f64; 2]) -> Option<f64> {
    let proj = net.lanes.get(on)?.path.project(p)?;
    (proj.lateral_m.abs() < ON_PATH_M).then_some(proj.s_m)
}

/// Whether roundabout connector `lane` is taken for driver `who`: some other driver holding a
/// connector that conflicts with it (in `occupied`, at the rear arc length and speed
/// `lane_occupants` gives, or still before the ring with a reservation) comes round past its
/// entry before `who` would have cleared it, or is merging onto its way ahead of it.
pub(super) fn ring_taken(
    net: &Network,
    occupied: &BTreeMap<usize, Vec<usize>>,
    lane_occupants: &BTreeMap<usize, Vec<(usize, f64, f64)>>,
    lane: usize,
    who: usize,
) -> bool {
    let Some(mine) = entry_point(net, lane) else {
        return false;
    };
    let l = &net.lanes[lane];
    // From where `who` is on its approach to clear of its entry, at an entering pace.
    let to_line = l
        .predecessors
        .iter()
        .find_map(|&p| {
            let (_, rear, _) = lane_occupants.get(&p)?.iter().find(|x| x.0 == who)?;
            Some((net.lanes[p].path.length_m() - rear - LENGTH_M).max(0.0))
        })
        .unwrap_or(0.0);
    let to_entry = passes(net, lane, mine).unwrap_or(0.0);
    let clear_in_s = (to_line + to_entry + LENGTH_M) / ENTERING_MPS;
    l.conflicts.iter().any(|&c| {
        let Some(holders) = occupied.get(&c) else {
            return false;
        };
        holders.iter().any(|&o| {
            if o == who {
                return false;
            }
            // A reservation before the ring: at the connector's start.
            let (rear, speed) = lane_occupants
                .get(&c)
                .and_then(|v| v.iter().find(|x| x.0 == o))
                .map_or((0.0, 0.0), |x| (x.1, x.2));
            let coming_round = passes(net, c, mine).is_some_and(|s| {
                let to_point = s - rear - LENGTH_M;
                rear < s + PAST_M && to_point / speed.max(COMING_MIN_MPS) < clear_in_s + MARGIN_S
            });
            let merging_ahead = entry_point(net, c).is_some_and(|theirs| {
                passes(net, lane, theirs).is_some()
                    && passes(net, c, theirs).is_some_and(|s| rear < s + PAST_M)
            });
            coming_round || merging_ahead
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::town::{LaneKind, Town, Turn};

    /// Meadow's west roundabout: (the connector from `from_arm` taking `turn`).
    fn connector(net: &Network, node: usize, from_arm: usize, turn: Turn) -> usize {
        let (road, _) = net.nodes[node].arms[from_arm];
        net.lanes
            .iter()
            .find(|l| {
                l.kind == LaneKind::Connector
                    && l.node == node
                    && l.turn == Some(turn)
                    && l.predecessors.first().is_some_and(|&p| {
                        net.lanes[p].road == Some(road) && net.lanes[p].kind == LaneKind::Driving
                    })
            })
            .map(|l| l.id)
            .expect("connector")
    }

    #[test]
    fn a_driver_gives_way_to_one_coming_round_but_not_to_one_gone_past() {
        let town = Town::load("meadow").expect("loads");
        let net = &town.network;
        let node = (0..net.nodes.len())
            .find(|&i| net.is_roundabout(i) && net.nodes[i].arms.len() == 4)
            .expect("four-arm roundabout");
        // Arms in counter-clockwise order; from arm 0, straight on passes arm 1's entry.
        let round = connector(net, node, 0, Turn::Straight);
        let entering = connector(net, node, 1, Turn::Right);
        let s_entry = passes(net, round, entry_point(net, entering).expect("entry"))
            .expect("the way round passes the next arm's entry");
        let at = |rear: f64| {
            let occupied = BTreeMap::from([(round, vec![7])]);
            let occupants = BTreeMap::from([(round, vec![(7, rear, 5.0)])]);
            ring_taken(net, &occupied, &occupants, entering, 3)
        };
        // The entering driver is at its line (not on the approach's occupants): it clears its
        // entry in (to entry + length) / 3.5 m/s.
        assert!(at(s_entry - 10.0), "10 m before the entry: give way");
        assert!(
            !at(s_entry - 80.0),
            "80 m before at 5 m/s: time to enter first"
        );
        assert!(!at(s_entry + 5.0), "gone past: free");
        // Its own holding never blocks it.
        let occupied = BTreeMap::from([(entering, vec![3])]);
        assert!(!ring_taken(net, &occupied, &BTreeMap::new(), entering, 3));
    }
}

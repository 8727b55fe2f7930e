//! The lanes through junctions: for every pair of arriving and leaving roads at a node, the turn
//! it makes and which lanes connect (right from the kerb lane, left from the innermost,
//! straight lane to lane, bike lane to bike lane; at bends and turnarounds every lane goes on),
//! each connector a curve from lane end to lane start (at a roundabout, the way round its
//! island: [`super::roundabout`]); and which connectors conflict.

use super::geometry::{bezier, v2};
use super::{EndControl, Lane, LaneKind, Network, Turn, roundabout, turnaround};
use crate::control::LanePath;

/// A connection to make: from lane, to lane, the turn.
type Connection = (usize, usize, Turn);

impl Network {
    pub(super) fn build_connectors(&mut self) {
        for ni in 0..self.nodes.len() {
            for (from, to, turn) in self.connections_at(ni) {
                self.add_connector(ni, from, to, turn);
            }
        }
    }

    /// Every connection through node `ni`, sorted, without repeats.
    fn connections_at(&self, ni: usize) -> Vec<Connection> {
        let (incoming, outgoing) = self.lanes_at(ni);
        let dead_end = self.nodes[ni].arms.len() == 1;
        let roundabout = self.is_roundabout(ni);
        let mut new: Vec<Connection> = Vec::new();
        for (in_road, in_lanes) in &incoming {
            for (out_road, out_lanes) in &outgoing {
                if roundabout {
                    self.through_roundabout(*in_road, *out_road, in_lanes, out_lanes, &mut new);
                    continue;
                }
                if in_road == out_road && !dead_end {
                    continue;
                }
                let Some(turn) = self.turn_between(*in_road, *out_road, in_lanes, out_lanes) else {
                    continue;
                };
                if self.nodes[ni].arms.len() <= 2 {
                    self.through_bend(in_lanes, out_lanes, turn, &mut new);
                } else {
                    self.through_junction(in_lanes, out_lanes, turn, &mut new);
                }
            }
        }
        new.sort_unstable();
        new.dedup();
        new
    }

    /// The turn from one road's arriving lanes to another's leaving lanes; none for a turn
    /// back sharper than 150° between different roads.
    fn turn_between(
        &self,
        in_road: usize,
        out_road: usize,
        in_lanes: &[usize],
        out_lanes: &[usize],
    ) -> Option<Turn> {
        let probe_in = *in_lanes.first()?;
        let probe_out = *out_lanes.first()?;
        let din = self.lane_dir(probe_in);
        let dout = self.lane_dir(probe_out);
        let angle = v2::cross(din, dout).atan2(v2::dot(din, dout));
        Some(if in_road == out_road {
            Turn::UTurn
        } else if angle.abs() < 35f64.to_radians() {
            Turn::Straight
        } else if angle.abs() > 150f64.to_radians() {
            return None;
        } else if angle > 0.0 {
            Turn::Left
        } else {
            Turn::Right
        })
    }

    /// The lanes among `lanes` of kind `kind`.
    fn of_kind(&self, lanes: &[usize], kind: LaneKind) -> Vec<usize> {
        lanes
            .iter()
            .copied()
            .filter(|l| self.lanes[*l].kind == kind)
            .collect()
    }

    /// A bend (two roads, no junction) or a dead end's turnaround: every lane continues,
    /// whatever the turn.
    fn through_bend(
        &self,
        in_lanes: &[usize],
        out_lanes: &[usize],
        turn: Turn,
        new: &mut Vec<Connection>,
    ) {
        let di = self.of_kind(in_lanes, LaneKind::Driving);
        let dout_l = self.of_kind(out_lanes, LaneKind::Driving);
        for (i, &l) in di.iter().enumerate() {
            if let Some(&o) = dout_l.get(i.min(dout_l.len().saturating_sub(1))) {
                new.push((l, o, turn));
            }
        }
        if let (Some(&b), Some(&o)) = (
            self.of_kind(in_lanes, LaneKind::Bike).first(),
            self.of_kind(out_lanes, LaneKind::Bike)
                .first()
                .or(dout_l.first()),
        ) {
            new.push((b, o, turn));
        }
    }

    /// A junction: straight lane to lane, right from the kerb lane, left (and U-turns) from
    /// the innermost; bike lanes to bike lanes, or to the kerb lane where there is none.
    fn through_junction(
        &self,
        in_lanes: &[usize],
        out_lanes: &[usize],
        turn: Turn,
        new: &mut Vec<Connection>,
    ) {
        let di = self.of_kind(in_lanes, LaneKind::Driving);
        let dout_l = self.of_kind(out_lanes, LaneKind::Driving);
        let (bi, bo) = (
            self.of_kind(in_lanes, LaneKind::Bike),
            self.of_kind(out_lanes, LaneKind::Bike),
        );
        match turn {
            Turn::Straight => {
                for (i, &l) in di.iter().enumerate() {
                    if let Some(&o) = dout_l.get(i.min(dout_l.len().saturating_sub(1))) {
                        new.push((l, o, turn));
                    }
                }
                if let (Some(&b), Some(&o)) = (bi.first(), bo.first().or(dout_l.first())) {
                    new.push((b, o, turn));
                } else if let (None, Some(&o), Some(&_)) = (bi.first(), bo.first(), di.first()) {
                    // A road without a bike lane feeds the next road's bike lane from its kerb lane.
                    new.push((di[0], o, turn));
                }
            }
            Turn::Right => {
                if let (Some(&l), Some(&o)) = (di.first(), dout_l.first()) {
                    new.push((l, o, turn));
                }
                if let (Some(&b), Some(&o)) = (bi.first(), bo.first().or(dout_l.first())) {
                    new.push((b, o, turn));
                }
            }
            Turn::Left | Turn::UTurn => {
                if let (Some(&l), Some(&o)) = (di.last(), dout_l.last()) {
                    new.push((l, o, turn));
                }
                if turn == Turn::UTurn
                    && let (Some(&b), Some(&o)) = (bi.first(), bo.first())
                {
                    new.push((b, o, turn));
                }
            }
        }
    }

    /// A roundabout (one lane each way on every road): the kerb lane to the kerb lane, bike
    /// lanes as straight on at a junction, the turn by how far round the ring the exit is; back
    /// out of the arm it came in by too.
    fn through_roundabout(
        &self,
        in_road: usize,
        out_road: usize,
        in_lanes: &[usize],
        out_lanes: &[usize],
        new: &mut Vec<Connection>,
    ) {
        let (Some(&probe_in), Some(&probe_out)) = (in_lanes.first(), out_lanes.first()) else {
            return;
        };
        let turn = roundabout::turn(
            v2::scale(self.lane_dir(probe_in), -1.0),
            self.lane_dir(probe_out),
            in_road == out_road,
        );
        let mut lanes = Vec::new();
        self.through_junction(in_lanes, out_lanes, Turn::Straight, &mut lanes);
        new.extend(lanes.into_iter().map(|(from, to, _)| (from, to, turn)));
    }

    /// Adds the connector lane `from` → `to` through node `ni`: a cubic curve (a turnaround
    /// loop for U-turns, the way round the island at a roundabout), at most 25 km/h when it
    /// turns (a roundabout's ring speed on all of its connectors).
    fn add_connector(&mut self, ni: usize, from: usize, to: usize, turn: Turn) {
        let p0 = *self.lanes[from].path.points().last().unwrap_or(&[0.0, 0.0]);
        let p3 = *self.lanes[to].path.points().first().unwrap_or(&[0.0, 0.0]);
        let din = self.lane_dir(from);
        let dout = self.lane_dir(to);
        let d = v2::dist(p0, p3);
        let k = if turn == Turn::UTurn {
            d.max(3.0) * 0.9
        } else {
            d / 2.6
        };
        let roundabout = self.is_roundabout(ni);
        let island = self.nodes[ni].spec.island_radius_m;
        let pts = if roundabout {
            roundabout::path(self.nodes[ni].spec.at, island, p0, p3)
        } else if turn == Turn::UTurn {
            turnaround(p0, p3, din)
        } else {
            bezier(
                p0,
                v2::add(p0, v2::scale(din, k)),
                v2::sub(p3, v2::scale(dout, k)),
                p3,
                24,
            )
        };
        let id = self.lanes.len();
        let speed = match turn {
            _ if roundabout => self.lanes[from]
                .speed_limit_mps
                .min(roundabout::ring_speed_mps(island)),
            Turn::Straight => self.lanes[from].speed_limit_mps,
            _ => self.lanes[from].speed_limit_mps.min(25.0 / 3.6),
        };
        self.lanes.push(Lane {
            id,
            kind: LaneKind::Connector,
            road: None,
            forward: true,
            index: self.lanes[from].index,
            node: ni,
            turn: Some(turn),
            path: LanePath::new(pts, false),
            speed_limit_mps: speed,
            successors: vec![to],
            predecessors: vec![from],
            left: None,
            right: None,
            end_control: EndControl::None,
            stop_line_s_m: None,
            conflicts: vec![],
            crosswalks: vec![],
        });
        self.lanes[from].successors.push(id);
        self.lanes[to].predecessors.push(id);
    }

    /// Pairs of connectors at the same node that cross, merge, diverge or pass within 3–3.6 m.
    pub(super) fn build_conflicts(&mut self) {
        let connectors: Vec<usize> = self
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Connector)
            .map(|l| l.id)
            .collect();
        let mut conflicts: Vec<(usize, usize)> = Vec::new();
        for (i, &a) in connectors.iter().enumerate() {
            for &b in &connectors[i + 1..] {
                if self.connectors_conflict(a, b) {
                    conflicts.push((a, b));
                }
            }
        }
        for (a, b) in conflicts {
            self.lanes[a].conflicts.push(b);
            self.lanes[b].conflicts.push(a);
        }
    }

    fn connectors_conflict(&self, a: usize, b: usize) -> bool {
        let (la, lb) = (&self.lanes[a], &self.lanes[b]);
        if la.node != lb.node {
            return false;
        }
        // Diverging paths (one lane, two ways) conflict too: a car must not pass a slower
        // one turning off inside the junction.
        let merge = la.successors == lb.successors || la.predecessors == lb.predecessors;
        let turning = la.turn != Some(Turn::Straight) || lb.turn != Some(Turn::Straight);
        let reach = if turning { 3.6 } else { 3.0 };
        let cross = la.path.points().windows(2).any(|s| {
            lb.path
                .points()
                .windows(2)
                .any(|t| v2::segments_cross(s[0], s[1], t[0], t[1]))
        });
        // Paths that come within 3 m also conflict: turning cars sweep wider than their track.
        let close = la
            .path
            .points()
            .iter()
            .any(|p| lb.path.points().iter().any(|q| v2::dist(*p, *q) < reach));
        merge || cross || close
    }
}

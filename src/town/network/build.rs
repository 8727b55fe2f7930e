//! Building the network from the resolved town file: roads and their junction clearances,
//! junction control (signal plans, stop signs), the driving and bike lanes of every road with
//! their stop lines, and the crosswalks.

use std::collections::BTreeMap;

use super::geometry::{sample_line, v2};
use super::*;

impl Network {
    /// Builds the network from resolved nodes and roads.
    pub fn build(nodes: Vec<ResolvedNode>, roads: Vec<ResolvedRoad>, lane_width_m: f64) -> Self {
        let mut roads: Vec<Road> = roads
            .into_iter()
            .map(|spec| Road {
                dir: [0.0, 0.0],
                length_m: 0.0,
                half_width_m: 0.0,
                clear_from_m: 0.0,
                clear_to_m: 0.0,
                spec,
            })
            .collect();
        for r in &mut roads {
            let a = nodes[r.spec.from].at;
            let b = nodes[r.spec.to].at;
            r.length_m = v2::dist(a, b);
            r.dir = v2::unit(v2::sub(b, a));
            let bike = if r.spec.bike_lane { BIKE_LANE_M } else { 0.0 };
            let park = if r.spec.parking { PARKING_M } else { 0.0 };
            r.half_width_m = f64::from(r.spec.lanes_per_direction) * lane_width_m + bike + park;
        }
        let mut net_nodes: Vec<Node> = nodes
            .into_iter()
            .map(|spec| Node {
                spec,
                arms: vec![],
                radius_m: 0.0,
            })
            .collect();
        for (i, r) in roads.iter().enumerate() {
            net_nodes[r.spec.from].arms.push((i, r.dir));
            net_nodes[r.spec.to].arms.push((i, v2::scale(r.dir, -1.0)));
        }
        for n in &mut net_nodes {
            n.arms
                .sort_by(|a, b| a.1[1].atan2(a.1[0]).total_cmp(&b.1[1].atan2(b.1[0])));
            n.radius_m = if n.arms.len() <= 1 {
                0.0
            } else {
                n.arms
                    .iter()
                    .map(|(r, _)| roads[*r].half_width_m)
                    .fold(0.0, f64::max)
                    + 1.5
            }
            // Room for a car to turn: kerb-lane turns get a radius of about 8 m.
            .max(if n.arms.len() <= 1 {
                0.0
            } else {
                MIN_JUNCTION_RADIUS_M
            })
            .max(if n.spec.control == Control::Roundabout {
                roundabout::clearance_m(n.spec.island_radius_m)
            } else {
                0.0
            });
        }
        for r in &mut roads {
            r.clear_from_m = net_nodes[r.spec.from].radius_m;
            r.clear_to_m = net_nodes[r.spec.to].radius_m;
        }

        let mut net = Network {
            nodes: net_nodes,
            roads,
            lanes: vec![],
            signals: vec![],
            stop_signs: vec![],
            crosswalks: vec![],
            lane_width_m,
        };
        net.build_control();
        net.build_road_lanes();
        net.build_connectors();
        net.build_conflicts();
        net.build_crosswalks();
        net.index_crosswalks();
        net
    }

    pub(super) fn index_crosswalks(&mut self) {
        for l in &mut self.lanes {
            let Some(r) = l.road else { continue };
            for (ci, cw) in self.crosswalks.iter().enumerate() {
                if cw.road != r {
                    continue;
                }
                if let Some(p) = l.path.project(cw.centre)
                    && p.lateral_m.abs() <= cw.half_length_m + 0.5
                {
                    l.crosswalks
                        .push((ci, (p.s_m - CROSSWALK_M / 2.0).max(0.0)));
                }
            }
        }
    }

    pub(super) fn build_control(&mut self) {
        for (ni, node) in self.nodes.iter().enumerate() {
            if node.arms.len() < 2 {
                continue;
            }
            match node.spec.control {
                Control::Signal => {
                    let approaches: Vec<(usize, [f64; 2])> = node
                        .arms
                        .iter()
                        .map(|(r, out)| (*r, v2::scale(*out, -1.0)))
                        .collect();
                    // Pair anti-parallel approaches into one phase.
                    let mut phase_of = vec![usize::MAX; approaches.len()];
                    let mut phases = 0;
                    for i in 0..approaches.len() {
                        if phase_of[i] != usize::MAX {
                            continue;
                        }
                        phase_of[i] = phases;
                        for j in i + 1..approaches.len() {
                            if phase_of[j] == usize::MAX
                                && v2::dot(approaches[i].1, approaches[j].1) < -0.9
                            {
                                phase_of[j] = phases;
                            }
                        }
                        phases += 1;
                    }
                    self.signals.push(SignalPlan {
                        node: ni,
                        approaches,
                        phase_of,
                        phases,
                        timing: node.spec.signal,
                    });
                }
                Control::AllWayStop | Control::Stop => {
                    for (r, out) in &node.arms {
                        let road = &self.roads[*r];
                        let other = if road.spec.from == ni {
                            road.spec.to
                        } else {
                            road.spec.from
                        };
                        let listed = node
                            .spec
                            .stop_from
                            .iter()
                            .any(|id| *id == self.nodes[other].spec.id);
                        if node.spec.control == Control::AllWayStop || listed {
                            self.stop_signs.push(StopSign {
                                node: ni,
                                road: *r,
                                inbound: v2::scale(*out, -1.0),
                            });
                        }
                    }
                }
                Control::None | Control::Roundabout => {}
            }
        }
    }

    pub(super) fn end_control(&self, node: usize, road: usize) -> EndControl {
        for (si, s) in self.signals.iter().enumerate() {
            if s.node == node
                && let Some(a) = s.approaches.iter().position(|(r, _)| *r == road)
            {
                return EndControl::Signal {
                    signal: si,
                    approach: a,
                };
            }
        }
        for (i, s) in self.stop_signs.iter().enumerate() {
            if s.node == node && s.road == road {
                return EndControl::Stop { sign: i };
            }
        }
        EndControl::None
    }

    pub(super) fn build_road_lanes(&mut self) {
        let w = self.lane_width_m;
        for ri in 0..self.roads.len() {
            let road = self.roads[ri].clone();
            for forward in [true, false] {
                let (from, to) = if forward {
                    (road.spec.from, road.spec.to)
                } else {
                    (road.spec.to, road.spec.from)
                };
                let dir = if forward {
                    road.dir
                } else {
                    v2::scale(road.dir, -1.0)
                };
                let (clear_start, clear_end) = if forward {
                    (road.clear_from_m, road.clear_to_m)
                } else {
                    (road.clear_to_m, road.clear_from_m)
                };
                let a = self.nodes[from].spec.at;
                let b = self.nodes[to].spec.at;
                let right = v2::right(dir);
                let control = self.end_control(to, ri);
                let mut kinds: Vec<(LaneKind, u32)> = (0..road.spec.lanes_per_direction)
                    .map(|i| (LaneKind::Driving, i))
                    .collect();
                if road.spec.bike_lane {
                    kinds.push((LaneKind::Bike, 0));
                }
                let first = self.lanes.len();
                for (kind, index) in kinds {
                    let off = v2::scale(right, lane_offset_m(&road, w, kind, index));
                    let start = v2::add(v2::add(a, v2::scale(dir, clear_start)), off);
                    let end = v2::add(v2::sub(b, v2::scale(dir, clear_end)), off);
                    let path = LanePath::new(sample_line(start, end, 5.0), false);
                    let controlled = control != EndControl::None;
                    let stop_line_s_m =
                        controlled.then(|| (path.length_m() - STOP_LINE_BACK_M).max(0.0));
                    let id = self.lanes.len();
                    self.lanes.push(Lane {
                        id,
                        kind,
                        road: Some(ri),
                        forward,
                        index,
                        node: to,
                        turn: None,
                        path,
                        speed_limit_mps: if kind == LaneKind::Bike {
                            road.spec.speed_limit_mps.min(25.0 / 3.6)
                        } else {
                            road.spec.speed_limit_mps
                        },
                        successors: vec![],
                        predecessors: vec![],
                        left: None,
                        right: None,
                        end_control: control,
                        stop_line_s_m,
                        conflicts: vec![],
                        crosswalks: vec![],
                    });
                }
                // Neighbours among the driving lanes.
                let n = road.spec.lanes_per_direction as usize;
                for i in 0..n {
                    let id = first + i;
                    self.lanes[id].left = (i + 1 < n).then_some(id + 1);
                    self.lanes[id].right = (i > 0).then(|| id - 1);
                }
            }
        }
    }

    /// Road lanes arriving at (`incoming`) and leaving (`outgoing`) a node, by road.
    pub(super) fn lanes_at(
        &self,
        node: usize,
    ) -> (BTreeMap<usize, Vec<usize>>, BTreeMap<usize, Vec<usize>>) {
        let mut incoming: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        let mut outgoing: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for l in &self.lanes {
            let Some(r) = l.road else { continue };
            let road = &self.roads[r];
            let (from, to) = if l.forward {
                (road.spec.from, road.spec.to)
            } else {
                (road.spec.to, road.spec.from)
            };
            if to == node {
                incoming.entry(r).or_default().push(l.id);
            }
            if from == node {
                outgoing.entry(r).or_default().push(l.id);
            }
        }
        (incoming, outgoing)
    }

    pub(super) fn lane_dir(&self, lane: usize) -> [f64; 2] {
        let l = &self.lanes[lane];
        let road = &self.roads[l.road.unwrap_or(0)];
        if l.forward {
            road.dir
        } else {
            v2::scale(road.dir, -1.0)
        }
    }

    pub(super) fn build_crosswalks(&mut self) {
        for (ri, road) in self.roads.iter().enumerate() {
            let half = road.half_width_m;
            let across = v2::right(road.dir);
            for (node, from_start) in [(road.spec.from, true), (road.spec.to, false)] {
                let n = &self.nodes[node];
                if n.arms.len() < 3 || n.spec.control == Control::None {
                    continue;
                }
                let s = n.radius_m + CROSSWALK_M / 2.0;
                let centre = if from_start {
                    v2::add(n.spec.at, v2::scale(road.dir, s))
                } else {
                    v2::sub(n.spec.at, v2::scale(road.dir, s))
                };
                let signal = self.signals.iter().position(|p| p.node == node);
                self.crosswalks.push(Crosswalk {
                    road: ri,
                    centre,
                    across,
                    half_length_m: half,
                    signal,
                });
            }
            for &f in &road.spec.crosswalks_at {
                let a = self.nodes[road.spec.from].spec.at;
                self.crosswalks.push(Crosswalk {
                    road: ri,
                    centre: v2::add(a, v2::scale(road.dir, f * road.length_m)),
                    across,
                    half_length_m: half,
                    signal: None,
                });
            }
        }
    }
}

//! The road network of a town, derived from its file: road and junction geometry, the lane
//! graph (driving lanes, bike lanes, junction connectors with their turns and conflicts),
//! stop lines, signal approaches and stop signs, and the pedestrian crosswalks.

use std::collections::BTreeMap;

use serde::Serialize;

use super::spec::{Control, ResolvedNode, ResolvedRoad, SignalTiming};
use crate::control::LanePath;

/// Bike lane width (m).
pub const BIKE_LANE_M: f64 = 1.8;
/// Parking strip width (m).
pub const PARKING_M: f64 = 2.4;
/// Crosswalk width along the road (m).
pub const CROSSWALK_M: f64 = 3.0;
/// Distance of the stop line before a controlled lane's end (m): behind the crosswalk.
pub const STOP_LINE_BACK_M: f64 = CROSSWALK_M + 1.0;

/// 2-D vector helpers.
pub(crate) mod v2 {
    pub fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] + b[0], a[1] + b[1]]
    }
    pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] - b[0], a[1] - b[1]]
    }
    pub fn scale(a: [f64; 2], k: f64) -> [f64; 2] {
        [a[0] * k, a[1] * k]
    }
    pub fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * b[0] + a[1] * b[1]
    }
    pub fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * b[1] - a[1] * b[0]
    }
    pub fn norm(a: [f64; 2]) -> f64 {
        dot(a, a).sqrt()
    }
    pub fn unit(a: [f64; 2]) -> [f64; 2] {
        let n = norm(a).max(1e-12);
        [a[0] / n, a[1] / n]
    }
    /// The right-hand normal of a direction.
    pub fn right(a: [f64; 2]) -> [f64; 2] {
        [a[1], -a[0]]
    }
    pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        norm(sub(a, b))
    }
    /// Whether segments ab and cd cross (proper intersection).
    pub fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
        let d1 = cross(sub(b, a), sub(c, a));
        let d2 = cross(sub(b, a), sub(d, a));
        let d3 = cross(sub(d, c), sub(a, c));
        let d4 = cross(sub(d, c), sub(b, c));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    }
}

/// A road with its derived geometry.
#[derive(Debug, Clone)]
pub struct Road {
    /// The resolved spec.
    pub spec: ResolvedRoad,
    /// Unit direction from `from` to `to`.
    pub dir: [f64; 2],
    /// Centre-line length node to node (m).
    pub length_m: f64,
    /// Half-width of the carriageway (lanes, bike lane, parking), kerb to centre (m).
    pub half_width_m: f64,
    /// Clearance of the junction at the start and at the end (m from the node).
    pub clear_from_m: f64,
    /// See `clear_from_m`.
    pub clear_to_m: f64,
}

/// A node with its derived geometry.
#[derive(Debug, Clone)]
pub struct Node {
    /// The resolved spec.
    pub spec: ResolvedNode,
    /// Incident roads with the direction pointing away from the node, counter-clockwise.
    pub arms: Vec<(usize, [f64; 2])>,
    /// Junction clearance (m): road lanes start this far from the node.
    pub radius_m: f64,
}

/// A turn through a junction.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Turn {
    /// Straight on.
    Straight,
    /// Left.
    Left,
    /// Right.
    Right,
    /// Turning around at a dead end.
    UTurn,
}

/// What a lane is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneKind {
    /// A driving lane of a road.
    Driving,
    /// A bike lane of a road.
    Bike,
    /// A path through a junction.
    Connector,
}

/// What controls the end of a lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndControl {
    /// Nothing.
    None,
    /// A signal approach.
    Signal {
        /// Signal plan index.
        signal: usize,
        /// Approach index within the plan.
        approach: usize,
    },
    /// A stop sign.
    Stop {
        /// Stop sign index.
        sign: usize,
    },
}

/// One lane of the lane graph.
#[derive(Debug, Clone)]
pub struct Lane {
    /// Index in the graph.
    pub id: usize,
    /// Kind.
    pub kind: LaneKind,
    /// The road (driving and bike lanes).
    pub road: Option<usize>,
    /// Whether the lane runs from the road's `from` to its `to`.
    pub forward: bool,
    /// Lane index from the kerb (0 = rightmost driving lane).
    pub index: u32,
    /// The junction (connectors) or the node the lane ends at (road lanes).
    pub node: usize,
    /// Turn (connectors).
    pub turn: Option<Turn>,
    /// Centre line.
    pub path: LanePath,
    /// Speed limit (m/s).
    pub speed_limit_mps: f64,
    /// Lanes that follow.
    pub successors: Vec<usize>,
    /// Lanes that lead here.
    pub predecessors: Vec<usize>,
    /// Neighbour to the left (same direction).
    pub left: Option<usize>,
    /// Neighbour to the right (same direction).
    pub right: Option<usize>,
    /// What controls the lane's end.
    pub end_control: EndControl,
    /// Arc length of the stop line, for controlled lanes (m).
    pub stop_line_s_m: Option<f64>,
    /// Connectors this one conflicts with (crossing or merging), connectors only.
    pub conflicts: Vec<usize>,
    /// Crosswalks over this lane: (crosswalk, arc length of its near edge on the lane).
    pub crosswalks: Vec<(usize, f64)>,
}

/// A signalised junction's plan: approaches grouped into phases that run in turn.
#[derive(Debug, Clone)]
pub struct SignalPlan {
    /// The node.
    pub node: usize,
    /// Approaches: (road, the direction traffic arrives from, unit).
    pub approaches: Vec<(usize, [f64; 2])>,
    /// Phase index of each approach.
    pub phase_of: Vec<usize>,
    /// Number of phases.
    pub phases: usize,
    /// Timing.
    pub timing: SignalTiming,
}

/// A light's state.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum LightState {
    /// Go.
    Green,
    /// Stop if you can.
    Yellow,
    /// Stop.
    Red,
}

impl SignalPlan {
    /// Cycle length (s).
    pub fn cycle_s(&self) -> f64 {
        self.phases as f64 * (self.timing.green_s + self.timing.yellow_s + self.timing.all_red_s)
    }

    /// The state of an approach at time `t_s`.
    pub fn state(&self, approach: usize, t_s: f64) -> LightState {
        let slot = self.timing.green_s + self.timing.yellow_s + self.timing.all_red_s;
        let t = (t_s + self.timing.offset_s).rem_euclid(self.cycle_s());
        let phase = ((t / slot).floor() as usize).min(self.phases - 1);
        if phase != self.phase_of[approach] {
            return LightState::Red;
        }
        let within = t - phase as f64 * slot;
        if within < self.timing.green_s {
            LightState::Green
        } else if within < self.timing.green_s + self.timing.yellow_s {
            LightState::Yellow
        } else {
            LightState::Red
        }
    }
}

impl SignalPlan {
    /// Seconds until the approach next turns green (0 while green).
    pub fn time_until_green_s(&self, approach: usize, t_s: f64) -> f64 {
        let slot = self.timing.green_s + self.timing.yellow_s + self.timing.all_red_s;
        let cycle = self.cycle_s();
        let t = (t_s + self.timing.offset_s).rem_euclid(cycle);
        let start = self.phase_of[approach] as f64 * slot;
        let end_green = start + self.timing.green_s;
        if t >= start && t < end_green {
            0.0
        } else {
            (start - t).rem_euclid(cycle)
        }
    }
}

/// A stop sign on one approach.
#[derive(Debug, Clone)]
pub struct StopSign {
    /// The node.
    pub node: usize,
    /// The road of the approach.
    pub road: usize,
    /// Direction traffic arrives from (unit, pointing into the junction).
    pub inbound: [f64; 2],
}

/// A crosswalk: a band across a road where pedestrians cross.
#[derive(Debug, Clone)]
pub struct Crosswalk {
    /// The road crossed.
    pub road: usize,
    /// Centre of the crosswalk.
    pub centre: [f64; 2],
    /// Unit direction across the road.
    pub across: [f64; 2],
    /// Half-length across, kerb to kerb (m).
    pub half_length_m: f64,
    /// The signalised junction governing it, if any: pedestrians walk when the crossed road's
    /// approaches there are red.
    pub signal: Option<usize>,
}

/// The whole network.
#[derive(Debug, Clone)]
pub struct Network {
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Roads.
    pub roads: Vec<Road>,
    /// Lanes.
    pub lanes: Vec<Lane>,
    /// Signal plans.
    pub signals: Vec<SignalPlan>,
    /// Stop signs.
    pub stop_signs: Vec<StopSign>,
    /// Crosswalks.
    pub crosswalks: Vec<Crosswalk>,
    /// Lane width (m).
    pub lane_width_m: f64,
}

/// A sidewalk corner: the two sidewalk centre points and, for an outside corner, where the
/// sidewalks meet behind the junction.
pub type SidewalkCorner = ([f64; 2], [f64; 2], Option<[f64; 2]>);

/// The counter-clockwise angle from direction `a` to direction `b`, in 0..2π.
pub fn ccw_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    v2::cross(a, b)
        .atan2(v2::dot(a, b))
        .rem_euclid(std::f64::consts::TAU)
}

/// The sidewalk corner between arm `a` (its left side) and the next arm counter-clockwise
/// `b` (its right side) at a node: the two sidewalk centre points at the junction's edge and,
/// for an outside corner (more than 180°), the point where the two sidewalks meet behind it.
pub fn sidewalk_corner(net: &Network, node: usize, i: usize) -> Option<SidewalkCorner> {
    let n = &net.nodes[node];
    if n.arms.len() < 2 {
        return None;
    }
    let (ra, ua) = n.arms[i];
    let (rb, ub) = n.arms[(i + 1) % n.arms.len()];
    let (a, b) = (&net.roads[ra], &net.roads[rb]);
    if a.spec.sidewalk_m <= 0.0 || b.spec.sidewalk_m <= 0.0 {
        return None;
    }
    let la = [-ua[1], ua[0]];
    let pa = v2::add(
        v2::add(n.spec.at, v2::scale(ua, n.radius_m)),
        v2::scale(la, a.half_width_m + a.spec.sidewalk_m / 2.0),
    );
    let pb = v2::add(
        v2::add(n.spec.at, v2::scale(ub, n.radius_m)),
        v2::scale(v2::right(ub), b.half_width_m + b.spec.sidewalk_m / 2.0),
    );
    if ccw_angle(ua, ub) <= std::f64::consts::PI {
        return Some((pa, pb, None));
    }
    let denom = v2::cross(ua, ub);
    let outer = if denom.abs() < 1e-6 {
        None
    } else {
        let t = v2::cross(v2::sub(pb, pa), ub) / denom;
        Some(v2::add(pa, v2::scale(ua, t)))
    };
    Some((pa, pb, outer))
}

/// Offset of a lane's centre to the right of the road centre line (m).
pub fn lane_offset_m(road: &Road, lane_width_m: f64, kind: LaneKind, index: u32) -> f64 {
    let k = f64::from(road.spec.lanes_per_direction);
    match kind {
        LaneKind::Bike => k * lane_width_m + BIKE_LANE_M / 2.0,
        _ => (k - f64::from(index) - 0.5) * lane_width_m,
    }
}

/// Offset of the parking strip's centre to the right of the centre line (m).
pub fn parking_offset_m(road: &Road, lane_width_m: f64) -> f64 {
    let bike = if road.spec.bike_lane {
        BIKE_LANE_M
    } else {
        0.0
    };
    f64::from(road.spec.lanes_per_direction) * lane_width_m + bike + PARKING_M / 2.0
}

fn sample_line(a: [f64; 2], b: [f64; 2], spacing: f64) -> Vec<[f64; 2]> {
    let n = (v2::dist(a, b) / spacing).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| v2::add(a, v2::scale(v2::sub(b, a), i as f64 / n as f64)))
        .collect()
}

/// Smallest junction clearance (m) where roads meet.
pub const MIN_JUNCTION_RADIUS_M: f64 = 10.0;
/// Turnaround loop at a dead end: distance of its centre beyond the road's end (m).
pub const TURNAROUND_REACH_M: f64 = 11.0;
/// Turnaround loop radius (m): the sedan turns on 4.5 m at its centre of mass.
pub const TURNAROUND_RADIUS_M: f64 = 7.0;

/// The path of a dead end's turnaround ("lollipop"): from the arriving lane's end `a`, swerve
/// out to a loop of [`TURNAROUND_RADIUS_M`] centred [`TURNAROUND_REACH_M`] beyond the road's
/// end on its centre line, go round it, and swerve back to the leaving lane's start `b`.
pub fn turnaround(a: [f64; 2], b: [f64; 2], dir: [f64; 2]) -> Vec<[f64; 2]> {
    let centre_line = v2::scale(v2::add(a, b), 0.5);
    let left = [-dir[1], dir[0]];
    let r = TURNAROUND_RADIUS_M;
    let c = v2::add(centre_line, v2::scale(dir, TURNAROUND_REACH_M));
    let bottom = v2::sub(c, v2::scale(left, r));
    let top = v2::add(c, v2::scale(left, r));
    let k = TURNAROUND_REACH_M / 2.5;
    let mut pts = bezier(
        a,
        v2::add(a, v2::scale(dir, k)),
        v2::sub(bottom, v2::scale(dir, k)),
        bottom,
        12,
    );
    for i in 1..24 {
        let t = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(i) / 24.0;
        pts.push(v2::add(
            c,
            v2::add(v2::scale(dir, r * t.cos()), v2::scale(left, r * t.sin())),
        ));
    }
    pts.extend(bezier(
        top,
        v2::sub(top, v2::scale(dir, k)),
        v2::add(b, v2::scale(dir, k)),
        b,
        12,
    ));
    pts
}

fn bezier(p0: [f64; 2], p1: [f64; 2], p2: [f64; 2], p3: [f64; 2], n: usize) -> Vec<[f64; 2]> {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let u = 1.0 - t;
            let w = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            [
                w[0] * p0[0] + w[1] * p1[0] + w[2] * p2[0] + w[3] * p3[0],
                w[0] * p0[1] + w[1] * p1[1] + w[2] * p2[1] + w[3] * p3[1],
            ]
        })
        .collect()
}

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

    fn index_crosswalks(&mut self) {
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

    fn build_control(&mut self) {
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
                Control::None => {}
            }
        }
    }

    fn end_control(&self, node: usize, road: usize) -> EndControl {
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

    fn build_road_lanes(&mut self) {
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
    fn lanes_at(&self, node: usize) -> (BTreeMap<usize, Vec<usize>>, BTreeMap<usize, Vec<usize>>) {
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

    fn lane_dir(&self, lane: usize) -> [f64; 2] {
        let l = &self.lanes[lane];
        let road = &self.roads[l.road.unwrap_or(0)];
        if l.forward {
            road.dir
        } else {
            v2::scale(road.dir, -1.0)
        }
    }

    fn build_connectors(&mut self) {
        for ni in 0..self.nodes.len() {
            let (incoming, outgoing) = self.lanes_at(ni);
            let dead_end = self.nodes[ni].arms.len() == 1;
            let mut new: Vec<(usize, usize, Turn)> = Vec::new();
            for (in_road, in_lanes) in &incoming {
                for (out_road, out_lanes) in &outgoing {
                    if in_road == out_road && !dead_end {
                        continue;
                    }
                    let Some(&probe_in) = in_lanes.first() else {
                        continue;
                    };
                    let Some(&probe_out) = out_lanes.first() else {
                        continue;
                    };
                    let din = self.lane_dir(probe_in);
                    let dout = self.lane_dir(probe_out);
                    let angle = v2::cross(din, dout).atan2(v2::dot(din, dout));
                    let turn = if in_road == out_road {
                        Turn::UTurn
                    } else if angle.abs() < 35f64.to_radians() {
                        Turn::Straight
                    } else if angle.abs() > 150f64.to_radians() {
                        continue;
                    } else if angle > 0.0 {
                        Turn::Left
                    } else {
                        Turn::Right
                    };
                    let driving = |lanes: &Vec<usize>| -> Vec<usize> {
                        lanes
                            .iter()
                            .copied()
                            .filter(|l| self.lanes[*l].kind == LaneKind::Driving)
                            .collect()
                    };
                    let bikes = |lanes: &Vec<usize>| -> Vec<usize> {
                        lanes
                            .iter()
                            .copied()
                            .filter(|l| self.lanes[*l].kind == LaneKind::Bike)
                            .collect()
                    };
                    let (di, dout_l) = (driving(in_lanes), driving(out_lanes));
                    // A bend (two roads, no junction) or a dead end's turnaround: every lane
                    // continues, whatever the turn.
                    if self.nodes[ni].arms.len() <= 2 {
                        for (i, &l) in di.iter().enumerate() {
                            if let Some(&o) = dout_l.get(i.min(dout_l.len().saturating_sub(1))) {
                                new.push((l, o, turn));
                            }
                        }
                        if let (Some(&b), Some(&o)) = (
                            bikes(in_lanes).first(),
                            bikes(out_lanes).first().or(dout_l.first()),
                        ) {
                            new.push((b, o, turn));
                        }
                        continue;
                    }
                    match turn {
                        Turn::Straight => {
                            for (i, &l) in di.iter().enumerate() {
                                if let Some(&o) = dout_l.get(i.min(dout_l.len().saturating_sub(1)))
                                {
                                    new.push((l, o, turn));
                                }
                            }
                            let (bi, bo) = (bikes(in_lanes), bikes(out_lanes));
                            if let (Some(&b), Some(&o)) =
                                (bi.first(), bo.first().or(dout_l.first()))
                            {
                                new.push((b, o, turn));
                            } else if let (None, Some(&o), Some(&_)) =
                                (bi.first(), bo.first(), di.first())
                            {
                                // A road without a bike lane feeds the next road's bike lane from its kerb lane.
                                new.push((di[0], o, turn));
                            }
                        }
                        Turn::Right => {
                            if let (Some(&l), Some(&o)) = (di.first(), dout_l.first()) {
                                new.push((l, o, turn));
                            }
                            if let (Some(&b), Some(&o)) = (
                                bikes(in_lanes).first(),
                                bikes(out_lanes).first().or(dout_l.first()),
                            ) {
                                new.push((b, o, turn));
                            }
                        }
                        Turn::Left | Turn::UTurn => {
                            if let (Some(&l), Some(&o)) = (di.last(), dout_l.last()) {
                                new.push((l, o, turn));
                            }
                            if turn == Turn::UTurn
                                && let (Some(&b), Some(&o)) =
                                    (bikes(in_lanes).first(), bikes(out_lanes).first())
                            {
                                new.push((b, o, turn));
                            }
                        }
                    }
                }
            }
            new.sort_unstable();
            new.dedup();
            for (from, to, turn) in new {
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
                let pts = if turn == Turn::UTurn {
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
        }
    }

    fn build_conflicts(&mut self) {
        let connectors: Vec<usize> = self
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Connector)
            .map(|l| l.id)
            .collect();
        let mut conflicts: Vec<(usize, usize)> = Vec::new();
        for (i, &a) in connectors.iter().enumerate() {
            for &b in &connectors[i + 1..] {
                let (la, lb) = (&self.lanes[a], &self.lanes[b]);
                if la.node != lb.node {
                    continue;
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
                if merge || cross || close {
                    conflicts.push((a, b));
                }
            }
        }
        for (a, b) in conflicts {
            self.lanes[a].conflicts.push(b);
            self.lanes[b].conflicts.push(a);
        }
    }

    fn build_crosswalks(&mut self) {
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

    /// Total length of driving and bike lanes on roads (m), connectors excluded.
    pub fn lane_length_m(&self) -> f64 {
        self.lanes
            .iter()
            .filter(|l| l.kind != LaneKind::Connector)
            .map(|l| l.path.length_m())
            .sum()
    }

    /// The road lane nearest to `p` whose direction is within 60° of `heading_rad`, if one is
    /// within `max_distance_m`; bike lanes only when `bike` is set.
    pub fn nearest_lane(
        &self,
        p: [f64; 2],
        heading_rad: Option<f64>,
        max_distance_m: f64,
        bike: bool,
    ) -> Option<(usize, crate::control::path::Projection)> {
        let mut best: Option<(f64, usize, crate::control::path::Projection)> = None;
        for l in &self.lanes {
            let wanted = if bike {
                LaneKind::Bike
            } else {
                LaneKind::Driving
            };
            if l.kind != wanted {
                continue;
            }
            let Some(proj) = l.path.project(p) else {
                continue;
            };
            if let Some(h) = heading_rad {
                let d = (proj.heading_rad - h)
                    .sin()
                    .atan2((proj.heading_rad - h).cos());
                if d.abs() > 60f64.to_radians() {
                    continue;
                }
            }
            let dist = proj.lateral_m.abs();
            if dist <= max_distance_m && best.as_ref().is_none_or(|(bd, _, _)| dist < *bd) {
                best = Some((dist, l.id, proj));
            }
        }
        best.map(|(_, id, p)| (id, p))
    }
}

//! The road network of a town, derived from its file: road and junction geometry, the lane
//! graph (driving lanes, bike lanes, junction connectors with their turns and conflicts),
//! stop lines, signal approaches and stop signs, and the pedestrian crosswalks.
//!
//! | file | owns |
//! |---|---|
//! | this file | the network's types and its queries |
//! | `geometry` | 2-D vectors, lane offsets, sidewalk corners, turnaround and connector curves |
//! | `build` | roads, junction clearances, control, road lanes, crosswalks |
//! | `connectors` | the lanes through junctions (which turns, which lanes) and their conflicts |
//! | `roundabout` | a roundabout's size, turns and the paths round its island |

mod build;
mod connectors;
mod geometry;
pub mod roundabout;

pub(crate) use geometry::v2;
pub use geometry::{
    SidewalkCorner, ccw_angle, circle, lane_offset_m, parking_offset_m, sidewalk_corner, turnaround,
};

use serde::Serialize;

use super::resolve::{ResolvedNode, ResolvedRoad};
use super::spec::{Control, SignalTiming};
use crate::control::LanePath;

/// Bike lane width (m).
pub const BIKE_LANE_M: f64 = 1.8;
/// Parking strip width (m).
pub const PARKING_M: f64 = 2.4;
/// Crosswalk width along the road (m).
pub const CROSSWALK_M: f64 = 3.0;
/// Distance of the stop line before a controlled lane's end (m): behind the crosswalk.
pub const STOP_LINE_BACK_M: f64 = CROSSWALK_M + 1.0;
/// How far past a stop sign's line the front bumper may stand and still have made the stop the
/// sign asks for (m): the infraction monitor and the NPC drivers' reading of the ego agree.
pub const STOP_OVERRUN_M: f64 = 1.5;

/// Smallest junction clearance (m) where roads meet.
pub const MIN_JUNCTION_RADIUS_M: f64 = 10.0;
/// Turnaround loop at a dead end: distance of its centre beyond the road's end (m).
pub const TURNAROUND_REACH_M: f64 = 11.0;
/// Turnaround loop radius (m): the sedan turns on 4.5 m at its centre of mass.
pub const TURNAROUND_RADIUS_M: f64 = 7.0;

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

impl Network {
    /// Total length of driving and bike lanes on roads (m), connectors excluded.
    pub fn lane_length_m(&self) -> f64 {
        self.lanes
            .iter()
            .filter(|l| l.kind != LaneKind::Connector)
            .map(|l| l.path.length_m())
            .sum()
    }

    /// The straight connectors through the same signalised junction that cross `connector`
    /// (merging into the same exit does not count) and whose approach runs in another phase
    /// than its own: the paths of a car that runs its red across a car on `connector` driving
    /// on green. In lane-graph order.
    pub fn red_crossings(&self, connector: usize) -> Vec<usize> {
        let phase = |c: &Lane| {
            let incoming = c.predecessors.first()?;
            let l = &self.lanes[*incoming];
            match l.end_control {
                EndControl::Signal { signal, approach } if l.kind == LaneKind::Driving => self
                    .signals
                    .get(signal)
                    .and_then(|p| p.phase_of.get(approach))
                    .map(|&ph| (signal, ph, l.road)),
                _ => None,
            }
        };
        let Some(own) = self.lanes.get(connector) else {
            return vec![];
        };
        let Some((signal, own_phase, own_road)) = phase(own) else {
            return vec![];
        };
        own.conflicts
            .iter()
            .copied()
            .filter(|&c| {
                let lane = &self.lanes[c];
                lane.turn == Some(Turn::Straight)
                    && lane.successors != own.successors
                    && phase(lane).is_some_and(|(s, ph, road)| {
                        s == signal && ph != own_phase && road != own_road
                    })
            })
            .collect()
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

//! Driving agents. Two perception-driven base agents stand in for the paper's TransFuser
//! (`aggressive`) and InterFuser (`cautious`); they see the world only through what perception
//! makes of the camera frames (detections, a stop line painted across the lane), plus navigation
//! (the route and the junctions on it as road geometry; their control only under
//! [`MapPriors::JunctionControl`]) and the car's own sensors. The `expert` is privileged
//! (PDM-Lite-style): the label source and the sanity reference.

pub mod choice;
pub mod cross_traffic;
pub mod expert;
mod expert_forecast;
pub mod passing;
pub mod perceived;
pub mod python;
pub mod tracks;

use serde::{Deserialize, Serialize};

pub use choice::AgentChoice;

use crate::control::LanePath;
use crate::perception::{CameraView, Detection};
use crate::route::RoutePlan;
use crate::stage::town_world::WorldState;
use crate::town::network::{EndControl, Network, Turn};
use crate::vehicle::{Action, EgoState};

/// Which agent drives.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    clap::ValueEnum,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum AgentKind {
    /// TransFuser-like: higher cruise speed, late braking, the stuck rule.
    #[default]
    Aggressive,
    /// InterFuser-like: at most 5 m/s, a safety controller, holds at lights it believes red.
    Cautious,
    /// Privileged expert.
    Expert,
}

impl AgentKind {
    /// The name (`aggressive`, `cautious`, `expert`), as the command line and results spell it.
    pub fn key(self) -> &'static str {
        match self {
            Self::Aggressive => "aggressive",
            Self::Cautious => "cautious",
            Self::Expert => "expert",
        }
    }
}

/// What the map may tell the base agents and LLM-RCO about the junctions on the route beyond
/// their geometry (`--map-priors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum MapPriors {
    /// Nothing (the paper's setting): a junction's position, size and the route's turn through
    /// it are road geometry; whether a signal or a stop sign controls the approach must be seen.
    #[default]
    None,
    /// The control on the route's approach too (signal, stop sign, none), from the map: a
    /// labelled variant, not the paper's setting.
    JunctionControl,
}

impl MapPriors {
    /// The name.
    pub fn key(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::JunctionControl => "junction_control",
        }
    }
}

/// What the map says controls a junction's approach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum JunctionControl {
    /// Signals.
    Signal,
    /// A stop sign on the route's approach.
    Stop,
    /// Nothing on the route's approach.
    None,
}

/// A junction ahead on the route, from the map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JunctionAhead {
    /// Route distance where the junction begins (m).
    pub s_m: f64,
    /// Route distance of the stop line (m).
    pub stop_line_s_m: f64,
    /// The turn taken.
    pub turn: Turn,
    /// Control on the route's approach, from the map; none unless the map priors allow it.
    pub control: Option<JunctionControl>,
    /// Junction centre.
    pub centre: [f64; 2],
    /// Junction clearance radius (m).
    pub radius_m: f64,
    /// Whether it is a roundabout (road geometry, which the map always gives): traffic on its
    /// ring has the right of way over traffic entering.
    pub roundabout: bool,
}

/// A stretch of the route where a lane runs beside the route's lane in its direction (road
/// geometry): where a car standing in the route's lane can be passed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneBeside {
    /// Route distance where the stretch starts (m).
    pub from_s_m: f64,
    /// Route distance where it ends (m).
    pub to_s_m: f64,
    /// How far the lane beside is from the route's centre line (m, left positive).
    pub offset_m: f64,
}

/// Navigation: the route and the map around it.
#[derive(Debug, Clone)]
pub struct Navigation {
    /// The route's centre line.
    pub path: LanePath,
    /// The ego's distance along it (m).
    pub progress_m: f64,
    /// Speed limit here (m/s).
    pub speed_limit_mps: f64,
    /// Junctions ahead within 120 m.
    pub junctions: Vec<JunctionAhead>,
    /// Lanes beside the route's lane in its direction, on the route from 10 m behind the car to
    /// 150 m ahead.
    pub lanes_beside: Vec<LaneBeside>,
    /// Route distances of the crosswalks painted across the route's lanes (their near edges),
    /// from 10 m behind the car to 150 m ahead: road markings, which the map gives.
    pub crosswalks_s_m: Vec<f64>,
    /// The town's lane width (m): road geometry the map gives.
    pub lane_width_m: f64,
}

impl Navigation {
    /// Navigation for `plan` at `progress_m`, with what `priors` allow the map to tell.
    pub fn new(plan: &RoutePlan, net: &Network, progress_m: f64, priors: MapPriors) -> Self {
        let k = plan
            .piece_s_m
            .iter()
            .rposition(|&s| s <= progress_m)
            .unwrap_or(0);
        let speed_limit_mps = net.lanes[plan.pieces[k].lane].speed_limit_mps;
        let junctions = plan
            .junctions
            .iter()
            .filter(|j| j.s_m + 8.0 > progress_m && j.s_m < progress_m + 120.0)
            .map(|j| {
                let control = match net.lanes[j.incoming_lane].end_control {
                    EndControl::Signal { .. } => JunctionControl::Signal,
                    EndControl::Stop { .. } => JunctionControl::Stop,
                    EndControl::None => JunctionControl::None,
                };
                let node = &net.nodes[j.node];
                JunctionAhead {
                    s_m: j.s_m,
                    stop_line_s_m: j.s_m - crate::town::network::STOP_LINE_BACK_M,
                    turn: j.turn,
                    control: (priors == MapPriors::JunctionControl).then_some(control),
                    centre: node.spec.at,
                    radius_m: node.radius_m,
                    roundabout: net.is_roundabout(j.node),
                }
            })
            .collect();
        Self {
            path: plan.path.clone(),
            progress_m,
            speed_limit_mps,
            junctions,
            lanes_beside: lanes_beside(plan, net, progress_m - 10.0, progress_m + 150.0),
            crosswalks_s_m: crosswalks(plan, net, progress_m - 10.0, progress_m + 150.0),
            lane_width_m: net.lane_width_m,
        }
    }

    /// The offset of a lane beside the route's lane all the way from route distance `from_s_m`
    /// to `to_s_m` (the left one where there are both), if there is one.
    pub fn lane_beside(&self, from_s_m: f64, to_s_m: f64) -> Option<f64> {
        self.lanes_beside
            .iter()
            .filter(|b| b.from_s_m <= from_s_m && b.to_s_m >= to_s_m)
            .map(|b| b.offset_m)
            .max_by(f64::total_cmp)
    }
}

/// The route distances of the crosswalks over the route's lanes (near edges) between route
/// distances `from_s_m` and `to_s_m`.
fn crosswalks(plan: &RoutePlan, net: &Network, from_s_m: f64, to_s_m: f64) -> Vec<f64> {
    plan.pieces
        .iter()
        .zip(&plan.piece_s_m)
        .flat_map(|(piece, &start)| {
            net.lanes[piece.lane]
                .crosswalks
                .iter()
                .filter(|&&(_, s)| (piece.from_s_m..=piece.to_s_m).contains(&s))
                .map(move |&(_, s)| start + s - piece.from_s_m)
        })
        .filter(|s| (from_s_m..=to_s_m).contains(s))
        .collect()
}

/// The lanes beside the route's road lanes (same direction) between route distances `from_s_m`
/// and `to_s_m`, one entry per route piece and side.
fn lanes_beside(plan: &RoutePlan, net: &Network, from_s_m: f64, to_s_m: f64) -> Vec<LaneBeside> {
    let mut out = Vec::new();
    for (piece, &start) in plan.pieces.iter().zip(&plan.piece_s_m) {
        let end = start + (piece.to_s_m - piece.from_s_m);
        let lane = &net.lanes[piece.lane];
        if end < from_s_m || start > to_s_m || lane.kind != crate::town::network::LaneKind::Driving
        {
            continue;
        }
        let middle = plan.path.point_at(0.5 * (start + end));
        for side in [lane.left, lane.right].into_iter().flatten() {
            if let Some(foot) = net.lanes[side].path.project(middle) {
                out.push(LaneBeside {
                    from_s_m: start,
                    to_s_m: end,
                    offset_m: -foot.lateral_m,
                });
            }
        }
    }
    out
}

impl Navigation {
    /// The route's centre line ahead of the car at `ego`, every `spacing_m` from where the car
    /// is on it, `count` segments, in the car frame (x forward, y left).
    pub fn path_ahead_car(&self, ego: &EgoState, spacing_m: f64, count: u32) -> Vec<[f64; 2]> {
        let (s, c) = ego.yaw_rad.sin_cos();
        (0..=count)
            .map(|i| {
                let w = self
                    .path
                    .point_at(self.progress_m + spacing_m * f64::from(i));
                let (dx, dy) = (w[0] - ego.x_m, w[1] - ego.y_m);
                [c * dx + s * dy, -s * dx + c * dy]
            })
            .collect()
    }

    /// The car's lateral offset from the route's centre line (m, left positive), projected
    /// near its progress (so a route passing the same place twice is not confused).
    pub fn lateral_offset_m(&self, ego: &EgoState) -> Option<f64> {
        self.path
            .project_between(
                [ego.x_m, ego.y_m],
                self.progress_m - 5.0,
                self.progress_m + 5.0,
            )
            .map(|p| p.lateral_m)
    }

    /// The speed allowed by the route's curvature, looking `ahead_m` forward: lateral
    /// acceleration at most `lateral_mps2`, braking into a curve at `decel_mps2`.
    pub fn curve_speed_limit(&self, ahead_m: f64, lateral_mps2: f64, decel_mps2: f64) -> f64 {
        let mut limit = f64::INFINITY;
        let step = 2.0;
        let mut d = 0.0;
        while d < ahead_m {
            let s = self.progress_m + d;
            let (a, b, c) = (
                self.path.point_at(s - 3.0),
                self.path.point_at(s),
                self.path.point_at(s + 3.0),
            );
            // Curvature through three points: 4·area / (|ab|·|bc|·|ca|).
            let area2 = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
            let (ab, bc, ca) = (
                ((b[0] - a[0]).hypot(b[1] - a[1])),
                ((c[0] - b[0]).hypot(c[1] - b[1])),
                ((a[0] - c[0]).hypot(a[1] - c[1])),
            );
            let kappa = if ab * bc * ca > 1e-9 {
                2.0 * area2 / (ab * bc * ca)
            } else {
                0.0
            };
            if kappa > 1e-4 {
                let v_curve = (lateral_mps2 / kappa).sqrt();
                limit = limit.min((v_curve * v_curve + 2.0 * decel_mps2 * d).sqrt());
            }
            d += step;
        }
        limit
    }
}

/// What an agent is given each control tick.
#[derive(Debug)]
pub struct Observation<'a> {
    /// Simulation time (s).
    pub time_s: f64,
    /// Control period (s).
    pub dt_s: f64,
    /// The car's own sensors and pose (GPS/IMU).
    pub ego: EgoState,
    /// Detections of the latest frames (all three cameras).
    pub detections: &'a [Detection],
    /// The number of perception frames taken before the one `detections` come from: it
    /// changes when a new frame arrives.
    pub perception_frame: u64,
    /// The latest camera frames as the cameras show them (the deficit painted in); empty
    /// where no frame was rendered (the expert without `--out`).
    pub views: &'a [CameraView],
    /// A stop line seen painted across the lane ahead, in the latest front frame: its distance
    /// along the route from the car's centre (m).
    pub stop_line_m: Option<f64>,
    /// Navigation.
    pub navigation: &'a Navigation,
    /// Privileged state: the expert only.
    pub privileged: Option<&'a WorldState>,
}

impl<'a> Observation<'a> {
    /// The same observation with another navigation (a pass's, `passing`).
    pub fn with_navigation<'b>(&self, navigation: &'b Navigation) -> Observation<'b>
    where
        'a: 'b,
    {
        Observation {
            time_s: self.time_s,
            dt_s: self.dt_s,
            ego: self.ego,
            detections: self.detections,
            perception_frame: self.perception_frame,
            views: self.views,
            stop_line_m: self.stop_line_m,
            navigation,
            privileged: self.privileged,
        }
    }
}

/// An agent.
pub trait Agent {
    /// The agent's name.
    fn name(&self) -> &'static str;
    /// The action for this tick.
    fn act(&mut self, obs: &Observation<'_>) -> Action;
    /// A one-line account of the last decision, for traces.
    fn last_reason(&self) -> &str {
        ""
    }
    /// The route's global plan as the leaderboard gives it (navigation, not the map's
    /// signals), told once before the first tick; agents that plan from [`Navigation`]
    /// ignore it.
    fn set_global_plan(&mut self, _plan: &[python::plan::PlanPoint]) {}
    /// Why the agent can no longer drive (a user's agent that raised or died); the episode
    /// then ends as `Failed - Agent crashed`.
    fn failure(&self) -> Option<&str> {
        None
    }
}

/// Builds an agent.
pub fn build(kind: AgentKind, sedan: &crate::vehicle::SedanParams) -> Box<dyn Agent> {
    match kind {
        AgentKind::Aggressive => Box::new(perceived::PerceivedAgent::new(
            perceived::Style::Aggressive,
            sedan,
        )),
        AgentKind::Cautious => Box::new(perceived::PerceivedAgent::new(
            perceived::Style::Cautious,
            sedan,
        )),
        AgentKind::Expert => Box::new(expert::Expert::new(sedan)),
    }
}

/// The brake pedal that stops from `speed_mps` within `gap_m` (deceleration needed over what
/// full braking gives on dry asphalt, with 25 % in hand); 0 when no braking is needed.
pub fn brake_to_stop(speed_mps: f64, gap_m: f64) -> f64 {
    if speed_mps <= 0.05 {
        return 0.0;
    }
    let needed = speed_mps * speed_mps / (2.0 * gap_m.max(0.1));
    (1.25 * needed / 8.8).clamp(0.0, 1.0)
}

/// Target speed to stop `gap_m` ahead with deceleration `decel_mps2`, beyond `margin_m`.
pub fn stopping_speed(gap_m: f64, margin_m: f64, decel_mps2: f64) -> f64 {
    (2.0 * decel_mps2 * (gap_m - margin_m).max(0.0)).sqrt()
}

/// Where a point in the car frame lies on the route: (route distance, lateral offset).
pub fn on_route(nav: &Navigation, ego: &EgoState, car_xy: [f64; 2]) -> Option<(f64, f64)> {
    let (s, c) = ego.yaw_rad.sin_cos();
    let world = [
        ego.x_m + c * car_xy[0] - s * car_xy[1],
        ego.y_m + s * car_xy[0] + c * car_xy[1],
    ];
    nav.path
        .project_between(world, nav.progress_m - 5.0, nav.progress_m + 80.0)
        .map(|p| (p.s_m, p.lateral_m))
}

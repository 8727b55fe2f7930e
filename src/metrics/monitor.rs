//! Watches an episode from privileged state and MuJoCo's contacts and records infractions the
//! way CARLA's Leaderboard 1.0 criteria do: collisions (the same actor within 5 s counts once),
//! red lights (scenario_runner's `RunningRedLightTest`, every tick: the short segment at the
//! car's rear — from 0.8 half-lengths behind its centre to 1 m behind the rear bumper — crosses
//! the stop line, 0.8 lane widths across a lane of an approach whose light is red now, with
//! the car heading the lane's way and within 15 m of the approach's stop line; the same light
//! not twice in a row), stop signs (passing into
//! the junction without having stood below 0.1 m/s near the line), outside route lanes (share of
//! the distance driven on other lanes or off the road), route deviation (> 30 m off the route),
//! agent blocked (below 0.1 m/s for 180 s) and route timeout (int(0.8 s/m × length + 5 s), when
//! the run asks for it: [`RouteTimeout`]).

use std::collections::BTreeMap;

use mujoco_rs::prelude::*;

use super::leaderboard_text::carla_type_id;
use super::scoring::{Infraction, InfractionKind, OtherParty};
use crate::kinds::ObjectClass;
use crate::stage::town_world::TownWorld;
use crate::town::network::{EndControl, LaneKind, LightState, STOP_LINE_BACK_M, STOP_OVERRUN_M};
use crate::vehicle::{FRONT_BUMPER_M, REAR_BUMPER_M};

/// What ends a route on game time (`--route-timeout`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum RouteTimeout {
    /// None: the paper's unlimited game time (agent-blocked and route deviation still end the
    /// route; a backstop of ten leaderboard timeouts keeps an episode finite).
    #[default]
    None,
    /// The leaderboard's int(0.8 s/m × length + 5 s).
    Leaderboard,
}

impl RouteTimeout {
    /// The name.
    pub fn key(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Leaderboard => "leaderboard",
        }
    }

    /// The game-time limit (s) for a route of `length_m`.
    pub fn limit_s(self, length_m: f64) -> f64 {
        let leaderboard = (0.8 * length_m + 5.0).floor();
        match self {
            Self::Leaderboard => leaderboard,
            Self::None => 10.0 * leaderboard,
        }
    }
}

/// The stop line of one signal approach: a segment 0.8 lane widths across each of its lanes at
/// the lane's stop position, with the lane's direction; the centre of them all.
#[derive(Debug, Clone)]
struct RedLine {
    signal: usize,
    approach: usize,
    centre: [f64; 2],
    lanes: Vec<([f64; 2], [f64; 2], [f64; 2])>,
}

impl RedLine {
    /// The stop lines of every signal approach the route passes.
    fn of_route(world: &TownWorld) -> Vec<Self> {
        let net = &world.town.network;
        let mut out: Vec<Self> = Vec::new();
        for j in &world.route.plan.junctions {
            let EndControl::Signal { signal, approach } = net.lanes[j.incoming_lane].end_control
            else {
                continue;
            };
            if out
                .iter()
                .any(|l| l.signal == signal && l.approach == approach)
            {
                continue;
            }
            let half = 0.4 * net.lane_width_m;
            let lanes: Vec<([f64; 2], [f64; 2], [f64; 2])> = net
                .lanes
                .iter()
                .filter(|l| l.kind == LaneKind::Driving)
                .filter(|l| l.end_control == EndControl::Signal { signal, approach })
                .filter_map(|l| {
                    let s = l.stop_line_s_m?;
                    let p = l.path.point_at(s);
                    let q = l.path.point_at(s + 0.5);
                    let n = (q[0] - p[0]).hypot(q[1] - p[1]).max(1e-9);
                    let d = [(q[0] - p[0]) / n, (q[1] - p[1]) / n];
                    let across = [-d[1] * half, d[0] * half];
                    Some((
                        [p[0] + across[0], p[1] + across[1]],
                        [p[0] - across[0], p[1] - across[1]],
                        d,
                    ))
                })
                .collect();
            if lanes.is_empty() {
                continue;
            }
            let n = lanes.len() as f64;
            let centre = [
                lanes.iter().map(|l| (l.0[0] + l.1[0]) / 2.0).sum::<f64>() / n,
                lanes.iter().map(|l| (l.0[1] + l.1[1]) / 2.0).sum::<f64>() / n,
            ];
            out.push(Self {
                signal,
                approach,
                centre,
                lanes,
            });
        }
        out
    }
}

/// Whether segments ab and cd meet (touching counts).
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| {
        (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])
    };
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    (d1 * d2 <= 0.0) && (d3 * d4 <= 0.0) && !(d1 == 0.0 && d2 == 0.0 && d3 == 0.0 && d4 == 0.0)
}

/// Why an episode ended (`end_reason` in `rco run --json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Reached the end.
    Completed,
    /// More than 30 m off the route.
    RouteDeviation,
    /// Stood still for 180 s.
    Blocked,
    /// Out of game time.
    Timeout,
    /// Out of wall-clock time (system-time limit).
    SystemTimeout,
    /// The physics failed.
    SimulationError,
    /// Stopped from outside (SIGINT or SIGTERM) after a control tick.
    Interrupted,
    /// The agent failed (a user's Python agent raised, died or stopped answering).
    AgentCrashed,
}

impl EndReason {
    /// The leaderboard's status string, from its own vocabulary: the system-time limit is a
    /// route timeout that counts inference (`Failed - Agent timed out`, as the game-time one);
    /// an interrupted episode is `Failed - Simulation crashed`, the leaderboard's status for a
    /// run stopped by something other than the agent — tools that drop runs to redo
    /// (TransFuser's result parser) drop it, and no `Agent` in it makes it an agent error.
    pub fn status(self) -> &'static str {
        match self {
            Self::Completed => "Completed",
            Self::RouteDeviation => "Failed - Agent deviated from the route",
            Self::Blocked => "Failed - Agent got blocked",
            Self::Timeout | Self::SystemTimeout => "Failed - Agent timed out",
            Self::SimulationError | Self::Interrupted => "Failed - Simulation crashed",
            Self::AgentCrashed => "Failed - Agent crashed",
        }
    }

    /// Whether the route ran out of time (the leaderboard then writes `Route timeout.`).
    pub fn timed_out(self) -> bool {
        matches!(self, Self::Timeout | Self::SystemTimeout)
    }
}

/// The monitor.
#[derive(Debug, Clone)]
pub struct InfractionMonitor {
    /// Infractions so far.
    pub infractions: Vec<Infraction>,
    last_hit: BTreeMap<String, f64>,
    red_lines: Vec<RedLine>,
    last_red: Option<(usize, usize)>,
    stops: BTreeMap<usize, bool>,
    stopped_since_s: Option<f64>,
    last_pos: Option<[f64; 2]>,
    driven_m: f64,
    outside_m: f64,
    timeout_s: f64,
    ego_body: usize,
    /// Closest distance (m) between the ego and each pedestrian or bicycle seen, for tests.
    pub closest_vru_m: f64,
    /// How many infractions [`InfractionMonitor::new_infractions`] has handed out.
    reported: usize,
}

impl InfractionMonitor {
    /// A monitor for `world`'s route, with `timeout` ending it on game time.
    pub fn new(world: &TownWorld, timeout: RouteTimeout) -> Self {
        let length = world.route.plan.length_m();
        Self {
            infractions: vec![],
            last_hit: BTreeMap::new(),
            red_lines: RedLine::of_route(world),
            last_red: None,
            stops: BTreeMap::new(),
            stopped_since_s: None,
            last_pos: None,
            driven_m: 0.0,
            outside_m: 0.0,
            timeout_s: timeout.limit_s(length),
            ego_body: world.sim.ego().body,
            closest_vru_m: f64::INFINITY,
            reported: 0,
        }
    }

    /// The infractions found since the last call, as they happened.
    pub fn new_infractions(&mut self) -> &[Infraction] {
        let from = self.reported.min(self.infractions.len());
        self.reported = self.infractions.len();
        &self.infractions[from..]
    }

    /// The game-time limit (s).
    pub fn timeout_s(&self) -> f64 {
        self.timeout_s
    }

    /// Percentage of the distance driven outside the route's lanes.
    pub fn outside_pct(&self) -> f64 {
        if self.driven_m <= 0.0 {
            0.0
        } else {
            100.0 * self.outside_m / self.driven_m
        }
    }

    fn class_of(model: &MjModel, geom: usize) -> (String, ObjectClass) {
        let body = model.geom_bodyid()[geom] as usize;
        let name = if body != 0 {
            model
                .id_to_name(MjtObjBase::mjOBJ_BODY, body)
                .unwrap_or("body")
                .to_owned()
        } else {
            model
                .id_to_name(MjtObjBase::mjOBJ_GEOM, geom)
                .unwrap_or("geom")
                .to_owned()
        };
        let class = ObjectClass::from_name(&name);
        (name, class)
    }

    /// Checks MuJoCo's contacts after every physics step for collisions.
    pub fn check_contacts(&mut self, world: &TownWorld) {
        let t = world.sim.time_s();
        let ego = world.sim.ego_state();
        let pos = [ego.x_m, ego.y_m];
        let model = world.sim.model();
        for c in world.sim.data().contact() {
            if c.dist > 0.0 {
                continue;
            }
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let b1 = model.geom_bodyid()[g1] as usize;
            let b2 = model.geom_bodyid()[g2] as usize;
            let other = if b1 == self.ego_body && b2 != self.ego_body {
                g2
            } else if b2 == self.ego_body && b1 != self.ego_body {
                g1
            } else {
                continue;
            };
            let (name, class) = Self::class_of(model, other);
            let kind = match class {
                ObjectClass::Pedestrian => InfractionKind::CollisionsPedestrian,
                ObjectClass::Vehicle | ObjectClass::Bicycle => InfractionKind::CollisionsVehicle,
                ObjectClass::Ground
                | ObjectClass::Road
                | ObjectClass::RoadMarking
                | ObjectClass::Sidewalk
                | ObjectClass::Sky
                | ObjectClass::Ego => continue,
                _ => InfractionKind::CollisionsLayout,
            };
            if self.last_hit.get(&name).is_some_and(|&last| t - last < 5.0) {
                self.last_hit.insert(name, t);
                continue;
            }
            self.last_hit.insert(name.clone(), t);
            let body = model.geom_bodyid()[other] as usize;
            self.infractions.push(Infraction {
                actor: Some(name),
                location_m: self.ego_location(world),
                other: Some(OtherParty {
                    type_id: carla_type_id(class),
                    id: if body != 0 { body } else { other },
                }),
                ..Infraction::at(kind, t, pos)
            });
        }
    }

    /// Checks the rest (at the control rate). Returns the reason when the route ends.
    pub fn update(&mut self, world: &TownWorld) -> Option<EndReason> {
        let t = world.sim.time_s();
        let ego = world.sim.ego_state();
        let pos = [ego.x_m, ego.y_m];
        // Closest pedestrian or bicycle (a near miss measure).
        for a in world.traffic.snapshot() {
            if matches!(a.class, ObjectClass::Pedestrian | ObjectClass::Bicycle) {
                let d = ((a.position_m[0] - pos[0]).powi(2) + (a.position_m[1] - pos[1]).powi(2))
                    .sqrt();
                // Surface to surface, roughly: the sedan is a 4.6 x 1.85 box.
                let (s, co) = ego.yaw_rad.sin_cos();
                let (dx, dy) = (a.position_m[0] - pos[0], a.position_m[1] - pos[1]);
                let lon = (co * dx + s * dy).abs() - 2.3;
                let lat = (-s * dx + co * dy).abs() - 0.93;
                let gap = lon.max(0.0).hypot(lat.max(0.0)) - a.size_m[1] / 2.0;
                let _ = d;
                self.closest_vru_m = self.closest_vru_m.min(gap.max(0.0));
            }
        }
        let net = &world.town.network;
        let progress = world.route_progress_m();
        let front = progress + FRONT_BUMPER_M;
        self.check_red_lights(world, &ego);
        // Stop signs at the route's junctions.
        for (k, j) in world.route.plan.junctions.iter().enumerate() {
            let line = j.s_m - STOP_LINE_BACK_M;
            match net.lanes[j.incoming_lane].end_control {
                EndControl::Stop { sign } => {
                    let entry = self.stops.entry(k).or_insert(false);
                    if front >= line - 8.0
                        && front <= line + STOP_OVERRUN_M
                        && ego.speed_mps.abs() < 0.1
                    {
                        *entry = true;
                    }
                    if front >= j.s_m && front < j.s_m + 1.0 && !*entry {
                        *entry = true;
                        let name = format!("stop_sign_{sign}");
                        let i = self.at_body(
                            world,
                            InfractionKind::StopInfraction,
                            name,
                            ObjectClass::StopSign,
                        );
                        self.infractions.push(i);
                    }
                }
                EndControl::Signal { .. } | EndControl::None => {}
            }
        }
        // Outside the route's lanes: on a lane of another direction or road, or off the lanes.
        if let Some(last) = self.last_pos {
            let step = ((pos[0] - last[0]).powi(2) + (pos[1] - last[1]).powi(2)).sqrt();
            self.driven_m += step;
            let route_roads: Vec<(Option<usize>, bool)> = world
                .route
                .plan
                .pieces
                .iter()
                .map(|p| (net.lanes[p.lane].road, net.lanes[p.lane].forward))
                .collect();
            let inside = match net.nearest_lane(pos, None, 2.2, false) {
                Some((l, _)) => {
                    let lane = &net.lanes[l];
                    route_roads.contains(&(lane.road, lane.forward))
                }
                None => {
                    // In a junction (connectors) or on the route's own centre line.
                    world
                        .route
                        .plan
                        .path
                        .project_between(pos, progress - 10.0, progress + 20.0)
                        .is_some_and(|p| p.lateral_m.abs() < 2.5)
                        || world.route.plan.pieces.iter().any(|piece| {
                            let l = &net.lanes[piece.lane];
                            l.kind == LaneKind::Connector
                                && l.path.project(pos).is_some_and(|p| p.lateral_m.abs() < 2.0)
                        })
                }
            };
            if !inside {
                self.outside_m += step;
            }
        }
        self.last_pos = Some(pos);
        // Route-ending criteria.
        if let Some(p) =
            world
                .route
                .plan
                .path
                .project_between(pos, progress - 30.0, progress + 60.0)
            && p.lateral_m.abs() > 30.0
        {
            self.infractions.push(Infraction {
                location_m: self.ego_location(world),
                ..Infraction::at(InfractionKind::RouteDev, t, pos)
            });
            return Some(EndReason::RouteDeviation);
        }
        if ego.speed_mps.abs() < 0.1 {
            let since = *self.stopped_since_s.get_or_insert(t);
            if t - since >= 180.0 {
                self.infractions.push(Infraction {
                    location_m: self.ego_location(world),
                    ..Infraction::at(InfractionKind::VehicleBlocked, t, pos)
                });
                return Some(EndReason::Blocked);
            }
        } else {
            self.stopped_since_s = None;
        }
        if t >= self.timeout_s {
            self.infractions.push(Infraction {
                location_m: self.ego_location(world),
                ..Infraction::at(InfractionKind::RouteTimeout, t, pos)
            });
            return Some(EndReason::Timeout);
        }
        let length = world.route.plan.length_m();
        if progress >= length - 1.0
            || (progress > 0.99 * length && (length - progress) < 10.0 && ego.speed_mps < 0.5)
        {
            return Some(EndReason::Completed);
        }
        None
    }

    /// Red lights, as scenario_runner's `RunningRedLightTest` judges them (see the module doc).
    fn check_red_lights(&mut self, world: &TownWorld, ego: &crate::vehicle::EgoState) {
        let (s, c) = ego.yaw_rad.sin_cos();
        let dir = [c, s];
        let pos = [ego.x_m, ego.y_m];
        // The bounding box's centre, half length and the segment at the rear.
        let half = (FRONT_BUMPER_M + REAR_BUMPER_M) / 2.0;
        let centre = ego.box_centre();
        let tail_close = [
            centre[0] - dir[0] * 0.8 * half,
            centre[1] - dir[1] * 0.8 * half,
        ];
        let tail_far = [
            centre[0] - dir[0] * (half + 1.0),
            centre[1] - dir[1] * (half + 1.0),
        ];
        let states = world.traffic.light_states();
        for line in &self.red_lines {
            let id = (line.signal, line.approach);
            if self.last_red == Some(id)
                || (line.centre[0] - pos[0]).hypot(line.centre[1] - pos[1]) > 15.0
                || states[line.signal][line.approach] != LightState::Red
            {
                continue;
            }
            let crossed = line.lanes.iter().any(|(a, b, lane_dir)| {
                dir[0] * lane_dir[0] + dir[1] * lane_dir[1] > 0.0
                    && segments_meet(tail_close, tail_far, *a, *b)
            });
            if crossed {
                self.last_red = Some(id);
                let name = format!("traffic_light_{}_{}", line.signal, line.approach);
                let infraction = self.at_body(
                    world,
                    InfractionKind::RedLight,
                    name,
                    ObjectClass::TrafficLight,
                );
                self.infractions.push(infraction);
            }
        }
    }

    /// The final infraction list, with outside-route-lanes added when it happened.
    pub fn finish(&self, t_s: f64, position_m: [f64; 2]) -> Vec<Infraction> {
        let mut out = self.infractions.clone();
        let pct = self.outside_pct();
        if pct > 0.0 {
            out.push(Infraction {
                value: pct,
                distance_m: self.outside_m,
                ..Infraction::at(InfractionKind::OutsideRouteLanes, t_s, position_m)
            });
        }
        out
    }

    /// Where the ego is (world x, y, z of its body).
    fn ego_location(&self, world: &TownWorld) -> [f64; 3] {
        world.sim.data().xpos()[self.ego_body]
    }

    /// An infraction at the body `name` (a light, a sign): the leaderboard places it there and
    /// names the body; the ego's own position stays in `position_m`.
    fn at_body(
        &self,
        world: &TownWorld,
        kind: InfractionKind,
        name: String,
        class: ObjectClass,
    ) -> Infraction {
        let ego = world.sim.ego_state();
        let body = world.sim.model().name_to_id(MjtObjBase::mjOBJ_BODY, &name);
        let (location_m, other) = match body {
            Some(b) => (
                world.sim.data().xpos()[b],
                Some(OtherParty {
                    type_id: carla_type_id(class),
                    id: b,
                }),
            ),
            None => (self.ego_location(world), None),
        };
        Infraction {
            actor: Some(name),
            location_m,
            other,
            ..Infraction::at(kind, world.sim.time_s(), [ego.x_m, ego.y_m])
        }
    }
}

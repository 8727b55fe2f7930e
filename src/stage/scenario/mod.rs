//! Scripted scenarios along a route, in the spirit of CARLA's: each one waits for the ego to
//! reach its trigger on the route, then sets its actors in motion (or turns a signal). The
//! actors come from the reserve at the end of the world's actor pool. One file per kind:
//!
//! | file | kind |
//! |---|---|
//! | `object_crossing` | `dynamic_object_crossing`: a pedestrian steps out from behind a van |
//! | `cyclist_crossing` | `cyclist_crossing`: a cyclist crosses the junction ahead |
//! | `red_light` | `red_light`: the ego's signal turns red on approach |
//! | `stop_cross_traffic` | `stop_cross_traffic`: cross traffic arrives at an all-way stop |
//! | `slow_lead_vehicle` | `slow_lead_vehicle`: a slow vehicle drives the route ahead |
//! | `red_light_runner` | `red_light_runner`: a car runs its red across the ego's green |
//! | `pedestrian_at_turn` | `pedestrian_at_turn`: a pedestrian crosses the road the ego turns into |
//! | `parking_cut_in` | `parking_cut_in`: a parked car pulls out into the ego's lane |
//! | `hard_braking_lead` | `hard_braking_lead`: a car ahead brakes hard, stands, drives on |
//! | `static_obstacle` | `static_obstacle`: a broken-down car stands in the ego's lane |
//!
//! A scenario is pending until its trigger fires; kinds with a second act (the hard-braking
//! lead) stay running until it is done.

mod cyclist_crossing;
mod hard_braking_lead;
mod object_crossing;
mod parking_cut_in;
mod pedestrian_at_turn;
mod red_light;
mod red_light_runner;
mod slow_lead_vehicle;
mod static_obstacle;
mod stop_cross_traffic;

use serde::Serialize;

use crate::kinds::ObjectClass;
use crate::route::{Route, ScenarioKind};
use crate::town::{ActorPool, Town};
use crate::traffic::Traffic;

/// What a scenario did, for logs and recordings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioEvent {
    /// Simulation time (s).
    pub time_s: f64,
    /// Scenario kind.
    pub kind: ScenarioKind,
    /// What happened.
    pub what: String,
    /// The actors it set in motion, by body name.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub actors: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Waiting for its trigger.
    Pending,
    /// Triggered; a second act is still to come.
    Running,
    /// Done.
    Triggered,
}

/// What a trigger did: its account, and the actors it set in motion.
struct Fired {
    what: String,
    actors: Vec<usize>,
}

impl Fired {
    fn new(what: String, actors: &[usize]) -> Self {
        Self {
            what,
            actors: actors.to_vec(),
        }
    }
}

/// One scenario of the route and the actors reserved for it.
#[derive(Debug, Clone)]
struct Item {
    kind: ScenarioKind,
    at_m: f64,
    phase: Phase,
    vehicles: Vec<usize>,
    pedestrians: Vec<usize>,
    bicycles: Vec<usize>,
}

/// Runs a route's scenarios.
#[derive(Debug, Clone)]
pub struct ScenarioRunner {
    items: Vec<Item>,
    /// Everything that happened.
    pub events: Vec<ScenarioEvent>,
}

/// The reserve of actors a route's scenarios need.
pub fn reserve_for(route: &Route) -> ActorPool {
    let mut pool = ActorPool::default();
    for s in &route.spec.scenarios {
        match s.kind {
            ScenarioKind::DynamicObjectCrossing => {
                pool.vehicles += 1;
                pool.pedestrians += 1;
            }
            ScenarioKind::CyclistCrossing => pool.bicycles += 1,
            ScenarioKind::StopCrossTraffic => pool.vehicles += 2,
            ScenarioKind::SlowLeadVehicle
            | ScenarioKind::RedLightRunner
            | ScenarioKind::ParkingCutIn
            | ScenarioKind::HardBrakingLead
            | ScenarioKind::StaticObstacle => pool.vehicles += 1,
            ScenarioKind::PedestrianAtTurn => pool.pedestrians += 1,
            ScenarioKind::RedLight => {}
        }
    }
    pool
}

/// What a trigger sees of the episode at a physics step.
struct Moment<'a> {
    route: &'a Route,
    town: &'a Town,
    progress_m: f64,
    ego_speed_mps: f64,
    t_s: f64,
}

/// Lateral offsets (m, right of the ego's lane centre) at route distance `s`: the kerb on the
/// right, the far kerb on the left, the sidewalk width, and where a van stands clear of the
/// driving lanes (in the parking strip where there is one, else up on the sidewalk).
fn kerb_offset(route: &Route, town: &Town, s_m: f64) -> (f64, f64, f64, f64) {
    let (_, lane, _) = piece_at(route, s_m);
    let lane = &town.network.lanes[lane];
    let Some(r) = lane.road else {
        return (5.0, 5.0, 3.0, 6.2);
    };
    let road = &town.network.roads[r];
    let own =
        crate::town::network::lane_offset_m(road, town.network.lane_width_m, lane.kind, lane.index);
    let kerb = road.half_width_m - own;
    let van = if road.spec.parking {
        kerb - 1.2
    } else {
        kerb + 1.2
    };
    (
        kerb,
        road.half_width_m + own,
        road.spec.sidewalk_m.max(1.5),
        van,
    )
}

impl ScenarioRunner {
    /// Takes the reserve actors for each scenario of `route` and sets up what starts at once.
    pub fn new(route: &Route, town: &Town, traffic: &mut Traffic) -> Self {
        let need = reserve_for(route);
        let mut vehicles = traffic.reserved(ObjectClass::Vehicle, need.vehicles);
        let mut pedestrians = traffic.reserved(ObjectClass::Pedestrian, need.pedestrians);
        let mut bicycles = traffic.reserved(ObjectClass::Bicycle, need.bicycles);
        let take =
            |v: &mut Vec<usize>, n: usize| -> Vec<usize> { v.drain(..n.min(v.len())).collect() };
        let mut runner = Self {
            items: vec![],
            events: vec![],
        };
        for s in &route.spec.scenarios {
            let (nv, np, nb) = match s.kind {
                ScenarioKind::DynamicObjectCrossing => (1, 1, 0),
                ScenarioKind::CyclistCrossing => (0, 0, 1),
                ScenarioKind::StopCrossTraffic => (2, 0, 0),
                ScenarioKind::SlowLeadVehicle
                | ScenarioKind::RedLightRunner
                | ScenarioKind::ParkingCutIn
                | ScenarioKind::HardBrakingLead
                | ScenarioKind::StaticObstacle => (1, 0, 0),
                ScenarioKind::PedestrianAtTurn => (0, 1, 0),
                ScenarioKind::RedLight => (0, 0, 0),
            };
            runner.items.push(Item {
                kind: s.kind,
                at_m: s.at_m,
                phase: Phase::Pending,
                vehicles: take(&mut vehicles, nv),
                pedestrians: take(&mut pedestrians, np),
                bicycles: take(&mut bicycles, nb),
            });
        }
        // Set pieces that stand from the start: occluders, parked cars, slow leads, obstacles.
        for item in &mut runner.items {
            match item.kind {
                ScenarioKind::DynamicObjectCrossing => {
                    object_crossing::setup(item, route, town, traffic);
                }
                ScenarioKind::ParkingCutIn => parking_cut_in::setup(item, route, town, traffic),
                ScenarioKind::StaticObstacle => static_obstacle::setup(item, route, traffic),
                ScenarioKind::SlowLeadVehicle => {
                    if let Some(fired) = slow_lead_vehicle::setup(item, route, town, traffic) {
                        item.phase = Phase::Triggered;
                        runner.events.push(event(traffic, 0.0, item.kind, fired));
                    }
                }
                _ => {}
            }
        }
        runner
    }

    /// Checks every pending scenario against the ego's route progress and speed.
    pub fn update(
        &mut self,
        route: &Route,
        town: &Town,
        traffic: &mut Traffic,
        progress_m: f64,
        ego_speed_mps: f64,
        t_s: f64,
    ) {
        let moment = Moment {
            route,
            town,
            progress_m,
            ego_speed_mps,
            t_s,
        };
        for item in &mut self.items {
            let fired = match item.phase {
                Phase::Pending => trigger(item, &moment, traffic),
                Phase::Running => second_act(item, &moment, traffic),
                Phase::Triggered => continue,
            };
            if let Some(fired) = fired {
                item.phase = match (item.phase, item.kind) {
                    (Phase::Pending, ScenarioKind::HardBrakingLead) if !fired.actors.is_empty() => {
                        Phase::Running
                    }
                    _ => Phase::Triggered,
                };
                self.events.push(event(traffic, t_s, item.kind, fired));
            }
        }
    }
}

/// Fires a pending scenario's trigger if its moment has come.
fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    let named = |what: Option<String>, actors: &[usize]| what.map(|w| Fired::new(w, actors));
    match item.kind {
        ScenarioKind::DynamicObjectCrossing => named(
            object_crossing::trigger(item, m, traffic),
            &item.pedestrians,
        ),
        ScenarioKind::CyclistCrossing => {
            named(cyclist_crossing::trigger(item, m, traffic), &item.bicycles)
        }
        ScenarioKind::RedLight => named(red_light::trigger(item, m, traffic), &[]),
        ScenarioKind::StopCrossTraffic => named(
            stop_cross_traffic::trigger(item, m, traffic),
            &item.vehicles,
        ),
        ScenarioKind::SlowLeadVehicle => None,
        ScenarioKind::RedLightRunner => red_light_runner::trigger(item, m, traffic),
        ScenarioKind::PedestrianAtTurn => pedestrian_at_turn::trigger(item, m, traffic),
        ScenarioKind::ParkingCutIn => parking_cut_in::trigger(item, m, traffic),
        ScenarioKind::HardBrakingLead => hard_braking_lead::trigger(item, m, traffic),
        ScenarioKind::StaticObstacle => static_obstacle::trigger(item, m),
    }
}

/// The second act of a running scenario, when its moment has come.
fn second_act(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    match item.kind {
        ScenarioKind::HardBrakingLead => hard_braking_lead::brake(item, m, traffic),
        _ => None,
    }
}

/// The event of a scenario that fired, with its actors' names.
fn event(traffic: &Traffic, time_s: f64, kind: ScenarioKind, fired: Fired) -> ScenarioEvent {
    ScenarioEvent {
        time_s,
        kind,
        what: fired.what,
        actors: fired
            .actors
            .iter()
            .filter_map(|&i| traffic.actors.get(i).map(|a| a.name.clone()))
            .collect(),
    }
}

/// The route piece at route distance `s_m`: its index, its lane, and the arc length there on
/// that lane.
fn piece_at(route: &Route, s_m: f64) -> (usize, usize, f64) {
    let k = route.piece_index_at(s_m);
    let piece = route.plan.pieces[k];
    (
        k,
        piece.lane,
        piece.from_s_m + (s_m - route.plan.piece_s_m[k]),
    )
}

/// Point and heading of the route centre line at `s_m`.
pub fn route_pose(route: &Route, s_m: f64) -> ([f64; 2], f64) {
    let p = route.plan.path.point_at(s_m);
    let q = route.plan.path.point_at(s_m + 1.0);
    (p, (q[1] - p[1]).atan2(q[0] - p[0]))
}

//! Routes: the files of `worlds/routes/`, validated against their town's lane graph and
//! planned into a centre line with its junctions, weather, daylight, density and scenarios.

pub mod benchmark;
pub mod generate;
pub mod plan;
pub mod spec;

use serde::Serialize;

pub use plan::{RouteError, RouteJunction, RoutePlan};
pub use spec::{Command, RouteSpec, ScenarioKind, ScenarioSpec, Waypoint};

use crate::town::network::{Network, Turn};
use crate::town::{EndControl, Town, TownSpecError};

/// The routes that ship with rco, embedded so the binary runs from anywhere.
pub const BUILTIN_ROUTES: [(&str, &str); 13] = [
    (
        "downtown_01",
        include_str!("../../worlds/routes/downtown_01.toml"),
    ),
    (
        "downtown_02",
        include_str!("../../worlds/routes/downtown_02.toml"),
    ),
    (
        "downtown_03",
        include_str!("../../worlds/routes/downtown_03.toml"),
    ),
    (
        "downtown_04",
        include_str!("../../worlds/routes/downtown_04.toml"),
    ),
    (
        "downtown_05",
        include_str!("../../worlds/routes/downtown_05.toml"),
    ),
    (
        "suburb_01",
        include_str!("../../worlds/routes/suburb_01.toml"),
    ),
    (
        "suburb_02",
        include_str!("../../worlds/routes/suburb_02.toml"),
    ),
    (
        "suburb_03",
        include_str!("../../worlds/routes/suburb_03.toml"),
    ),
    (
        "suburb_04",
        include_str!("../../worlds/routes/suburb_04.toml"),
    ),
    (
        "arterial_01",
        include_str!("../../worlds/routes/arterial_01.toml"),
    ),
    (
        "arterial_02",
        include_str!("../../worlds/routes/arterial_02.toml"),
    ),
    (
        "arterial_03",
        include_str!("../../worlds/routes/arterial_03.toml"),
    ),
    (
        "arterial_04",
        include_str!("../../worlds/routes/arterial_04.toml"),
    ),
];

/// Most scenarios on a route.
const MAX_SCENARIOS: usize = 32;

/// The narrowest sidewalk a scenario's car can stand on without reaching into the lane (m).
const KERB_STAND_SIDEWALK_M: f64 = 2.0;

/// A static obstacle needs the route on one road lane from this far before it (m): room to
/// change lanes in front of it.
pub const PASS_BEFORE_M: f64 = 40.0;
/// ... and to this far past it (m): room to come back.
pub const PASS_AFTER_M: f64 = 25.0;
/// A car standing within this before a junction or a crosswalk is taken for one waiting at it
/// (m): the agents do not pass it, so a static obstacle may not stand there.
pub const WAITING_AT_M: f64 = 15.0;

/// Why a scenario that parks a car at the kerb is refused where it cannot stand clear.
const NO_KERB_ROOM: &str = "the road there has no parking strip and a sidewalk under 2 m: the \
                            scenario's car would stand in the lane";

/// Errors loading a route.
#[derive(Debug, thiserror::Error)]
pub enum LoadRouteError {
    /// The file could not be read.
    #[error("reading route file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The TOML is invalid or has unknown keys.
    #[error("route file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The route's town did not load.
    #[error("route file {path}: {source}")]
    Town {
        /// The file.
        path: String,
        /// The town's error.
        #[source]
        source: TownSpecError,
    },
    /// The route does not fit its town.
    #[error(transparent)]
    Invalid(#[from] RouteError),
    /// No such route.
    #[error(
        "no route {0:?} (built in: {1}; a benchmark's routes: `rco routes --benchmark NAME`; \
         or give a path to a .toml file)"
    )]
    Unknown(String, String),
    /// No such benchmark.
    #[error("no benchmark {0:?} (there are: {1})")]
    UnknownBenchmark(String, String),
}

/// A loaded, validated route with its town.
#[derive(Debug, Clone)]
pub struct Route {
    /// Where it came from.
    pub origin: String,
    /// The file.
    pub spec: RouteSpec,
    /// The plan.
    pub plan: RoutePlan,
}

/// One line of `rco routes --json`.
#[derive(Debug, Clone, Serialize)]
pub struct RouteSummary {
    /// Id.
    pub id: String,
    /// Town.
    pub town: String,
    /// Length (m).
    pub length_m: f64,
    /// Weather.
    pub weather: crate::kinds::atmosphere::Weather,
    /// Daylight.
    pub daylight: crate::kinds::atmosphere::Daylight,
    /// Density.
    pub density: crate::traffic::Density,
    /// Scenario kinds, in order.
    pub scenarios: Vec<ScenarioKind>,
    /// Junctions passed.
    pub junctions: usize,
    /// Junctions the route enters at a signal.
    pub signal_approaches: usize,
    /// Junctions the route enters at a stop sign.
    pub stop_approaches: usize,
    /// Crosswalks over the route's lanes.
    pub crosswalks: usize,
    /// The deficit classes the route exercises, each an object that matters to its drive: a
    /// signal it enters a junction at, a stop sign on its own approach, a pedestrian or a
    /// bicycle one of its scenarios sends across its path.
    pub exercises: Vec<crate::deficit::DeficitClass>,
    /// Description.
    pub description: String,
}

impl Route {
    /// Parses a route file's text and validates it on `town`.
    ///
    /// # Errors
    /// [`LoadRouteError`] naming `origin` and, for geometry, the waypoint.
    pub fn from_text(origin: &str, text: &str, town: &Town) -> Result<Self, LoadRouteError> {
        let spec: RouteSpec = toml::from_str(text).map_err(|e| LoadRouteError::Parse {
            path: origin.to_owned(),
            message: e.to_string(),
        })?;
        if !names_town(&spec.town, town) {
            return Err(RouteError {
                path: origin.to_owned(),
                place: "the route".into(),
                message: format!(
                    "names town {:?} but was given town {:?}",
                    spec.town,
                    town.name()
                ),
            }
            .into());
        }
        let plan = plan::plan(&spec, origin, &town.network)?;
        let route = Self {
            origin: origin.to_owned(),
            spec,
            plan,
        };
        route.check_scenarios(&route.spec.scenarios, town)?;
        Ok(route)
    }

    /// The route file's text and origin for a built-in id or a `.toml` path.
    ///
    /// # Errors
    /// [`LoadRouteError::Unknown`] or [`LoadRouteError::Io`].
    pub fn source(id_or_path: &str) -> Result<(String, String), LoadRouteError> {
        if let Some((id, text)) = BUILTIN_ROUTES.iter().find(|(i, _)| *i == id_or_path) {
            return Ok((format!("worlds/routes/{id}.toml"), (*text).to_owned()));
        }
        if let Some((name, text)) = benchmark::find(id_or_path) {
            return Ok((
                format!("worlds/benchmarks/{name}/{id_or_path}.toml"),
                text.to_owned(),
            ));
        }
        if id_or_path.ends_with(".toml") {
            let text =
                std::fs::read_to_string(id_or_path).map_err(|source| LoadRouteError::Io {
                    path: id_or_path.to_owned(),
                    source,
                })?;
            return Ok((id_or_path.to_owned(), text));
        }
        let known: Vec<&str> = BUILTIN_ROUTES.iter().map(|(i, _)| *i).collect();
        Err(LoadRouteError::Unknown(
            id_or_path.to_owned(),
            known.join(", "),
        ))
    }

    /// Loads a route and its town.
    ///
    /// # Errors
    /// [`LoadRouteError`].
    pub fn load(id_or_path: &str) -> Result<(Self, Town), LoadRouteError> {
        let (origin, text) = Self::source(id_or_path)?;
        // The file's own syntax error, if it has one, before anything is said about `town`.
        let table = toml::from_str::<toml::Table>(&text).map_err(|e| LoadRouteError::Parse {
            path: origin.clone(),
            message: e.to_string(),
        })?;
        let town_name: String = match table.get("town") {
            Some(toml::Value::String(t)) => t.clone(),
            Some(other) => {
                return Err(LoadRouteError::Parse {
                    path: origin.clone(),
                    message: format!("`town` must be a town name or a .toml path, not {other}"),
                });
            }
            None => {
                return Err(LoadRouteError::Parse {
                    path: origin.clone(),
                    message: "missing `town`".into(),
                });
            }
        };
        let town_name = town_beside(&origin, &town_name);
        let town = Town::load(&town_name).map_err(|source| LoadRouteError::Town {
            path: origin.clone(),
            source,
        })?;
        let route = Self::from_text(&origin, &text, &town)?;
        Ok((route, town))
    }

    /// The number `n` of the route's leaderboard id `RouteScenario_<n>`: the file's
    /// `scenario_index`; else a built-in route's position among [`BUILTIN_ROUTES`] (0–12);
    /// else a number from the SHA-256 of the id, 1000–999999 (the same id, the same number).
    pub fn scenario_index(&self) -> u32 {
        if let Some(n) = self.spec.scenario_index {
            return n;
        }
        if let Some(i) = BUILTIN_ROUTES
            .iter()
            .position(|(id, _)| *id == self.spec.id)
        {
            return i as u32;
        }
        use sha2::Digest as _;
        let h = sha2::Sha256::digest(self.spec.id.as_bytes());
        1000 + u32::from_be_bytes([h[0], h[1], h[2], h[3]]) % 999_000
    }

    /// The first junction on the route at or after `s_m` that satisfies `pred`.
    pub fn junction_after(
        &self,
        s_m: f64,
        mut pred: impl FnMut(&RouteJunction) -> bool,
    ) -> Option<RouteJunction> {
        self.plan
            .junctions
            .iter()
            .copied()
            .find(|j| j.s_m >= s_m && pred(j))
    }

    /// The junction a junction kind of scenario is staged at: the first at or after its
    /// `at_m` that [`stages_at`] accepts (`None` for the other kinds).
    pub fn staging_junction(
        &self,
        kind: ScenarioKind,
        at_m: f64,
        net: &Network,
    ) -> Option<RouteJunction> {
        self.junction_after(at_m, |j| stages_at(kind, net, j))
    }

    /// The index of the route piece at route distance `s_m` (the first before the route).
    pub fn piece_index_at(&self, s_m: f64) -> usize {
        self.plan
            .piece_s_m
            .iter()
            .rposition(|&s| s <= s_m)
            .unwrap_or(0)
    }

    /// Whether a car can stand at the kerb at `s_m` clear of the lane: the road has a parking
    /// strip, or a sidewalk of at least [`KERB_STAND_SIDEWALK_M`] to stand on.
    fn room_at_kerb(&self, s_m: f64, town: &Town) -> bool {
        let k = self.piece_index_at(s_m);
        let lane = &town.network.lanes[self.plan.pieces[k].lane];
        lane.road.is_some_and(|r| {
            let spec = &town.network.roads[r].spec;
            spec.parking || spec.sidewalk_m >= KERB_STAND_SIDEWALK_M
        })
    }

    /// Whether a car standing in the route's lane at `s_m` can be passed: one road lane, with a
    /// lane beside it in its direction, from [`PASS_BEFORE_M`] before it to [`PASS_AFTER_M`]
    /// past it, and 60 m of route after it; else why not.
    fn room_to_pass(&self, s_m: f64, town: &Town) -> Result<(), String> {
        let from = s_m - PASS_BEFORE_M;
        let to = s_m + PASS_AFTER_M;
        let k = self.piece_index_at(s_m);
        let lane = &town.network.lanes[self.plan.pieces[k].lane];
        let one_piece = from >= self.plan.piece_s_m[k]
            && self.plan.piece_s_m.get(k + 1).is_none_or(|&next| to < next);
        if !one_piece || lane.kind != crate::town::LaneKind::Driving {
            return Err(format!(
                "at_m = {s_m} must be on one road lane from {PASS_BEFORE_M:.0} m before it to \
                 {PASS_AFTER_M:.0} m past it (no junction or lane change of the route there)"
            ));
        }
        let lane_s = self.plan.pieces[k].from_s_m + (s_m - self.plan.piece_s_m[k]);
        if let Some(&(_, cw)) = lane
            .crosswalks
            .iter()
            .find(|&&(_, cw)| cw > lane_s - 5.0 && cw < lane_s + WAITING_AT_M)
        {
            return Err(format!(
                "at_m = {s_m} is {:.0} m before a crosswalk: a car standing there is taken for \
                 one waiting for people crossing, and not passed; move it {WAITING_AT_M:.0} m or \
                 more before the crosswalk or 5 m past it",
                cw - lane_s
            ));
        }
        if lane.left.is_none() && lane.right.is_none() {
            return Err(format!(
                "at_m = {s_m}: the route's lane there has no lane beside it in its direction to \
                 pass in; a static obstacle needs a road with two or more lanes each way"
            ));
        }
        if s_m + 60.0 > self.plan.length_m() {
            return Err(format!("at_m = {s_m} needs 60 m of route after it"));
        }
        Ok(())
    }

    /// Whether the route point at `s_m` lies on a road lane (not inside a junction).
    pub fn on_road_lane(&self, s_m: f64, town: &Town) -> bool {
        let k = self.piece_index_at(s_m);
        town.network.lanes[self.plan.pieces[k].lane].kind != crate::town::LaneKind::Connector
    }

    /// Checks `scenarios` (the file's, or a generator's trial) against the route and town.
    fn check_scenarios(&self, scenarios: &[ScenarioSpec], town: &Town) -> Result<(), RouteError> {
        let net = &town.network;
        if scenarios.len() > MAX_SCENARIOS {
            return Err(RouteError {
                path: self.origin.clone(),
                place: "the route".into(),
                message: format!("has {} scenarios: at most {MAX_SCENARIOS}", scenarios.len()),
            });
        }
        let length = self.plan.length_m();
        for (k, sc) in scenarios.iter().enumerate() {
            let bad = |message: String| RouteError {
                path: self.origin.clone(),
                place: format!("scenario {k} ({})", sc.kind.label()),
                message,
            };
            if !(sc.at_m.is_finite() && (0.0..=length).contains(&sc.at_m)) {
                return Err(bad(format!(
                    "at_m = {} must be a distance along the route, within 0..={length:.1} m",
                    sc.at_m
                )));
            }
            match sc.kind {
                ScenarioKind::DynamicObjectCrossing | ScenarioKind::SlowLeadVehicle => {
                    if !self.on_road_lane(sc.at_m, town)
                        || !self.on_road_lane(sc.at_m + 6.0, town)
                        || !self.on_road_lane((sc.at_m - 6.0).max(0.0), town)
                    {
                        return Err(bad(format!(
                            "at_m = {} is inside a junction; move it onto a road",
                            sc.at_m
                        )));
                    }
                    if sc.kind == ScenarioKind::DynamicObjectCrossing
                        && !self.room_at_kerb(sc.at_m, town)
                    {
                        return Err(bad(NO_KERB_ROOM.into()));
                    }
                }
                ScenarioKind::ParkingCutIn | ScenarioKind::HardBrakingLead => {
                    let room = 60.0;
                    if !self.on_road_lane(sc.at_m, town)
                        || !self.on_road_lane((sc.at_m - 8.0).max(0.0), town)
                        || !self.on_road_lane(sc.at_m + 12.0, town)
                        || sc.at_m + room > length
                    {
                        return Err(bad(format!(
                            "at_m = {} must be on a road, 8 m after and 12 m before any \
                             junction, with {room:.0} m of route after it",
                            sc.at_m
                        )));
                    }
                    if sc.kind == ScenarioKind::ParkingCutIn && !self.room_at_kerb(sc.at_m, town) {
                        return Err(bad(NO_KERB_ROOM.into()));
                    }
                }
                ScenarioKind::StaticObstacle => {
                    if let Err(why) = self.room_to_pass(sc.at_m, town) {
                        return Err(bad(why));
                    }
                }
                ScenarioKind::CyclistCrossing
                | ScenarioKind::RedLight
                | ScenarioKind::RedLightRunner
                | ScenarioKind::PedestrianAtTurn
                | ScenarioKind::StopCrossTraffic => {
                    if self.staging_junction(sc.kind, sc.at_m, net).is_none() {
                        return Err(bad(no_junction_for(sc.kind, sc.at_m)));
                    }
                }
            }
        }
        Ok(())
    }

    /// The summary line of `rco routes`; `town` is the route's own.
    pub fn summary(&self, town: &Town) -> RouteSummary {
        use crate::deficit::DeficitClass;
        let net = &town.network;
        let entered_at = |want: fn(&EndControl) -> bool| {
            self.plan
                .junctions
                .iter()
                .filter(|j| want(&net.lanes[j.incoming_lane].end_control))
                .count()
        };
        let signal_approaches = entered_at(|c| matches!(c, EndControl::Signal { .. }));
        let stop_approaches = entered_at(|c| matches!(c, EndControl::Stop { .. }));
        let mut lanes: Vec<usize> = self.plan.pieces.iter().map(|p| p.lane).collect();
        lanes.dedup();
        let crosswalks = lanes.iter().map(|&l| net.lanes[l].crosswalks.len()).sum();
        let staged =
            |kinds: &[ScenarioKind]| self.spec.scenarios.iter().any(|s| kinds.contains(&s.kind));
        let exercises = [
            (signal_approaches > 0, DeficitClass::TrafficLight),
            (stop_approaches > 0, DeficitClass::StopSign),
            (
                staged(&[
                    ScenarioKind::DynamicObjectCrossing,
                    ScenarioKind::PedestrianAtTurn,
                ]),
                DeficitClass::Pedestrian,
            ),
            (
                staged(&[ScenarioKind::CyclistCrossing]),
                DeficitClass::Bicycle,
            ),
        ]
        .into_iter()
        .filter_map(|(yes, class)| yes.then_some(class))
        .collect();
        RouteSummary {
            id: self.spec.id.clone(),
            town: self.spec.town.clone(),
            length_m: self.plan.length_m(),
            weather: self.spec.weather,
            daylight: self.spec.daylight,
            density: self.spec.density,
            scenarios: self.spec.scenarios.iter().map(|s| s.kind).collect(),
            junctions: self.plan.junctions.len(),
            signal_approaches,
            stop_approaches,
            crosswalks,
            exercises,
            description: self.spec.description.clone(),
        }
    }
}

/// Whether scenario `kind` can be staged at route junction `j` (never, for the kinds not
/// staged at a junction). The validation and the route generator share it.
pub fn stages_at(kind: ScenarioKind, net: &Network, j: &RouteJunction) -> bool {
    match kind {
        ScenarioKind::CyclistCrossing => true,
        ScenarioKind::RedLight => matches!(
            net.lanes[j.incoming_lane].end_control,
            EndControl::Signal { .. }
        ),
        ScenarioKind::RedLightRunner => !net.red_crossings(j.connector).is_empty(),
        ScenarioKind::PedestrianAtTurn => matches!(j.turn, Turn::Left | Turn::Right),
        ScenarioKind::StopCrossTraffic => net.stop_signs.iter().any(|s| s.node == j.node),
        ScenarioKind::DynamicObjectCrossing
        | ScenarioKind::SlowLeadVehicle
        | ScenarioKind::ParkingCutIn
        | ScenarioKind::HardBrakingLead
        | ScenarioKind::StaticObstacle => false,
    }
}

/// Why a junction kind of scenario at `at_m` has no junction to be staged at.
fn no_junction_for(kind: ScenarioKind, at_m: f64) -> String {
    match kind {
        ScenarioKind::RedLight => format!("no signalised junction on the route after {at_m} m"),
        ScenarioKind::RedLightRunner => format!(
            "no signalised junction after {at_m} m where a crossing road runs straight across \
             the route in another phase"
        ),
        ScenarioKind::PedestrianAtTurn => {
            format!("no junction after {at_m} m where the route turns left or right")
        }
        ScenarioKind::StopCrossTraffic => {
            format!("no stop-controlled junction on the route after {at_m} m")
        }
        _ => format!("no junction on the route after {at_m} m"),
    }
}

/// Whether a route's `town` names `town`: by its name, or by a path to the file it came from.
fn names_town(named: &str, town: &Town) -> bool {
    if named == town.name() {
        return true;
    }
    let named = std::path::Path::new(named);
    named.extension().is_some_and(|e| e == "toml")
        && std::path::Path::new(&town.origin).file_name() == named.file_name()
}

/// Where a route file's `town` is: a built-in name as it is; a relative `.toml` path beside the
/// route file when there is such a file there (a town and its routes travel together), else as
/// given (relative to the working directory).
fn town_beside(route_origin: &str, town: &str) -> String {
    let path = std::path::Path::new(town);
    if path.extension().is_none_or(|e| e != "toml") || path.is_absolute() {
        return town.to_owned();
    }
    let beside = std::path::Path::new(route_origin)
        .parent()
        .map(|dir| dir.join(path));
    match beside {
        Some(p) if p.is_file() => p.display().to_string(),
        _ => town.to_owned(),
    }
}

/// Loads every built-in route, each with its town (towns are loaded once).
///
/// # Errors
/// The first route that fails.
pub fn builtin_routes() -> Result<Vec<(Route, std::sync::Arc<Town>)>, LoadRouteError> {
    benchmark::load_all(&BUILTIN_ROUTES, "worlds/routes")
}

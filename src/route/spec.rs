//! The route file (`worlds/routes/<id>.toml`): the town, waypoints with the high-level
//! command that reaches each one (`follow_lane`, `left`, `right`, `straight`), the weather and
//! daylight, the traffic density, and the scenarios along the route. Unknown keys are errors.

use serde::{Deserialize, Serialize};

use crate::kinds::atmosphere::{Daylight, Weather};
use crate::traffic::Density;

/// A high-level navigation command, as CARLA's route files use them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    /// Keep to the road; straight through any junction.
    FollowLane,
    /// Turn left at the (last) junction of the leg.
    Left,
    /// Turn right at the (last) junction of the leg.
    Right,
    /// Go straight at the (last) junction of the leg.
    Straight,
}

/// A waypoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position (m), on a driving lane.
    pub at: [f64; 2],
    /// How the leg to this waypoint is driven (ignored on the first).
    #[serde(default = "default_command")]
    pub command: Command,
}

fn default_command() -> Command {
    Command::FollowLane
}

/// Scenario kinds, in the spirit of CARLA's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// A pedestrian steps out from behind a parked van into the ego's lane.
    DynamicObjectCrossing,
    /// A cyclist crosses the ego's path at a junction.
    CyclistCrossing,
    /// The ego's signal turns red as it approaches.
    RedLight,
    /// Cross traffic arrives at a stop-controlled junction with the ego.
    StopCrossTraffic,
    /// A slow vehicle drives ahead in the ego's lane.
    SlowLeadVehicle,
    /// A vehicle on a crossing road runs its red light across the ego's path while the ego
    /// has green (CARLA's `OppositeVehicleRunningRedLight`).
    RedLightRunner,
    /// A pedestrian crosses the road the ego turns into (CARLA's
    /// `VehicleTurningRoutePedestrian`).
    PedestrianAtTurn,
    /// A car parked at the kerb ahead pulls out into the ego's lane (CARLA's `ParkingCutIn`).
    ParkingCutIn,
    /// A vehicle ahead in the ego's lane brakes as hard as it can, stands, and drives on
    /// (CARLA's `HardBreakRoute` / `FollowLeadingVehicle`).
    HardBrakingLead,
    /// A broken-down car stands in the ego's lane on a road with another lane in the ego's
    /// direction: the ego passes it in that lane when it is clear, or waits (CARLA's
    /// `Accident`, `ConstructionObstacle`, `ParkedObstacle`).
    StaticObstacle,
}

impl ScenarioKind {
    /// Every kind, in the order of the enum.
    pub const ALL: [Self; 10] = [
        Self::DynamicObjectCrossing,
        Self::CyclistCrossing,
        Self::RedLight,
        Self::StopCrossTraffic,
        Self::SlowLeadVehicle,
        Self::RedLightRunner,
        Self::PedestrianAtTurn,
        Self::ParkingCutIn,
        Self::HardBrakingLead,
        Self::StaticObstacle,
    ];

    /// Whether the kind is staged at a junction after its `at_m` (the others at `at_m`).
    pub fn is_staged_at_junction(self) -> bool {
        matches!(
            self,
            Self::CyclistCrossing
                | Self::RedLight
                | Self::RedLightRunner
                | Self::PedestrianAtTurn
                | Self::StopCrossTraffic
        )
    }

    /// The snake-case name.
    pub fn label(self) -> &'static str {
        match self {
            Self::DynamicObjectCrossing => "dynamic_object_crossing",
            Self::CyclistCrossing => "cyclist_crossing",
            Self::RedLight => "red_light",
            Self::StopCrossTraffic => "stop_cross_traffic",
            Self::SlowLeadVehicle => "slow_lead_vehicle",
            Self::RedLightRunner => "red_light_runner",
            Self::PedestrianAtTurn => "pedestrian_at_turn",
            Self::ParkingCutIn => "parking_cut_in",
            Self::HardBrakingLead => "hard_braking_lead",
            Self::StaticObstacle => "static_obstacle",
        }
    }
}

/// A scenario on a route.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Kind.
    pub kind: ScenarioKind,
    /// Distance along the route where it takes place (m): the crossing point, the junction
    /// searched from there, or the lead vehicle's start.
    pub at_m: f64,
}

/// A route file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// Unique id (the file stem).
    pub id: String,
    /// Town name.
    pub town: String,
    /// One line on the route.
    #[serde(default)]
    pub description: String,
    /// Weather.
    pub weather: Weather,
    /// Daylight.
    pub daylight: Daylight,
    /// Traffic density.
    #[serde(default)]
    pub density: Density,
    /// Waypoints, at least two.
    pub waypoints: Vec<Waypoint>,
    /// Scenarios.
    #[serde(default)]
    pub scenarios: Vec<ScenarioSpec>,
    /// The number `n` of the route's leaderboard id `RouteScenario_<n>` in results files
    /// (default: the built-in routes' position in `rco routes`, a number from the id for
    /// others).
    #[serde(default)]
    pub scenario_index: Option<u32>,
}

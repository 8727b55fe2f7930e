//! The declarative town file (`worlds/towns/<name>.toml`): nodes (junctions, bends, dead
//! ends), roads between them, straight or as polylines through `via` points (each `via` point
//! a bend node of its own), with lanes, bike lanes, parking, sidewalks and mid-block
//! crosswalks, junction control (signals with phase plans, stop signs, roundabouts), and the
//! seeded generation of buildings, trees and parked cars, and the share of slow cars in the
//! background traffic. Unknown keys are errors.

use serde::Deserialize;

/// A town file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TownSpec {
    /// The town's name (the file stem).
    pub name: String,
    /// One line on its character.
    #[serde(default)]
    pub description: String,
    /// Lane width (m).
    #[serde(default = "default_lane_width")]
    pub lane_width_m: f64,
    /// Ground material: `grass` or `concrete`.
    #[serde(default = "default_ground")]
    pub ground: String,
    /// Defaults for every road.
    #[serde(default)]
    pub road_defaults: RoadDefaults,
    /// Rectangular grids of nodes joined by roads (shorthand for many nodes and roads).
    #[serde(default)]
    pub grids: Vec<GridSpec>,
    /// Individual nodes (may also override the control of grid nodes by id).
    #[serde(default)]
    pub nodes: Vec<NodeSpec>,
    /// Roads between nodes.
    #[serde(default)]
    pub roads: Vec<RoadSpec>,
    /// Default signal timing.
    #[serde(default)]
    pub signal_defaults: SignalTiming,
    /// Generated scenery.
    #[serde(default)]
    pub scenery: ScenerySpec,
    /// The background traffic's character.
    #[serde(default)]
    pub traffic: TrafficSpec,
}

/// The background traffic's character. Every field is optional.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrafficSpec {
    /// The share of background cars that are slow (lorries, careful drivers), drawn per car.
    pub slow_vehicle_share: f64,
    /// The share of the speed limit a slow car aims for: min, max (other cars: 0.8–1.0).
    pub slow_speed_factor: [f64; 2],
}

impl Default for TrafficSpec {
    fn default() -> Self {
        Self {
            slow_vehicle_share: 0.0,
            slow_speed_factor: [0.6, 0.7],
        }
    }
}

fn default_lane_width() -> f64 {
    3.5
}
fn default_ground() -> String {
    "grass".into()
}

/// Properties of a road, each optional on a road (falls back to the town's defaults).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadDefaults {
    /// Driving lanes in each direction.
    pub lanes_per_direction: u32,
    /// Speed limit (km/h).
    pub speed_limit_kmh: f64,
    /// Sidewalk width (m); 0 for none.
    pub sidewalk_m: f64,
    /// A parking strip at each kerb.
    pub parking: bool,
    /// A bike lane at each kerb.
    pub bike_lane: bool,
}

impl Default for RoadDefaults {
    fn default() -> Self {
        Self {
            lanes_per_direction: 1,
            speed_limit_kmh: 50.0,
            sidewalk_m: 3.0,
            parking: false,
            bike_lane: false,
        }
    }
}

/// A grid of nodes `<prefix><row>_<col>` with roads between row and column neighbours.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Node id prefix.
    pub prefix: String,
    /// Rows (along y).
    pub rows: u32,
    /// Columns (along x).
    pub columns: u32,
    /// Spacing between columns (m).
    pub spacing_x_m: f64,
    /// Spacing between rows (m).
    pub spacing_y_m: f64,
    /// Position of node row 0, column 0.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Control of the grid's nodes with three or more roads (corners get `none`).
    #[serde(default)]
    pub control: Control,
    /// Road properties of the grid's roads.
    #[serde(default)]
    pub road: RoadOverrides,
}

/// A node.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Unique id.
    pub id: String,
    /// Position (m). Required for a new node; omitted to override a grid node.
    pub at: Option<[f64; 2]>,
    /// Junction control.
    pub control: Option<Control>,
    /// For `control = "stop"`: the neighbour nodes whose approaches have a stop sign.
    #[serde(default)]
    pub stop_from: Vec<String>,
    /// Signal timing for this junction.
    pub signal: Option<SignalTiming>,
    /// For `control = "roundabout"`: the central island's radius (m), 4 to 40; 8 by default.
    pub island_radius_m: Option<f64>,
}

/// How a junction is controlled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// Uncontrolled (bends, dead ends, quiet corners).
    #[default]
    None,
    /// Traffic signals on every approach.
    Signal,
    /// A stop sign on every approach.
    AllWayStop,
    /// Stop signs on the approaches listed in `stop_from`.
    Stop,
    /// A roundabout: traffic circulates counter-clockwise round a central island, and traffic
    /// entering gives way to traffic already on the ring. Every road at it has one lane each way.
    Roundabout,
}

/// Signal timing of one junction (s).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalTiming {
    /// Green per phase.
    pub green_s: f64,
    /// Yellow per phase.
    pub yellow_s: f64,
    /// All-red after each phase.
    pub all_red_s: f64,
    /// Cycle offset.
    #[serde(default)]
    pub offset_s: f64,
}

impl Default for SignalTiming {
    fn default() -> Self {
        Self {
            green_s: 18.0,
            yellow_s: 3.0,
            all_red_s: 2.0,
            offset_s: 0.0,
        }
    }
}

/// Road properties given on a road or a grid.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadOverrides {
    /// Driving lanes in each direction.
    pub lanes_per_direction: Option<u32>,
    /// Speed limit (km/h).
    pub speed_limit_kmh: Option<f64>,
    /// Sidewalk width (m).
    pub sidewalk_m: Option<f64>,
    /// Parking strips.
    pub parking: Option<bool>,
    /// Bike lanes.
    pub bike_lane: Option<bool>,
}

/// A straight road between two nodes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSpec {
    /// Start node id.
    pub from: String,
    /// End node id.
    pub to: String,
    /// Properties.
    #[serde(flatten)]
    pub props: RoadOverrides,
    /// Mid-block crosswalks, as fractions of the road's length.
    #[serde(default)]
    pub crosswalks_at: Vec<f64>,
    /// Points the road passes through between its ends: it becomes a polyline, one straight
    /// piece (at least 30 m) between each pair of points, joined at bend nodes named
    /// `<from>~<to>~<k>` (k from 1) whose lanes curve through the bend.
    #[serde(default)]
    pub via: Vec<[f64; 2]>,
    /// Instead of `via`: the road follows a circular arc of this radius (m), bending left when
    /// positive, right when negative ([`super::arc`]).
    #[serde(default)]
    pub arc_radius_m: Option<f64>,
}

/// Seeded scenery along the roads. Every field is optional.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenerySpec {
    /// Seed of the scenery generator.
    pub seed: u64,
    /// Building frontage along the road (m): min, max.
    pub building_frontage_m: [f64; 2],
    /// Building depth (m): min, max.
    pub building_depth_m: [f64; 2],
    /// Building height (m): min, max.
    pub building_height_m: [f64; 2],
    /// Gap between buildings (m): min, max.
    pub building_gap_m: [f64; 2],
    /// Setback from the sidewalk (m).
    pub building_setback_m: f64,
    /// Tree spacing along sidewalks (m); 0 for none.
    pub tree_spacing_m: f64,
    /// Parked-car spacing along parking strips (m); 0 for none.
    pub parked_car_spacing_m: f64,
    /// Probability that a parking slot is taken.
    pub parked_car_probability: f64,
}

impl Default for ScenerySpec {
    fn default() -> Self {
        Self {
            seed: 1,
            building_frontage_m: [12.0, 30.0],
            building_depth_m: [10.0, 20.0],
            building_height_m: [8.0, 25.0],
            building_gap_m: [2.0, 8.0],
            building_setback_m: 1.5,
            tree_spacing_m: 0.0,
            parked_car_spacing_m: 0.0,
            parked_car_probability: 0.5,
        }
    }
}

/// Errors in a town file.
#[derive(Debug, thiserror::Error)]
pub enum TownSpecError {
    /// The file could not be read.
    #[error("reading town file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The TOML is invalid or has unknown keys.
    #[error("town file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// The content is inconsistent.
    #[error("town file {path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

impl TownSpec {
    /// Parses a town file's text.
    ///
    /// # Errors
    /// [`TownSpecError::Parse`] naming `path`.
    pub fn parse(path: &str, text: &str) -> Result<Self, TownSpecError> {
        toml::from_str(text).map_err(|e| TownSpecError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })
    }
}

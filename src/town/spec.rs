//! The declarative town file (`worlds/towns/<name>.toml`): nodes (junctions, bends, dead
//! ends), roads between them, straight or as polylines through `via` points (each `via` point
//! a bend node of its own), with lanes, bike lanes, parking, sidewalks and mid-block
//! crosswalks, junction control (signals with phase plans, stop signs), and the
//! seeded generation of buildings, trees and parked cars. Unknown keys are errors.

use std::collections::BTreeMap;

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

/// A resolved node.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedNode {
    /// Id.
    pub id: String,
    /// Position (m).
    pub at: [f64; 2],
    /// Control.
    pub control: Control,
    /// Neighbour ids with stop signs (all of them for all-way stops, resolved later).
    pub stop_from: Vec<String>,
    /// Signal timing.
    pub signal: SignalTiming,
}

/// A resolved road.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedRoad {
    /// Start node index.
    pub from: usize,
    /// End node index.
    pub to: usize,
    /// Driving lanes each way.
    pub lanes_per_direction: u32,
    /// Speed limit (m/s).
    pub speed_limit_mps: f64,
    /// Sidewalk width (m).
    pub sidewalk_m: f64,
    /// Parking strips.
    pub parking: bool,
    /// Bike lanes.
    pub bike_lane: bool,
    /// Mid-block crosswalk fractions.
    pub crosswalks_at: Vec<f64>,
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

    /// Expands grids and overrides into nodes and roads, and checks references. The file's
    /// numbers and sizes must have passed [`TownSpec::check_limits`] first (as
    /// [`super::Town::from_text`] does): a grid's size is not checked here.
    ///
    /// # Errors
    /// [`TownSpecError::Invalid`] for duplicate or unknown node ids, degenerate roads or bad
    /// values.
    pub(crate) fn resolve(
        &self,
        path: &str,
    ) -> Result<(Vec<ResolvedNode>, Vec<ResolvedRoad>), TownSpecError> {
        let invalid = |message: String| TownSpecError::Invalid {
            path: path.to_owned(),
            message,
        };
        let mut r = Resolving::default();
        self.expand_grids(&mut r).map_err(invalid)?;
        self.apply_nodes(&mut r).map_err(invalid)?;
        for road in &self.roads {
            self.push_road(&mut r, road).map_err(invalid)?;
        }
        let roads = self.resolve_roads(&mut r).map_err(invalid)?;
        check_stop_from(&r).map_err(invalid)?;
        Ok((r.nodes, roads))
    }

    /// Every grid's nodes (controlled where three or more roads meet) and the roads between
    /// neighbours.
    fn expand_grids(&self, r: &mut Resolving) -> Result<(), String> {
        let (nodes, index, roads_raw) = (&mut r.nodes, &mut r.index, &mut r.roads_raw);
        for grid in &self.grids {
            for r in 0..grid.rows {
                for c in 0..grid.columns {
                    let id = format!("{}{r}_{c}", grid.prefix);
                    let at = [
                        grid.origin[0] + f64::from(c) * grid.spacing_x_m,
                        grid.origin[1] + f64::from(r) * grid.spacing_y_m,
                    ];
                    let degree = [r > 0, r + 1 < grid.rows, c > 0, c + 1 < grid.columns]
                        .iter()
                        .filter(|b| **b)
                        .count();
                    let control = if degree >= 3 {
                        grid.control
                    } else {
                        Control::None
                    };
                    if index.insert(id.clone(), nodes.len()).is_some() {
                        return Err(format!("node {id} is defined twice"));
                    }
                    nodes.push(ResolvedNode {
                        id,
                        at,
                        control,
                        stop_from: vec![],
                        signal: self.signal_defaults,
                    });
                    if c + 1 < grid.columns {
                        roads_raw.push((
                            format!("{}{r}_{c}", grid.prefix),
                            format!("{}{r}_{}", grid.prefix, c + 1),
                            grid.road.clone(),
                            vec![],
                        ));
                    }
                    if r + 1 < grid.rows {
                        roads_raw.push((
                            format!("{}{r}_{c}", grid.prefix),
                            format!("{}{}_{c}", grid.prefix, r + 1),
                            grid.road.clone(),
                            vec![],
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The `[[nodes]]` entries: overrides of grid nodes, or new nodes with a position.
    fn apply_nodes(&self, r: &mut Resolving) -> Result<(), String> {
        let (nodes, index) = (&mut r.nodes, &mut r.index);
        for n in &self.nodes {
            let existing = index.get(&n.id).copied();
            match (existing, n.at) {
                (Some(i), at) => {
                    let node = &mut nodes[i];
                    if let Some(at) = at {
                        node.at = at;
                    }
                    if let Some(c) = n.control {
                        node.control = c;
                    }
                    if !n.stop_from.is_empty() {
                        node.stop_from = n.stop_from.clone();
                    }
                    if let Some(s) = n.signal {
                        node.signal = s;
                    }
                }
                (None, Some(at)) => {
                    index.insert(n.id.clone(), nodes.len());
                    nodes.push(ResolvedNode {
                        id: n.id.clone(),
                        at,
                        control: n.control.unwrap_or_default(),
                        stop_from: n.stop_from.clone(),
                        signal: n.signal.unwrap_or(self.signal_defaults),
                    });
                }
                (None, None) => {
                    return Err(format!(
                        "node {} has no position (`at`) and is not a grid node",
                        n.id
                    ));
                }
            }
        }
        Ok(())
    }

    /// One `[[roads]]` entry: as it is, or, with `via` points, as straight pieces joined at new
    /// bend nodes; its crosswalks go to the piece they fall on, at the fraction there.
    fn push_road(&self, r: &mut Resolving, road: &RoadSpec) -> Result<(), String> {
        let at = |id: &str| {
            r.index
                .get(id)
                .map(|&i| r.nodes[i].at)
                .ok_or_else(|| format!("road {}-{} names unknown node {id}", road.from, road.to))
        };
        let via = match road.arc_radius_m {
            Some(_) if !road.via.is_empty() => {
                return Err(format!(
                    "road {}-{} has both `via` and `arc_radius_m`",
                    road.from, road.to
                ));
            }
            Some(radius) => super::arc::bend_points(at(&road.from)?, at(&road.to)?, radius)
                .map_err(|e| format!("road {}-{}: {e}", road.from, road.to))?,
            None => road.via.clone(),
        };
        if via.is_empty() {
            r.roads_raw.push((
                road.from.clone(),
                road.to.clone(),
                road.props.clone(),
                road.crosswalks_at.clone(),
            ));
            return Ok(());
        }
        let mut points = vec![at(&road.from)?];
        points.extend(via.iter().copied());
        points.push(at(&road.to)?);
        let mut ids = vec![road.from.clone()];
        for (k, p) in via.iter().enumerate() {
            let id = format!("{}~{}~{}", road.from, road.to, k + 1);
            if r.index.insert(id.clone(), r.nodes.len()).is_some() {
                return Err(format!("node {id} (a via point) is defined twice"));
            }
            r.nodes.push(ResolvedNode {
                id: id.clone(),
                at: *p,
                control: Control::None,
                stop_from: vec![],
                signal: self.signal_defaults,
            });
            ids.push(id);
        }
        ids.push(road.to.clone());
        let lengths: Vec<f64> = points
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .collect();
        let total: f64 = lengths.iter().sum();
        let mut start = 0.0;
        for (k, len) in lengths.iter().enumerate() {
            let crosswalks: Vec<f64> = road
                .crosswalks_at
                .iter()
                .map(|f| f * total - start)
                .filter(|d| (0.0..*len).contains(d))
                .map(|d| d / len)
                .collect();
            r.roads_raw.push((
                ids[k].clone(),
                ids[k + 1].clone(),
                road.props.clone(),
                crosswalks,
            ));
            start += len;
        }
        Ok(())
    }

    /// Every road, between known distinct nodes, at least 30 m long, with valid lanes, speed
    /// limit and crosswalk positions; the defaults fill what it does not say.
    fn resolve_roads(&self, r: &mut Resolving) -> Result<Vec<ResolvedRoad>, String> {
        let (nodes, index) = (&r.nodes, &r.index);
        let roads_raw = std::mem::take(&mut r.roads_raw);
        let d = &self.road_defaults;
        let mut roads = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        for (from, to, props, crosswalks_at) in roads_raw {
            let lookup = |id: &str| {
                index
                    .get(id)
                    .copied()
                    .ok_or_else(|| format!("road {from}-{to} names unknown node {id}"))
            };
            let (a, b) = (lookup(&from)?, lookup(&to)?);
            if a == b {
                return Err(format!("road {from}-{to} starts and ends at the same node"));
            }
            if !seen.insert((a.min(b), a.max(b))) {
                return Err(format!("road {from}-{to} is defined twice"));
            }
            let (pa, pb) = (nodes[a].at, nodes[b].at);
            if ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt() < 30.0 {
                return Err(format!("road {from}-{to} is shorter than 30 m"));
            }
            let lanes = props.lanes_per_direction.unwrap_or(d.lanes_per_direction);
            if !(1..=4).contains(&lanes) {
                return Err(format!(
                    "road {from}-{to}: lanes_per_direction must be 1..=4"
                ));
            }
            let speed = props.speed_limit_kmh.unwrap_or(d.speed_limit_kmh);
            if !(5.0..=130.0).contains(&speed) {
                return Err(format!("road {from}-{to}: speed_limit_kmh must be 5..=130"));
            }
            if crosswalks_at.iter().any(|f| !(0.15..=0.85).contains(f)) {
                return Err(format!(
                    "road {from}-{to}: crosswalks_at fractions must be within 0.15..=0.85"
                ));
            }
            roads.push(ResolvedRoad {
                from: a,
                to: b,
                lanes_per_direction: lanes,
                speed_limit_mps: speed / 3.6,
                sidewalk_m: props.sidewalk_m.unwrap_or(d.sidewalk_m).max(0.0),
                parking: props.parking.unwrap_or(d.parking),
                bike_lane: props.bike_lane.unwrap_or(d.bike_lane),
                crosswalks_at,
            });
        }
        Ok(roads)
    }
}

/// Nodes and roads as they are resolved.
#[derive(Debug, Default)]
struct Resolving {
    nodes: Vec<ResolvedNode>,
    index: BTreeMap<String, usize>,
    roads_raw: Vec<(String, String, RoadOverrides, Vec<f64>)>,
}

/// Every `stop_from` names a known node, and every `stop` node has some.
fn check_stop_from(r: &Resolving) -> Result<(), String> {
    let (nodes, index) = (&r.nodes, &r.index);
    for n in nodes {
        for s in &n.stop_from {
            if !index.contains_key(s) {
                return Err(format!("node {} lists unknown stop_from node {s}", n.id));
            }
        }
        if n.control == Control::Stop && n.stop_from.is_empty() {
            return Err(format!(
                "node {} has control = \"stop\" but no stop_from",
                n.id
            ));
        }
    }
    Ok(())
}

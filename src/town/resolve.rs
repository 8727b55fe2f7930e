//! Resolving a town file into nodes and roads: grids expanded, node overrides applied, `via`
//! points and arcs turned into bend nodes, roads checked and filled from the defaults, stop
//! signs and roundabouts checked against the roads they name.

use std::collections::BTreeMap;

use super::spec::{
    Control, NodeSpec, RoadOverrides, RoadSpec, SignalTiming, TownSpec, TownSpecError,
};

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
    /// Central island radius of a roundabout (m); 0 for any other node.
    pub island_radius_m: f64,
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
        check_roundabouts(&r.nodes, &roads).map_err(invalid)?;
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
                        island_radius_m: if control == Control::Roundabout {
                            DEFAULT_ISLAND_RADIUS_M
                        } else {
                            0.0
                        },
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
                    node.island_radius_m = island_radius(n, node.control)?;
                }
                (None, Some(at)) => {
                    index.insert(n.id.clone(), nodes.len());
                    nodes.push(ResolvedNode {
                        id: n.id.clone(),
                        at,
                        control: n.control.unwrap_or_default(),
                        stop_from: n.stop_from.clone(),
                        signal: n.signal.unwrap_or(self.signal_defaults),
                        island_radius_m: island_radius(n, n.control.unwrap_or_default())?,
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
                island_radius_m: 0.0,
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

/// A roundabout island's radius: the file's, or the default; 0 for other nodes, which may not
/// give one.
fn island_radius(n: &NodeSpec, control: Control) -> Result<f64, String> {
    match (control, n.island_radius_m) {
        (Control::Roundabout, given) => Ok(given.unwrap_or(DEFAULT_ISLAND_RADIUS_M)),
        (_, Some(_)) => Err(format!(
            "node {} gives island_radius_m but is not a roundabout",
            n.id
        )),
        (_, None) => Ok(0.0),
    }
}

/// A roundabout's island radius when the file gives none (m).
pub const DEFAULT_ISLAND_RADIUS_M: f64 = 8.0;
/// Island radii a roundabout may have (m).
pub const ISLAND_RADIUS_RANGE_M: std::ops::RangeInclusive<f64> = 4.0..=40.0;
/// The smallest angle between two roads at a roundabout: room for one's exit before the
/// next one's entry.
const MIN_ARM_ANGLE_DEG: f64 = 40.0;

/// Every roundabout has three or more roads, each one lane each way, at least 40° apart, and
/// an island in range.
fn check_roundabouts(nodes: &[ResolvedNode], roads: &[ResolvedRoad]) -> Result<(), String> {
    for (ni, n) in nodes.iter().enumerate() {
        if n.control != Control::Roundabout {
            continue;
        }
        if !ISLAND_RADIUS_RANGE_M.contains(&n.island_radius_m) {
            return Err(format!(
                "roundabout {}: island_radius_m must be within 4..=40",
                n.id
            ));
        }
        let at_node: Vec<&ResolvedRoad> = roads
            .iter()
            .filter(|r| r.from == ni || r.to == ni)
            .collect();
        if at_node.len() < 3 {
            return Err(format!(
                "roundabout {} has {} roads; it needs at least three",
                n.id,
                at_node.len()
            ));
        }
        if at_node.iter().any(|r| r.lanes_per_direction != 1) {
            return Err(format!(
                "roundabout {}: every road at it must have one lane each way",
                n.id
            ));
        }
        let mut angles: Vec<f64> = at_node
            .iter()
            .map(|r| {
                let other = nodes[if r.from == ni { r.to } else { r.from }].at;
                (other[1] - n.at[1]).atan2(other[0] - n.at[0])
            })
            .collect();
        angles.sort_by(f64::total_cmp);
        let closest = angles
            .windows(2)
            .map(|w| w[1] - w[0])
            .chain(
                angles
                    .first()
                    .zip(angles.last())
                    .map(|(a, b)| a + std::f64::consts::TAU - b),
            )
            .fold(f64::INFINITY, f64::min);
        if closest.to_degrees() < MIN_ARM_ANGLE_DEG {
            return Err(format!(
                "roundabout {}: two of its roads meet it {:.0}° apart; at least 40° are needed",
                n.id,
                closest.to_degrees()
            ));
        }
    }
    Ok(())
}

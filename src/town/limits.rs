//! The limits of a town file, checked before anything is built: every number finite and in a
//! range that makes sense for a street (lane widths, speeds, spacings, signal timings, scenery
//! sizes and probabilities), and sizes bounded (grid rows and columns, nodes, roads, total road
//! length, crosswalks), so every loop over the file's contents ends and no allocation follows a
//! number from the file unchecked. Each refusal names the key and the allowed range.

use super::spec::{SignalTiming, TownSpec};
use crate::kinds::bounds::within;

/// Most rows or columns of one grid.
pub const MAX_GRID_SIDE: u32 = 32;
/// Most nodes in a town (grid nodes included).
pub const MAX_NODES: usize = 512;
/// Most roads in a town (grid roads included).
pub const MAX_ROADS: usize = 1024;
/// Largest distance of a node from the origin (m).
pub const MAX_COORDINATE_M: f64 = 100_000.0;
/// Longest road (m).
pub const MAX_ROAD_M: f64 = 5_000.0;
/// Most road length in a town (m): bounds the scenery placer's work.
pub const MAX_TOTAL_ROAD_M: f64 = 30_000.0;
/// Most mid-block crosswalks on one road.
pub const MAX_CROSSWALKS: usize = 8;

/// A `[min, max]` range: both finite within `lo..=hi`, min ≤ max.
fn range(key: &str, r: [f64; 2], lo: f64, hi: f64) -> Result<(), String> {
    within(&format!("{key}[0]"), r[0], lo, hi)?;
    within(&format!("{key}[1]"), r[1], lo, hi)?;
    if r[0] > r[1] {
        return Err(format!("{key} = {r:?}: the minimum is above the maximum"));
    }
    Ok(())
}

fn timing(key: &str, t: &SignalTiming) -> Result<(), String> {
    within(&format!("{key}.green_s"), t.green_s, 1.0, 300.0)?;
    within(&format!("{key}.yellow_s"), t.yellow_s, 0.5, 30.0)?;
    within(&format!("{key}.all_red_s"), t.all_red_s, 0.0, 30.0)?;
    within(&format!("{key}.offset_s"), t.offset_s, -3600.0, 3600.0)
}

fn position(key: &str, p: [f64; 2]) -> Result<(), String> {
    within(
        &format!("{key}[0]"),
        p[0],
        -MAX_COORDINATE_M,
        MAX_COORDINATE_M,
    )?;
    within(
        &format!("{key}[1]"),
        p[1],
        -MAX_COORDINATE_M,
        MAX_COORDINATE_M,
    )
}

impl TownSpec {
    /// The `[[nodes]]` entries' numbers: positions, signal timings, island radii. Returns how
    /// many new nodes (with a position) they add.
    fn check_nodes(&self) -> Result<usize, String> {
        let (lo, hi) = (
            *super::resolve::ISLAND_RADIUS_RANGE_M.start(),
            *super::resolve::ISLAND_RADIUS_RANGE_M.end(),
        );
        let mut added = 0;
        for (i, n) in self.nodes.iter().enumerate() {
            let key = format!("nodes[{i}] ({})", n.id);
            if let Some(at) = n.at {
                position(&format!("{key}.at"), at)?;
                added += 1;
            }
            if let Some(s) = &n.signal {
                timing(&format!("{key}.signal"), s)?;
            }
            if let Some(r) = n.island_radius_m {
                within(&format!("{key}.island_radius_m"), r, lo, hi)?;
            }
        }
        Ok(added)
    }

    /// Checks every number and size of the file against the limits above (the geometry —
    /// node references, road lengths, crossings — is checked when the file is resolved).
    ///
    /// # Errors
    /// What is out of range, naming the key.
    pub fn check_limits(&self) -> Result<(), String> {
        within("lane_width_m", self.lane_width_m, 2.5, 5.0)?;
        let d = &self.road_defaults;
        within(
            "road_defaults.speed_limit_kmh",
            d.speed_limit_kmh,
            5.0,
            130.0,
        )?;
        within("road_defaults.sidewalk_m", d.sidewalk_m, 0.0, 10.0)?;
        if !(1..=4).contains(&d.lanes_per_direction) {
            return Err(format!(
                "road_defaults.lanes_per_direction = {} must be within 1..=4",
                d.lanes_per_direction
            ));
        }
        timing("signal_defaults", &self.signal_defaults)?;
        let t = &self.traffic;
        within("traffic.slow_vehicle_share", t.slow_vehicle_share, 0.0, 1.0)?;
        range("traffic.slow_speed_factor", t.slow_speed_factor, 0.2, 1.0)?;
        let mut nodes = 0usize;
        let mut roads = 0usize;
        for (i, g) in self.grids.iter().enumerate() {
            let key = format!("grids[{i}]");
            for (name, n) in [("rows", g.rows), ("columns", g.columns)] {
                if !(1..=MAX_GRID_SIDE).contains(&n) {
                    return Err(format!(
                        "{key}.{name} = {n} must be within 1..={MAX_GRID_SIDE}"
                    ));
                }
            }
            within(
                &format!("{key}.spacing_x_m"),
                g.spacing_x_m,
                30.0,
                MAX_ROAD_M,
            )?;
            within(
                &format!("{key}.spacing_y_m"),
                g.spacing_y_m,
                30.0,
                MAX_ROAD_M,
            )?;
            position(&format!("{key}.origin"), g.origin)?;
            let (r, c) = (g.rows as usize, g.columns as usize);
            nodes += r * c;
            roads += r * (c - 1) + c * (r - 1);
        }
        nodes += self.check_nodes()?;
        // Each via point is a bend node and one more straight piece; an arc has at most
        // `MAX_PIECES - 1` bends.
        let via: usize = self
            .roads
            .iter()
            .map(|r| match r.arc_radius_m {
                Some(_) => super::arc::MAX_PIECES - 1,
                None => r.via.len(),
            })
            .sum();
        roads += self.roads.len() + via;
        nodes += via;
        if nodes > MAX_NODES {
            return Err(format!(
                "{nodes} nodes: a town has at most {MAX_NODES} (grids included)"
            ));
        }
        if roads > MAX_ROADS {
            return Err(format!(
                "{roads} roads: a town has at most {MAX_ROADS} (grids included)"
            ));
        }
        for (i, r) in self.roads.iter().enumerate() {
            let key = format!("roads[{i}] ({}-{})", r.from, r.to);
            for (k, p) in r.via.iter().enumerate() {
                position(&format!("{key}.via[{k}]"), *p)?;
            }
            if let Some(v) = r.props.speed_limit_kmh {
                within(&format!("{key}.speed_limit_kmh"), v, 5.0, 130.0)?;
            }
            if let Some(v) = r.props.sidewalk_m {
                within(&format!("{key}.sidewalk_m"), v, 0.0, 10.0)?;
            }
            if r.crosswalks_at.len() > MAX_CROSSWALKS {
                return Err(format!(
                    "{key}: at most {MAX_CROSSWALKS} crosswalks_at per road"
                ));
            }
            for (k, f) in r.crosswalks_at.iter().enumerate() {
                within(&format!("{key}.crosswalks_at[{k}]"), *f, 0.15, 0.85)?;
            }
        }
        for (i, g) in self.grids.iter().enumerate() {
            if let Some(v) = g.road.speed_limit_kmh {
                within(&format!("grids[{i}].road.speed_limit_kmh"), v, 5.0, 130.0)?;
            }
            if let Some(v) = g.road.sidewalk_m {
                within(&format!("grids[{i}].road.sidewalk_m"), v, 0.0, 10.0)?;
            }
        }
        let s = &self.scenery;
        range(
            "scenery.building_frontage_m",
            s.building_frontage_m,
            5.0,
            500.0,
        )?;
        range("scenery.building_depth_m", s.building_depth_m, 1.0, 500.0)?;
        range(
            "scenery.building_height_m",
            s.building_height_m,
            1.0,
            1000.0,
        )?;
        range("scenery.building_gap_m", s.building_gap_m, 0.0, 1000.0)?;
        within(
            "scenery.building_setback_m",
            s.building_setback_m,
            0.0,
            100.0,
        )?;
        if s.tree_spacing_m != 0.0 {
            within(
                "scenery.tree_spacing_m (0: none)",
                s.tree_spacing_m,
                2.0,
                1000.0,
            )?;
        }
        if s.parked_car_spacing_m != 0.0 {
            within(
                "scenery.parked_car_spacing_m (0: none)",
                s.parked_car_spacing_m,
                2.0,
                1000.0,
            )?;
        }
        within(
            "scenery.parked_car_probability",
            s.parked_car_probability,
            0.0,
            1.0,
        )
    }
}

/// The total length of the resolved roads must stay within [`MAX_TOTAL_ROAD_M`], and each road
/// within [`MAX_ROAD_M`].
///
/// # Errors
/// Which limit, with the length.
pub fn check_road_lengths(lengths: impl Iterator<Item = (String, f64)>) -> Result<(), String> {
    let mut total = 0.0;
    for (name, l) in lengths {
        if !(l.is_finite() && l <= MAX_ROAD_M) {
            return Err(format!(
                "road {name} is {l:.0} m long: at most {MAX_ROAD_M} m"
            ));
        }
        total += l;
    }
    if total > MAX_TOTAL_ROAD_M {
        return Err(format!(
            "the roads are {total:.0} m long in all: a town has at most {MAX_TOTAL_ROAD_M} m"
        ));
    }
    Ok(())
}

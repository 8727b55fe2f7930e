//! The leaderboard's global plan for a route: a point every metre of the route's centre line
//! with its road option (the turn inside each junction, lane-follow elsewhere), in CARLA's
//! world coordinates and as GNSS. This is the navigation the paper and the leaderboard give
//! an agent (target points and the high-level command), nothing more of the map.

use serde::Serialize;

use super::frames::{carla_xy, carla_yaw_deg, lat_lon};
use crate::route::RoutePlan;
use crate::town::network::Turn;

/// Spacing of the plan's points (m).
pub const PLAN_SPACING_M: f64 = 1.0;

/// CARLA's `RoadOption` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RoadOption {
    /// `LEFT` (1).
    Left = 1,
    /// `RIGHT` (2).
    Right = 2,
    /// `STRAIGHT` (3).
    Straight = 3,
    /// `LANEFOLLOW` (4).
    LaneFollow = 4,
}

impl RoadOption {
    /// The option of a junction's turn.
    pub fn of_turn(turn: Turn) -> Self {
        match turn {
            Turn::Left | Turn::UTurn => Self::Left,
            Turn::Right => Self::Right,
            Turn::Straight => Self::Straight,
        }
    }
}

/// One point of the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPoint {
    /// CARLA x, y (m).
    pub xy: [f64; 2],
    /// CARLA yaw (degrees) of the route there.
    pub yaw_deg: f64,
    /// GNSS latitude, longitude (degrees).
    pub lat_lon: [f64; 2],
    /// The road option.
    pub option: RoadOption,
}

/// The plan of `plan`.
pub fn global_plan(plan: &RoutePlan) -> Vec<PlanPoint> {
    let length = plan.length_m();
    let junctions: Vec<(f64, f64, RoadOption)> = plan
        .junctions
        .iter()
        .map(|j| {
            let exit = plan
                .piece_s_m
                .iter()
                .copied()
                .find(|&s| s > j.s_m + 0.1)
                .unwrap_or(j.s_m + 10.0);
            (j.s_m, exit, RoadOption::of_turn(j.turn))
        })
        .collect();
    let count = (length / PLAN_SPACING_M).ceil().max(1.0) as usize;
    (0..=count)
        .map(|i| {
            let s = (i as f64 * PLAN_SPACING_M).min(length);
            let p = plan.path.point_at(s);
            let (a, b) = (plan.path.point_at(s - 0.5), plan.path.point_at(s + 0.5));
            let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
            let option = junctions
                .iter()
                .find(|(from, to, _)| s >= *from && s < *to)
                .map_or(RoadOption::LaneFollow, |j| j.2);
            PlanPoint {
                xy: carla_xy(p[0], p[1]),
                yaw_deg: carla_yaw_deg(yaw),
                lat_lon: lat_lon(p[0], p[1]),
                option,
            }
        })
        .collect()
}

/// The plan as the host and the Gym server send it: `{"gps": [[lat, lon, z, option]…],
/// "world": [[x, y, z, yaw, option]…]}` (CARLA's coordinates).
pub fn plan_json(plan: &[PlanPoint]) -> serde_json::Value {
    let gps: Vec<serde_json::Value> = plan
        .iter()
        .map(|p| serde_json::json!([p.lat_lon[0], p.lat_lon[1], 0.0, p.option as i32]))
        .collect();
    let world: Vec<serde_json::Value> = plan
        .iter()
        .map(|p| serde_json::json!([p.xy[0], p.xy[1], 0.0, p.yaw_deg, p.option as i32]))
        .collect();
    serde_json::json!({"gps": gps, "world": world})
}

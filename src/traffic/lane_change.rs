//! NPC lane changes of their own choosing, on road lanes with a lane beside them in the same
//! direction:
//!
//! - **Passing a parked car** (a `static_obstacle`'s broken-down car, or any parked actor left
//!   in a lane): a driver that finds one ahead moves to a lane beside it as soon as that lane
//!   has room. Until it has room it holds [`HOLD_SHORT_M`] short of the car, so that it can
//!   still pull out from a standstill. Bicycles riding a driving lane pass it the same way.
//! - **Overtaking slow traffic**: a car that has followed a road user going well under its own
//!   desired speed (at least 3 m/s and a fifth slower) for 3 s, away from the end of its road
//!   lane, moves to a lane beside it (left first) that has room and is not slower, and once
//!   past moves back to the right when that lane has room again. The ego is not overtaken.
//!
//! Either way the driver blends across over a distance that grows with its speed (the lateral
//! blend of a car leaving a parking place, [`PullOut`]), and makes no other lane change of its
//! own for 8 s. Drivers under a scenario's orders, and scripted slow leads, do not change
//! lanes of their own accord.

use super::driver::{Driver, EGO, Obstacle, StopProgress, TrafficView, nearest_obstacle_on_path};
use super::orders::{PullOut, ScenarioOrders};
use crate::control::path::Projection;
use crate::town::network::{LaneKind, Network};

/// How far ahead a driver looks for a parked car in its lane (m).
const LOOK_AHEAD_M: f64 = 60.0;
/// How far short of a parked car a driver waiting to pass it holds (m).
pub const HOLD_SHORT_M: f64 = 10.0;
/// The blend across takes this long at the driver's speed (s), within [`BLEND_M`].
const BLEND_S: f64 = 2.0;
/// The shortest and longest blend across (m).
const BLEND_M: [f64; 2] = [10.0, 30.0];
/// Half the width of a lane that a road user counts as being in (m), beyond its own radius.
const IN_LANE_M: f64 = 1.5;
/// The least clear gap to a road user ahead or behind in the new lane (m), beyond what its
/// speed asks for.
const MIN_ROOM_M: f64 = 6.0;
/// How hard a driver coming up behind in the new lane may have to brake for the one moving in
/// (m/s²).
const FOLLOWER_DECEL_MPS2: f64 = 3.0;
/// A road user ahead is slow when it goes at least this much under the driver's desired speed
/// (m/s) ...
const SLOWER_BY_MPS: f64 = 3.0;
/// ... and under this share of it.
const SLOWER_SHARE: f64 = 0.8;
/// How close a slow road user must be to be overtaken (m).
const OVERTAKE_WITHIN_M: f64 = 40.0;
/// How long a driver follows a slow road user before it overtakes (s).
const FOLLOWED_S: f64 = 3.0;
/// Below this speed a road user ahead stands (a queue, a light): nothing to overtake (m/s).
const MOVING_MPS: f64 = 1.0;
/// How much road lane an overtaking driver needs past the slow one, beyond the blend (m):
/// no overtaking into a junction.
const OVERTAKE_ROAD_M: f64 = 60.0;
/// No lane change of a driver's own choosing within this long of the last (s).
const SETTLE_S: f64 = 8.0;

/// The nearest road user on the driver's path ahead within `LOOK_AHEAD_M` (gap m, speed
/// m/s, who), which both lane-change decisions read: computed once per decision for a driver
/// that may make one (no orders, on a driving lane), `None` for the others.
pub fn leader_ahead(
    driver: &Driver,
    me: usize,
    net: &Network,
    obstacles: &[Obstacle],
) -> Option<(f64, f64, usize)> {
    if driver.orders != ScenarioOrders::default()
        || net.lanes[driver.lane()].kind != LaneKind::Driving
    {
        return None;
    }
    let (_, heading) = driver.pose(net);
    let path = driver.path_ahead(net, LOOK_AHEAD_M, 2.0);
    nearest_obstacle_on_path(driver, &path, obstacles, me, heading)
}

/// Passes a parked car ahead in the driver's lane (`ahead`, from [`leader_ahead`]): moves the
/// driver to a lane beside it when that lane has room. Returns the gap to hold at (m ahead)
/// while it cannot, if there is such a car.
pub fn pass_parked(
    driver: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
    ahead: Option<(f64, f64, usize)>,
) -> Option<f64> {
    if driver.orders != ScenarioOrders::default() {
        return None;
    }
    let lane = &net.lanes[driver.lane()];
    if lane.kind != LaneKind::Driving {
        return None;
    }
    let (at, _) = driver.pose(net);
    let (gap, _, who) = ahead?;
    if who == EGO || !view.parked(who) {
        return None;
    }
    let v = driver.speed_mps;
    let over = (v * BLEND_S).clamp(BLEND_M[0], BLEND_M[1]);
    for target in [lane.left, lane.right].into_iter().flatten() {
        let new_lane = &net.lanes[target];
        let Some(foot) = new_lane.path.project(at) else {
            continue;
        };
        // Room to blend in short of the car, and the new lane runs on past it.
        let runs_past = new_lane.path.length_m() - foot.s_m > gap + over.max(15.0);
        if gap < over * 0.85 || !runs_past {
            continue;
        }
        if !room_in_lane(net, obstacles, target, foot.s_m, me, v) {
            continue;
        }
        move_into(driver, target, &foot, over);
        return None;
    }
    Some(gap - HOLD_SHORT_M)
}

/// Moves `driver` into `lane`, where its position projects to `foot`, blending across over
/// `over_m`.
fn move_into(driver: &mut Driver, lane: usize, foot: &Projection, over_m: f64) {
    driver.route = vec![lane];
    driver.s_m = foot.s_m;
    driver.reservation = None;
    driver.stop = StopProgress::Approaching;
    driver.orders.pull_out = Some(PullOut {
        offset_m: -foot.lateral_m,
        from_s_m: foot.s_m,
        over_m,
    });
}

/// Overtakes slow traffic: moves a car that has followed a slow road user (`ahead`, from
/// [`leader_ahead`] before any other change this decision) for a while into a lane beside it
/// that has room and goes faster, or back to the right once past (see the module doc), at
/// time `t_s`. Returns whether it changed lanes.
pub fn overtake_slow(
    driver: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
    ahead: Option<(f64, f64, usize)>,
    t_s: f64,
) -> bool {
    if driver.bicycle
        || driver.speed_cap_mps.is_some()
        || driver.orders != ScenarioOrders::default()
        || net.lanes[driver.lane()].kind != LaneKind::Driving
    {
        driver.lane_changes.slow_lead = None;
        return false;
    }
    let lane = &net.lanes[driver.lane()];
    let v0 = lane.speed_limit_mps * driver.idm.speed_factor;
    let slow = ahead.filter(|&(gap, v, who)| {
        gap < OVERTAKE_WITHIN_M && who != EGO && !view.parked(who) && is_slow(v, v0)
    });
    let since = match (slow, driver.lane_changes.slow_lead) {
        (Some((_, _, who)), Some((was, since))) if who == was => since,
        (Some((_, _, who)), _) => {
            driver.lane_changes.slow_lead = Some((who, t_s));
            t_s
        }
        (None, _) => {
            driver.lane_changes.slow_lead = None;
            t_s
        }
    };
    if t_s < driver.lane_changes.next_change_s {
        return false;
    }
    let v = driver.speed_mps;
    let over = (v * BLEND_S).clamp(BLEND_M[0], BLEND_M[1]);
    let road_left = lane.path.length_m() - driver.s_m;
    let moved = if let Some((gap, v_slow, _)) = slow {
        let ready = t_s - since >= FOLLOWED_S && road_left > gap + over + OVERTAKE_ROAD_M;
        ready
            && [lane.left, lane.right].into_iter().flatten().any(|target| {
                let keep_right = Some(target) == lane.left;
                try_lane(
                    driver,
                    me,
                    net,
                    obstacles,
                    target,
                    over,
                    v_slow + SLOWER_BY_MPS,
                )
                .inspect(|_| driver.lane_changes.keep_right = keep_right)
                .is_some()
            })
    } else if driver.lane_changes.keep_right
        && let Some(right) = lane.right
        && road_left > over + 20.0
    {
        // Back to the right once no slower road user would have to be overtaken there.
        let ok = try_lane(driver, me, net, obstacles, right, over, v0 - SLOWER_BY_MPS);
        if ok.is_some() {
            driver.lane_changes.keep_right = false;
        }
        ok.is_some()
    } else {
        false
    };
    if moved {
        driver.lane_changes.slow_lead = None;
        driver.lane_changes.next_change_s = t_s + SETTLE_S;
    }
    moved
}

/// Whether a road user ahead moving at `v_mps` is slow for a driver that wants `v0_mps`.
fn is_slow(v_mps: f64, v0_mps: f64) -> bool {
    v_mps >= MOVING_MPS && v_mps < SLOWER_SHARE * v0_mps && v_mps < v0_mps - SLOWER_BY_MPS
}

/// Moves the driver into `target` when that lane is a driving lane with room, runs on long
/// enough, and whoever leads in it within [`LOOK_AHEAD_M`] goes at least `min_lead_mps`;
/// `Some(())` when it moved.
fn try_lane(
    driver: &mut Driver,
    me: usize,
    net: &Network,
    obstacles: &[Obstacle],
    target: usize,
    over_m: f64,
    min_lead_mps: f64,
) -> Option<()> {
    let (at, _) = driver.pose(net);
    let new_lane = &net.lanes[target];
    if new_lane.kind != LaneKind::Driving {
        return None;
    }
    let foot = new_lane.path.project(at)?;
    if new_lane.path.length_m() - foot.s_m < over_m + 20.0 {
        return None;
    }
    if !room_in_lane(net, obstacles, target, foot.s_m, me, driver.speed_mps) {
        return None;
    }
    if lead_in_lane(net, obstacles, target, foot.s_m, me).is_some_and(|v| v < min_lead_mps) {
        return None;
    }
    move_into(driver, target, &foot, over_m);
    Some(())
}

/// The speed along `lane` of the nearest road user ahead of arc length `s_m` in it, within
/// [`LOOK_AHEAD_M`].
fn lead_in_lane(
    net: &Network,
    obstacles: &[Obstacle],
    lane: usize,
    s_m: f64,
    me: usize,
) -> Option<f64> {
    let path = &net.lanes[lane].path;
    obstacles
        .iter()
        .filter(|o| o.who != me)
        .filter_map(|o| {
            let q = path.project_between(o.at, s_m, s_m + LOOK_AHEAD_M)?;
            (q.lateral_m.abs() <= IN_LANE_M + o.radius_m)
                .then(|| (q.s_m, o.speed_mps * (o.heading_rad - q.heading_rad).cos()))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, v)| v)
}

/// Whether a driver at `speed_mps` can move into `lane` at arc length `s_m`: every road user in
/// that lane (the ego too) is far enough ahead to be followed, or far enough behind to brake for
/// the one moving in at 3 m/s² at most.
pub fn room_in_lane(
    net: &Network,
    obstacles: &[Obstacle],
    lane: usize,
    s_m: f64,
    me: usize,
    speed_mps: f64,
) -> bool {
    let path = &net.lanes[lane].path;
    let here = path.point_at(s_m);
    obstacles.iter().filter(|o| o.who != me).all(|o| {
        if (o.at[0] - here[0]).abs() > 100.0 || (o.at[1] - here[1]).abs() > 100.0 {
            return true;
        }
        let Some(q) = path.project_between(o.at, s_m - 80.0, s_m + 50.0) else {
            return true;
        };
        if q.lateral_m.abs() > IN_LANE_M + o.radius_m {
            return true;
        }
        let along = o.speed_mps * (o.heading_rad - q.heading_rad).cos();
        let ahead = q.s_m - s_m - o.radius_m;
        if ahead >= -o.radius_m {
            // Ahead: followed at a second's gap, closing no faster than it can brake for.
            let closing = (speed_mps - along).max(0.0);
            ahead > MIN_ROOM_M + speed_mps + closing * closing / (2.0 * FOLLOWER_DECEL_MPS2)
        } else {
            // Behind: it keeps a second's gap and brakes for the closing speed.
            let behind = -(q.s_m - s_m) - o.radius_m;
            let closing = (along - speed_mps).max(0.0);
            behind > MIN_ROOM_M + along.max(0.0) + closing * closing / (2.0 * FOLLOWER_DECEL_MPS2)
        }
    })
}

#[cfg(test)]
#[path = "lane_change_tests.rs"]
mod tests;

//! NPC lane changes around a car that stands in the lane for good (a `static_obstacle`'s
//! broken-down car, or any parked actor left in a lane): a driver on a road lane that finds such
//! a car ahead moves to a lane beside it in its direction as soon as that lane has room,
//! blending across over a distance that grows with its speed (the lateral blend of a car
//! leaving a parking place, [`PullOut`]). Until it has room it holds [`HOLD_SHORT_M`] short of
//! the car, so that it can still pull out from a standstill. Bicycles riding a driving lane pass
//! it the same way; drivers under a scenario's orders do not change lanes.

use super::driver::{Driver, EGO, Obstacle, StopProgress, TrafficView, nearest_obstacle_on_path};
use super::orders::{PullOut, ScenarioOrders};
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

/// Passes a parked car ahead in the driver's lane: moves the driver to a lane beside it when
/// that lane has room. Returns the gap to hold at (m ahead) while it cannot, if there is such
/// a car.
pub fn pass_parked(
    driver: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
) -> Option<f64> {
    if driver.orders != ScenarioOrders::default() {
        return None;
    }
    let lane = &net.lanes[driver.lane()];
    if lane.kind != LaneKind::Driving {
        return None;
    }
    let (at, heading) = driver.pose(net);
    let path = driver.path_ahead(net, LOOK_AHEAD_M, 2.0);
    let (gap, _, who) = nearest_obstacle_on_path(driver, &path, obstacles, me, heading)?;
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
        driver.route = vec![target];
        driver.s_m = foot.s_m;
        driver.reservation = None;
        driver.stop = StopProgress::Approaching;
        driver.orders.pull_out = Some(PullOut {
            offset_m: -foot.lateral_m,
            from_s_m: foot.s_m,
            over_m: over,
        });
        return None;
    }
    Some(gap - HOLD_SHORT_M)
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
mod tests {
    use super::*;
    use crate::town::Town;
    use crate::traffic::test_rig::{FixedView, test_car as driver};

    /// Actor 1 is parked.
    const VIEW: FixedView = FixedView {
        violating: false,
        red: false,
        parked: Some(1),
    };

    /// A long driving lane of the arterial town with a lane to its left, and that lane.
    fn two_lanes(net: &Network) -> (usize, usize) {
        net.lanes
            .iter()
            .find_map(|l| {
                (l.kind == LaneKind::Driving && l.path.length_m() > 150.0)
                    .then_some(l.left.map(|left| (l.id, left)))
                    .flatten()
            })
            .expect("a long lane with one beside it")
    }

    /// A road user at arc length `s_m` of `lane`, heading along it.
    fn on(net: &Network, lane: usize, s_m: f64, speed_mps: f64, who: usize) -> Obstacle {
        let path = &net.lanes[lane].path;
        let (a, b) = (path.point_at(s_m), path.point_at(s_m + 1.0));
        Obstacle {
            at: a,
            speed_mps,
            heading_rad: (b[1] - a[1]).atan2(b[0] - a[0]),
            radius_m: 0.95,
            who,
        }
    }

    #[test]
    fn the_new_lane_has_room_unless_someone_is_close_or_closing_fast() {
        let town = Town::load("arterial").expect("built-in town");
        let net = &town.network;
        let (mine, beside) = two_lanes(net);
        let ok = |obs: &[Obstacle]| room_in_lane(net, obs, beside, 60.0, 7, 5.0);
        assert!(ok(&[]), "an empty lane");
        // A car in the driver's own lane does not count.
        assert!(ok(&[on(net, mine, 62.0, 0.0, 1)]));
        // One standing just ahead in the new lane does; one 40 m ahead does not.
        assert!(!ok(&[on(net, beside, 68.0, 0.0, 1)]));
        assert!(ok(&[on(net, beside, 100.0, 0.0, 1)]));
        // One coming up from 30 m behind at 20 m/s (15 m/s faster) does; at 5 m/s it does not.
        assert!(!ok(&[on(net, beside, 30.0, 20.0, 1)]));
        assert!(ok(&[on(net, beside, 30.0, 5.0, 1)]));
        // The ego counts as anyone else; the driver itself does not.
        assert!(!ok(&[on(net, beside, 61.0, 5.0, EGO)]));
        assert!(ok(&[on(net, beside, 61.0, 5.0, 7)]));
    }

    #[test]
    fn a_driver_passes_a_parked_car_when_the_lane_beside_has_room_and_holds_short_if_not() {
        let town = Town::load("arterial").expect("built-in town");
        let net = &town.network;
        let (mine, beside) = two_lanes(net);
        let parked = on(net, mine, 80.0, 0.0, 1);
        let mut d = driver(mine, 40.0, 8.0);
        assert_eq!(pass_parked(&mut d, 7, net, &VIEW, &[parked]), None);
        assert_eq!(d.lane(), beside, "it moved into the lane beside");
        let out = d.orders.pull_out.expect("blending across");
        assert!((out.offset_m.abs() - 3.0).abs() < 1.0, "{out:?}");
        // It starts where it was: the blend's offset puts it back in its old lane.
        let (at, _) = d.pose(net);
        let was = net.lanes[mine].path.point_at(40.0);
        assert!(
            (at[0] - was[0]).hypot(at[1] - was[1]) < 0.3,
            "{at:?} vs {was:?}"
        );
        // With a car beside it in the new lane it holds short of the parked car.
        let mut d = driver(mine, 40.0, 8.0);
        let hold = pass_parked(
            &mut d,
            7,
            net,
            &VIEW,
            &[parked, on(net, beside, 42.0, 8.0, 2)],
        );
        assert_eq!(d.lane(), mine);
        // The gap to the parked car's circle, found where the path (sampled every 2 m) first
        // comes within a car's half width and the circle's radius and 0.6 m of it.
        let gap = 80.0 - 40.0 - 2.25 - 0.95;
        let found = |h: f64| (gap - 4.5..=gap).contains(&(h + HOLD_SHORT_M));
        assert!(hold.is_some_and(found), "{hold:?}");
        // A standing car that is not parked (a queue) is no reason to change lanes.
        let mut d = driver(mine, 40.0, 8.0);
        let queued = Obstacle { who: 3, ..parked };
        assert_eq!(pass_parked(&mut d, 7, net, &VIEW, &[queued]), None);
        assert_eq!(d.lane(), mine);
    }
}

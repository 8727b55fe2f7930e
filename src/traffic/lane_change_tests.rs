//! Unit tests of the NPC lane changes: room in the new lane, passing a parked car, overtaking
//! slow traffic and moving back right.

use super::*;
use crate::town::Town;
use crate::traffic::test_rig::{FixedView, test_car as driver};

/// Actor 1 is parked.
const VIEW: FixedView = FixedView {
    violating: false,
    red: false,
    parked: Some(1),
};

/// [`pass_parked`] with the look ahead the decision round gives it.
fn pass_parked_now(
    d: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
) -> Option<f64> {
    let ahead = leader_ahead(d, me, net, obstacles);
    pass_parked(d, me, net, view, obstacles, ahead)
}

/// [`overtake_slow`] with the look ahead the decision round gives it.
fn overtake_slow_now(
    d: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
    t_s: f64,
) -> bool {
    let ahead = leader_ahead(d, me, net, obstacles);
    overtake_slow(d, me, net, view, obstacles, ahead, t_s)
}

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
    assert_eq!(pass_parked_now(&mut d, 7, net, &VIEW, &[parked]), None);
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
    let hold = pass_parked_now(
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
    assert_eq!(pass_parked_now(&mut d, 7, net, &VIEW, &[queued]), None);
    assert_eq!(d.lane(), mine);
}

/// The view of [`VIEW`] with no one parked.
const NO_ONE_PARKED: FixedView = FixedView {
    violating: false,
    red: false,
    parked: None,
};

#[test]
fn a_car_overtakes_a_slow_one_after_following_it_for_a_while_and_moves_back_right_once_past() {
    let town = Town::load("arterial").expect("built-in town");
    let net = &town.network;
    let (mine, beside) = two_lanes(net);
    assert_eq!(net.lanes[beside].right, Some(mine), "beside is to the left");
    let slow = on(net, mine, 60.0, 4.0, 2);
    let mut d = driver(mine, 40.0, 6.0);
    for t in [0.0, 1.0, 2.0, 2.9] {
        assert!(!overtake_slow_now(
            &mut d,
            7,
            net,
            &NO_ONE_PARKED,
            &[slow],
            t
        ));
        assert_eq!(d.lane(), mine, "still following at {t} s");
    }
    assert_eq!(d.lane_changes.slow_lead, Some((2, 0.0)));
    assert!(overtake_slow_now(
        &mut d,
        7,
        net,
        &NO_ONE_PARKED,
        &[slow],
        3.0
    ));
    assert_eq!(d.lane(), beside, "overtakes on the left after 3 s");
    assert!(d.lane_changes.keep_right);
    assert!(d.orders.pull_out.is_some(), "blends across");
    // Past the slow car, back in its old lane's neighbour: it moves back right once the slow
    // car is far enough behind, and not while it is beside.
    let mut d = driver(beside, 100.0, 10.0);
    d.lane_changes.keep_right = true;
    let beside_it = on(net, mine, 99.0, 4.0, 2);
    assert!(!overtake_slow_now(
        &mut d,
        7,
        net,
        &NO_ONE_PARKED,
        &[beside_it],
        20.0
    ));
    assert_eq!(d.lane(), beside, "no room while the slow car is beside");
    let behind = on(net, mine, 75.0, 4.0, 2);
    assert!(overtake_slow_now(
        &mut d,
        7,
        net,
        &NO_ONE_PARKED,
        &[behind],
        20.0
    ));
    assert_eq!(d.lane(), mine, "back to the right");
    assert!(!d.lane_changes.keep_right);
    assert_eq!(d.lane_changes.next_change_s, 20.0 + SETTLE_S);
}

#[test]
fn no_overtaking_of_the_ego_a_queue_a_nearly_as_fast_car_into_a_slow_lane_or_by_a_bicycle() {
    let town = Town::load("arterial").expect("built-in town");
    let net = &town.network;
    let (mine, beside) = two_lanes(net);
    let v0 = net.lanes[mine].speed_limit_mps;
    let stays = |d: &mut Driver, obs: &[Obstacle]| {
        for t in [0.0, 5.0, 10.0] {
            overtake_slow_now(d, 7, net, &VIEW, obs, t);
        }
        d.lane() == mine
    };
    let slow_at = |who: usize, v: f64| on(net, mine, 60.0, v, who);
    assert!(
        stays(&mut driver(mine, 40.0, 6.0), &[slow_at(EGO, 4.0)]),
        "the ego"
    );
    assert!(
        stays(&mut driver(mine, 40.0, 6.0), &[slow_at(2, 0.0)]),
        "a queue"
    );
    assert!(
        stays(&mut driver(mine, 40.0, 6.0), &[slow_at(1, 4.0)]),
        "parked"
    );
    assert!(
        stays(&mut driver(mine, 40.0, 6.0), &[slow_at(2, v0 - 2.0)]),
        "nearly as fast"
    );
    let far = on(net, mine, 95.0, 4.0, 2);
    assert!(
        stays(&mut driver(mine, 40.0, 6.0), &[far]),
        "40 m or more ahead"
    );
    let slower_beside = on(net, beside, 80.0, 4.0, 3);
    assert!(
        stays(
            &mut driver(mine, 40.0, 6.0),
            &[slow_at(2, 4.0), slower_beside]
        ),
        "the lane beside is no faster"
    );
    let mut bicycle = driver(mine, 40.0, 6.0);
    bicycle.bicycle = true;
    assert!(stays(&mut bicycle, &[slow_at(2, 4.0)]), "a bicycle");
    let mut scripted = driver(mine, 40.0, 6.0);
    scripted.speed_cap_mps = Some(12.0);
    assert!(stays(&mut scripted, &[slow_at(2, 4.0)]), "a scripted lead");
    // Near the end of its road lane (a junction ahead) it keeps its lane.
    let len = net.lanes[mine].path.length_m();
    let near_end = on(net, mine, len - 50.0, 4.0, 2);
    assert!(
        stays(&mut driver(mine, len - 70.0, 6.0), &[near_end]),
        "near a junction"
    );
    // The control: the same slow car, followed for 3 s, is overtaken.
    assert!(!stays(&mut driver(mine, 40.0, 6.0), &[slow_at(2, 4.0)]));
}

#[test]
fn after_a_lane_change_the_driver_settles_before_the_next() {
    let town = Town::load("arterial").expect("built-in town");
    let net = &town.network;
    let (mine, beside) = two_lanes(net);
    let mut d = driver(beside, 100.0, 10.0);
    d.lane_changes.keep_right = true;
    d.lane_changes.next_change_s = 30.0;
    let behind = on(net, mine, 75.0, 4.0, 2);
    assert!(!overtake_slow_now(
        &mut d,
        7,
        net,
        &NO_ONE_PARKED,
        &[behind],
        29.0
    ));
    assert_eq!(d.lane(), beside, "settling");
    assert!(overtake_slow_now(
        &mut d,
        7,
        net,
        &NO_ONE_PARKED,
        &[behind],
        30.0
    ));
    assert_eq!(d.lane(), mine);
}

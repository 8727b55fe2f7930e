//! Roundabouts: the size of the junction round a central island, the turn a pair of arms makes
//! (by how far round the ring it goes), which lanes connect, and each connector's path: a curve
//! to the right onto the ring, counter-clockwise along it, and a curve to the right off it.
//! Entering traffic gives way to traffic on the ring: every connector of a roundabout conflicts
//! with those it shares the ring with, so a driver reserves its way round before it enters
//! (see `connectors`).

use std::f64::consts::{PI, TAU};

use super::geometry::{bezier, ccw_angle, v2};
use super::{Network, Turn};

/// Width of the circulating lane (m): wider than a road lane, for the sedan's swept path.
pub const RING_LANE_M: f64 = 5.0;
/// Hard apron between the island's kerb and the circulating lane (m).
const APRON_M: f64 = 0.5;
/// Room between the ring's outer edge and where the roads' lanes end (m): the entry and exit
/// curves.
const ENTRY_M: f64 = 6.0;
/// Largest angle along the ring taken by an entry or an exit curve.
const MAX_CURVE_RAD: f64 = 40.0 * PI / 180.0;
/// Lateral acceleration a connector's speed limit allows on the ring (m/s²).
const RING_LATERAL_MPS2: f64 = 2.5;
/// Spacing of the points along the ring (m).
const RING_STEP_M: f64 = 1.5;

/// Radius of the circulating lane's centre line (m).
pub fn ring_radius_m(island_m: f64) -> f64 {
    island_m + APRON_M + RING_LANE_M / 2.0
}

/// Outer edge of the circulating carriageway (m from the centre).
pub fn ring_outer_m(island_m: f64) -> f64 {
    island_m + APRON_M + RING_LANE_M
}

/// Junction clearance of a roundabout (m): the roads' lanes end this far from its centre.
pub fn clearance_m(island_m: f64) -> f64 {
    ring_outer_m(island_m) + ENTRY_M
}

/// The ring's outer edge from a roundabout's junction clearance (m from the centre).
pub fn ring_outer_from_clearance_m(clearance_m: f64) -> f64 {
    clearance_m - ENTRY_M
}

/// Speed limit on a roundabout's connectors (m/s): the ring's curve at a gentle lateral
/// acceleration, at most 25 km/h.
pub fn ring_speed_mps(island_m: f64) -> f64 {
    (RING_LATERAL_MPS2 * ring_radius_m(island_m))
        .sqrt()
        .min(25.0 / 3.6)
}

/// The turn from the arm pointing `from_arm` (away from the centre) to the arm pointing
/// `to_arm`, going counter-clockwise round the ring: the first quarter is right, the half
/// straight on, beyond it left; back out of the same arm a U-turn.
pub fn turn(from_arm: [f64; 2], to_arm: [f64; 2], same_road: bool) -> Turn {
    if same_road {
        return Turn::UTurn;
    }
    let span = ccw_angle(from_arm, to_arm);
    if span < 0.75 * PI {
        Turn::Right
    } else if span <= 1.25 * PI {
        Turn::Straight
    } else {
        Turn::Left
    }
}

/// The path from the end of an arriving lane at `p0` to the start of a leaving lane at `p3`
/// round the island of radius `island_m` at `centre`: full circle when both are on one arm.
pub fn path(centre: [f64; 2], island_m: f64, p0: [f64; 2], p3: [f64; 2]) -> Vec<[f64; 2]> {
    let r = ring_radius_m(island_m);
    let angle = |p: [f64; 2]| (p[1] - centre[1]).atan2(p[0] - centre[0]);
    let (a0, a3) = (angle(p0), angle(p3));
    let mut span = (a3 - a0).rem_euclid(TAU);
    // Leaving by the arm it came in on: once round.
    if span < 0.2 {
        span += TAU;
    }
    let curve = MAX_CURVE_RAD.min(span / 3.0);
    let (on, off) = (a0 + curve, a0 + span - curve);
    let ring_point = |a: f64| v2::add(centre, [r * a.cos(), r * a.sin()]);
    let tangent = |a: f64| [-a.sin(), a.cos()];
    let inbound = v2::unit(v2::sub(centre, p0));
    let outbound = v2::unit(v2::sub(p3, centre));
    let (e, x) = (ring_point(on), ring_point(off));
    let k_in = v2::dist(p0, e) / 2.6;
    let k_out = v2::dist(x, p3) / 2.6;
    let mut pts = bezier(
        p0,
        v2::add(p0, v2::scale(inbound, k_in)),
        v2::sub(e, v2::scale(tangent(on), k_in)),
        e,
        12,
    );
    let steps = ((off - on) * r / RING_STEP_M).ceil().max(1.0) as usize;
    pts.extend((1..steps).map(|i| ring_point(on + (off - on) * i as f64 / steps as f64)));
    pts.extend(bezier(
        x,
        v2::add(x, v2::scale(tangent(off), k_out)),
        v2::sub(p3, v2::scale(outbound, k_out)),
        p3,
        12,
    ));
    pts
}

impl Network {
    /// Whether node `ni` is a roundabout.
    pub fn is_roundabout(&self, ni: usize) -> bool {
        self.nodes
            .get(ni)
            .is_some_and(|n| n.spec.control == super::Control::Roundabout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_go_by_how_far_round_the_ring() {
        let (e, n, w, s) = ([1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]);
        // From the south arm: east is the first exit (right), north straight on, west left.
        assert_eq!(turn(s, e, false), Turn::Right);
        assert_eq!(turn(s, n, false), Turn::Straight);
        assert_eq!(turn(s, w, false), Turn::Left);
        assert_eq!(turn(s, s, true), Turn::UTurn);
    }

    #[test]
    fn a_path_goes_counter_clockwise_round_the_island_and_never_over_it() {
        let c = [100.0, 50.0];
        let island = 8.0;
        let reach = clearance_m(island);
        // Arriving from the south (right of the way in: east of the arm), leaving west (right
        // of the way out: south of the arm): three quarters round.
        let p0 = [c[0] + 1.75, c[1] - reach];
        let p3 = [c[0] - reach, c[1] - 1.75];
        let pts = path(c, island, p0, p3);
        assert_eq!(pts.first(), Some(&p0));
        assert_eq!(pts.last(), Some(&p3));
        let angle = |p: &[f64; 2]| (p[1] - c[1]).atan2(p[0] - c[0]);
        let mut turned = 0.0;
        for w in pts.windows(2) {
            let d = v2::dist(w[0], c);
            assert!(d > island + 1.5, "a point {d:.2} m from the centre");
            turned += (angle(&w[1]) - angle(&w[0]) + PI).rem_euclid(TAU) - PI;
        }
        // Counter-clockwise, from the south arm round past east and north to west.
        assert!(
            (turned.to_degrees() - 270.0).abs() < 15.0,
            "turned {turned}"
        );
        // Along the ring the path keeps the circulating lane's radius.
        let on_ring = pts
            .iter()
            .filter(|p| (v2::dist(**p, c) - ring_radius_m(island)).abs() < 0.05)
            .count();
        assert!(on_ring > 20, "{on_ring} points on the ring");
    }

    #[test]
    fn out_the_way_it_came_is_once_round() {
        let c = [0.0, 0.0];
        let reach = clearance_m(8.0);
        let pts = path(c, 8.0, [1.75, -reach], [-1.75, -reach]);
        let length: f64 = pts.windows(2).map(|w| v2::dist(w[0], w[1])).sum();
        assert!(length > TAU * ring_radius_m(8.0) * 0.75, "{length:.1} m");
    }
}

//! The expert's look at cross traffic that will not stop: a vehicle or bicycle heading across
//! the route into the junction ahead that could no longer stop short of it at an ordinary
//! braking (it is running its light or sign), and whose constant-velocity forecast meets the
//! ego's own on the route within [`HORIZON_S`] (PDM-Lite forecasts the other vehicles the same
//! way). The expert then holds before the junction until it has passed. And at a roundabout,
//! whether the ring is clear of the traffic the ego must give way to.

use super::{JunctionAhead, Navigation};
use crate::traffic::ActorState;
use crate::vehicle::EgoState;

/// How far ahead in time the forecasts reach (s).
const HORIZON_S: f64 = 5.0;
/// Forecast step (s).
const STEP_S: f64 = 0.25;
/// Closer than this, two forecast positions meet (m): about a car's length.
const MEET_M: f64 = 4.5;
/// A driver who means to stop brakes by the time it needs this much to stop short (m/s²).
const ORDINARY_BRAKE_MPS2: f64 = 1.8;

/// The cross-traffic actor that will run into junction `j` across the ego's path, if any.
pub(super) fn runs_into<'a>(
    actors: &'a [ActorState],
    ego: &EgoState,
    nav: &Navigation,
    j: &JunctionAhead,
) -> Option<&'a ActorState> {
    let ego_speed = ego.speed_mps.max(2.0);
    actors.iter().find(|a| {
        if !matches!(
            a.class,
            crate::kinds::ObjectClass::Vehicle | crate::kinds::ObjectClass::Bicycle
        ) || a.speed_mps < 4.0
        {
            return false;
        }
        let (s, c) = a.yaw_rad.sin_cos();
        let to_centre = [j.centre[0] - a.position_m[0], j.centre[1] - a.position_m[1]];
        let dist = to_centre[0].hypot(to_centre[1]);
        let toward = to_centre[0] * c + to_centre[1] * s > 0.7 * dist;
        let crossing = (a.yaw_rad - ego.yaw_rad).cos().abs() < 0.7;
        let to_edge = dist - j.radius_m;
        if !toward || !crossing || to_edge <= 0.0 {
            return false;
        }
        let needs = a.speed_mps * a.speed_mps / (2.0 * to_edge.max(0.5));
        if needs < ORDINARY_BRAKE_MPS2 {
            return false;
        }
        // Where they are relative to the ego at each step; between steps both move straight,
        // so the closest approach within a step is the distance from the origin to the segment
        // between its ends (sampled points alone skipped the meeting when the two closed by
        // more than `MEET_M` a step).
        let relative = |k: u32| {
            let t = f64::from(k) * STEP_S;
            let ours = nav.path.point_at(nav.progress_m + ego_speed * t);
            [
                a.position_m[0] + c * a.speed_mps * t - ours[0],
                a.position_m[1] + s * a.speed_mps * t - ours[1],
            ]
        };
        (1..=(HORIZON_S / STEP_S) as u32)
            .any(|k| distance_to_segment(relative(k - 1), relative(k)) < MEET_M)
    })
}

/// The distance from the origin to the segment from `a` to `b`.
fn distance_to_segment(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + t * d[0]).hypot(a[1] + t * d[1])
}

/// Beyond the ring's outer edge, a vehicle still counts as on it (m): half a car's width and
/// the swept corner of one entering.
const ON_RING_MARGIN_M: f64 = 2.0;
/// A vehicle on the ring up to this far round before the ego's entry is coming toward it.
const UPSTREAM_RAD: f64 = 200.0 * std::f64::consts::PI / 180.0;
/// A vehicle on the ring up to this far past the ego's entry is still in its way.
const DOWNSTREAM_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;

/// Whether the ego, about to enter roundabout `j`, has the ring clear: no vehicle or bicycle
/// moving on it between [`UPSTREAM_RAD`] before the ego's entry (coming round toward it,
/// counter-clockwise) and [`DOWNSTREAM_RAD`] past it. Those waiting to enter from other arms
/// give way to the ego as it gives way to the ring.
pub(super) fn ring_clear(actors: &[ActorState], ego: &EgoState, j: &JunctionAhead) -> bool {
    let outer = crate::town::network::roundabout::ring_outer_from_clearance_m(j.radius_m);
    let c = j.centre;
    let entry = (ego.y_m - c[1]).atan2(ego.x_m - c[0]);
    !actors.iter().any(|a| {
        if !matches!(
            a.class,
            crate::kinds::ObjectClass::Vehicle | crate::kinds::ObjectClass::Bicycle
        ) || a.speed_mps < 0.5
        {
            return false;
        }
        let d = (a.position_m[0] - c[0]).hypot(a.position_m[1] - c[1]);
        if d > outer + ON_RING_MARGIN_M {
            return false;
        }
        let at = (a.position_m[1] - c[1]).atan2(a.position_m[0] - c[0]);
        let before = (entry - at).rem_euclid(std::f64::consts::TAU);
        !(UPSTREAM_RAD..=std::f64::consts::TAU - DOWNSTREAM_RAD).contains(&before)
    })
}

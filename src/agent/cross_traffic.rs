//! Whether a junction is clear to enter from a stop, as a driver stopped at a stop sign judges
//! it from the vehicles and bicycles it sees ([`super::tracks`]): not while one moves inside
//! the junction, nor while one moving toward it would arrive within the accepted gap.

use super::tracks::Track;
use crate::kinds::ObjectClass;

/// Below this speed a vehicle counts as standing (m/s): one waiting at its own line.
const MOVING_MPS: f64 = 1.0;
/// How far beyond the junction's clearance circle a vehicle counts as inside it (m).
const INSIDE_MARGIN_M: f64 = 2.0;

/// The first vehicle that keeps a stopped car out of the junction at `centre` (clearance
/// radius `radius_m`): one moving inside it, or one closing on it that would be inside within
/// `gap_s`; with why, for the trace.
pub fn blocking_vehicle(
    tracks: &[Track],
    centre: [f64; 2],
    radius_m: f64,
    gap_s: f64,
) -> Option<String> {
    tracks.iter().find_map(|t| {
        let speed = t.speed_mps();
        if speed < MOVING_MPS || t.class == ObjectClass::Pedestrian {
            return None;
        }
        let to_centre = [centre[0] - t.at[0], centre[1] - t.at[1]];
        let distance = to_centre[0].hypot(to_centre[1]);
        let outside_m = distance - radius_m - INSIDE_MARGIN_M;
        if outside_m <= 0.0 {
            return Some(format!(
                "a vehicle moving in the junction at {speed:.1} m/s"
            ));
        }
        let closing = (t.velocity_mps[0] * to_centre[0] + t.velocity_mps[1] * to_centre[1])
            / distance.max(1e-6);
        (closing > MOVING_MPS && outside_m / closing < gap_s).then(|| {
            format!(
                "a vehicle {:.1} s from the junction at {speed:.1} m/s",
                outside_m / closing
            )
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(at: [f64; 2], v: [f64; 2]) -> Track {
        Track {
            class: ObjectClass::Vehicle,
            at,
            velocity_mps: v,
        }
    }

    #[test]
    fn a_moving_vehicle_inside_or_arriving_blocks_and_a_waiting_one_does_not() {
        let centre = [0.0, 0.0];
        let waiting = track([0.0, 9.0], [0.0, 0.3]);
        assert_eq!(blocking_vehicle(&[waiting], centre, 7.0, 3.0), None);
        let inside = track([2.0, 1.0], [-6.0, 0.0]);
        assert!(blocking_vehicle(&[waiting, inside], centre, 7.0, 3.0).is_some());
        // 30 m out (21 m from the circle) at 10 m/s toward it: 2.1 s away.
        let arriving = track([30.0, 0.0], [-10.0, 0.0]);
        assert!(blocking_vehicle(&[arriving], centre, 7.0, 3.0).is_some());
        assert_eq!(blocking_vehicle(&[arriving], centre, 7.0, 2.0), None);
        let leaving = track([30.0, 0.0], [10.0, 0.0]);
        assert_eq!(blocking_vehicle(&[leaving], centre, 7.0, 3.0), None);
    }
}

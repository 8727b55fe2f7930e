//! Roads along circular arcs (`arc_radius_m` in a town file): the points on the arc between a
//! road's two ends where its polyline bends, as if they were written as `via` points.
//!
//! The arc is the shorter one (at most a half circle) of the given radius through both ends,
//! bending left for a positive radius and right for a negative one, seen driving from the
//! road's `from` node. It is cut into as many equal pieces as fit with every chord at least
//! [`MIN_PIECE_M`] long (a road piece's minimum, with room to spare), at most [`MAX_PIECES`]:
//! the bend between two pieces is then `2 asin(MIN_PIECE_M / 2r)` or less (about 22° at
//! r = 80 m, 9° at r = 200 m), and the lanes curve through each bend on their connectors.

use thiserror::Error;

/// The shortest chord of an arc's piece (m): roads are at least 30 m long.
pub const MIN_PIECE_M: f64 = 31.0;
/// The most pieces an arc is cut into (bend nodes: one fewer).
pub const MAX_PIECES: usize = 24;
/// The smallest and largest radius an arc may have (m).
pub const RADIUS_RANGE_M: (f64, f64) = (15.0, 5000.0);

/// Why an arc cannot be drawn.
#[derive(Debug, Error, PartialEq)]
pub enum ArcError {
    /// The radius is not a number in range.
    #[error("arc_radius_m {radius_m} must be ±{} to ±{} m", RADIUS_RANGE_M.0, RADIUS_RANGE_M.1)]
    BadRadius {
        /// The radius asked for.
        radius_m: f64,
    },
    /// The ends are further apart than the arc's diameter.
    #[error(
        "the ends are {chord_m:.1} m apart: more than the diameter of an arc of radius {radius_m} m"
    )]
    TooShort {
        /// Distance between the ends (m).
        chord_m: f64,
        /// The radius asked for.
        radius_m: f64,
    },
}

/// The bend points strictly between `from` and `to` on the arc of signed radius `radius_m`
/// (empty when one piece is all that fits: a straight road; or when both ends are one point).
///
/// # Errors
/// [`ArcError`] for a radius out of range or shorter than half the distance between the ends.
pub fn bend_points(from: [f64; 2], to: [f64; 2], radius_m: f64) -> Result<Vec<[f64; 2]>, ArcError> {
    let r = radius_m.abs();
    if !(RADIUS_RANGE_M.0..=RADIUS_RANGE_M.1).contains(&r) {
        return Err(ArcError::BadRadius { radius_m });
    }
    let d = [to[0] - from[0], to[1] - from[1]];
    let chord = d[0].hypot(d[1]);
    if chord > 2.0 * r {
        return Err(ArcError::TooShort {
            chord_m: chord,
            radius_m,
        });
    }
    if chord == 0.0 {
        // No arc: the road is refused later for starting where it ends.
        return Ok(Vec::new());
    }
    let left = radius_m.signum();
    // The centre lies on the side of the chord the road bends toward.
    let along = [d[0] / chord, d[1] / chord];
    let normal = [-along[1] * left, along[0] * left];
    let h = (r * r - chord * chord / 4.0).max(0.0).sqrt();
    let centre = [
        from[0] + d[0] / 2.0 + normal[0] * h,
        from[1] + d[1] / 2.0 + normal[1] * h,
    ];
    let sweep = 2.0 * (chord / (2.0 * r)).min(1.0).asin() * left;
    let piece_angle = 2.0 * (MIN_PIECE_M / (2.0 * r)).min(1.0).asin();
    let pieces = ((sweep.abs() / piece_angle).floor() as usize).clamp(1, MAX_PIECES);
    let start = (from[1] - centre[1]).atan2(from[0] - centre[0]);
    Ok((1..pieces)
        .map(|k| {
            let a = start + sweep * k as f64 / pieces as f64;
            [centre[0] + r * a.cos(), centre[1] + r * a.sin()]
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_circle_bends_through_points_on_the_circle_with_equal_pieces() {
        // From (80, 0) to (0, 80) bending left: the centre is the origin.
        let pts = bend_points([80.0, 0.0], [0.0, 80.0], 80.0).expect("an arc");
        assert!(pts.len() >= 2, "{} bends", pts.len());
        let mut chain = vec![[80.0, 0.0]];
        chain.extend(&pts);
        chain.push([0.0, 80.0]);
        for p in &pts {
            assert!(
                (p[0].hypot(p[1]) - 80.0).abs() < 1e-9,
                "{p:?} on the circle"
            );
            assert!(p[0] > 0.0 && p[1] > 0.0, "{p:?} in the first quadrant");
        }
        let chords: Vec<f64> = chain
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .collect();
        for c in &chords {
            assert!(
                *c >= MIN_PIECE_M && (c - chords[0]).abs() < 1e-9,
                "{chords:?}"
            );
        }
    }

    #[test]
    fn a_negative_radius_bends_right_and_bad_radii_are_refused() {
        // From the origin east to (100, 0): turning right all the way, the car starts heading
        // north-east and passes north of the chord, the centre on its right (south); a left
        // bend passes south.
        let right = bend_points([0.0, 0.0], [100.0, 0.0], -60.0).expect("an arc");
        assert!(right.iter().all(|p| p[1] > 0.0), "{right:?}");
        let left = bend_points([0.0, 0.0], [100.0, 0.0], 60.0).expect("an arc");
        assert!(left.iter().all(|p| p[1] < 0.0), "{left:?}");
        // Every bend point is on its circle: centre (50, ∓h) below or above the chord.
        let h = (60.0f64.powi(2) - 50.0f64.powi(2)).sqrt();
        for p in right.iter().chain(&left) {
            let centre_y = if p[1] > 0.0 { -h } else { h };
            assert!(
                ((p[0] - 50.0).hypot(p[1] - centre_y) - 60.0).abs() < 1e-9,
                "{p:?}"
            );
        }
        assert!(matches!(
            bend_points([0.0, 0.0], [100.0, 0.0], 40.0),
            Err(ArcError::TooShort { .. })
        ));
        for bad in [f64::NAN, 5.0, -1.0e6, f64::INFINITY] {
            assert!(matches!(
                bend_points([0.0, 0.0], [20.0, 0.0], bad),
                Err(ArcError::BadRadius { .. })
            ));
        }
        // A gentle arc over a short distance is one straight piece.
        assert!(
            bend_points([0.0, 0.0], [40.0, 0.0], 3000.0)
                .expect("ok")
                .is_empty()
        );
    }
}

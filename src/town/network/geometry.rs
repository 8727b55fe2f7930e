//! Plane geometry of the network: 2-D vector helpers, lane and parking offsets from the road's
//! centre line, the sidewalk corner between two arms of a junction, sampled lines, the
//! turnaround loop of a dead end and the cubic curves of junction connectors.

use super::{
    BIKE_LANE_M, LaneKind, Network, PARKING_M, Road, TURNAROUND_RADIUS_M, TURNAROUND_REACH_M,
};

/// 2-D vector helpers.
pub(crate) mod v2 {
    pub fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] + b[0], a[1] + b[1]]
    }
    pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] - b[0], a[1] - b[1]]
    }
    pub fn scale(a: [f64; 2], k: f64) -> [f64; 2] {
        [a[0] * k, a[1] * k]
    }
    pub fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * b[0] + a[1] * b[1]
    }
    pub fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * b[1] - a[1] * b[0]
    }
    pub fn norm(a: [f64; 2]) -> f64 {
        dot(a, a).sqrt()
    }
    pub fn unit(a: [f64; 2]) -> [f64; 2] {
        let n = norm(a).max(1e-12);
        [a[0] / n, a[1] / n]
    }
    /// The right-hand normal of a direction.
    pub fn right(a: [f64; 2]) -> [f64; 2] {
        [a[1], -a[0]]
    }
    pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        norm(sub(a, b))
    }
    /// Whether segments ab and cd cross (proper intersection).
    pub fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
        let d1 = cross(sub(b, a), sub(c, a));
        let d2 = cross(sub(b, a), sub(d, a));
        let d3 = cross(sub(d, c), sub(a, c));
        let d4 = cross(sub(d, c), sub(b, c));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    }
}

/// A sidewalk corner: the two sidewalk centre points at the junction's edge and the points the
/// sidewalk passes between them (none where it goes straight across an inside corner).
pub type SidewalkCorner = ([f64; 2], [f64; 2], Vec<[f64; 2]>);

/// The counter-clockwise angle from direction `a` to direction `b`, in 0..2π.
pub fn ccw_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    v2::cross(a, b)
        .atan2(v2::dot(a, b))
        .rem_euclid(std::f64::consts::TAU)
}

/// The sidewalk corner between arm `a` (its left side) and the next arm counter-clockwise
/// `b` (its right side) at a node: the two sidewalk centre points at the junction's edge and,
/// for an outside corner (more than 180°), the point where the two sidewalks meet behind it;
/// round a roundabout, points on the circle through them every 15° at most.
pub fn sidewalk_corner(net: &Network, node: usize, i: usize) -> Option<SidewalkCorner> {
    let n = &net.nodes[node];
    if n.arms.len() < 2 {
        return None;
    }
    let (ra, ua) = n.arms[i];
    let (rb, ub) = n.arms[(i + 1) % n.arms.len()];
    let (a, b) = (&net.roads[ra], &net.roads[rb]);
    if a.spec.sidewalk_m <= 0.0 || b.spec.sidewalk_m <= 0.0 {
        return None;
    }
    let la = [-ua[1], ua[0]];
    let pa = v2::add(
        v2::add(n.spec.at, v2::scale(ua, n.radius_m)),
        v2::scale(la, a.half_width_m + a.spec.sidewalk_m / 2.0),
    );
    let pb = v2::add(
        v2::add(n.spec.at, v2::scale(ub, n.radius_m)),
        v2::scale(v2::right(ub), b.half_width_m + b.spec.sidewalk_m / 2.0),
    );
    if n.spec.control == super::Control::Roundabout {
        return Some((pa, pb, around(n.spec.at, pa, pb)));
    }
    if ccw_angle(ua, ub) <= std::f64::consts::PI {
        return Some((pa, pb, vec![]));
    }
    let denom = v2::cross(ua, ub);
    let outer = if denom.abs() < 1e-6 {
        vec![]
    } else {
        let t = v2::cross(v2::sub(pb, pa), ub) / denom;
        vec![v2::add(pa, v2::scale(ua, t))]
    };
    Some((pa, pb, outer))
}

/// `n` points evenly round the circle of radius `r` about `centre`, counter-clockwise from
/// its east.
pub fn circle(centre: [f64; 2], r: f64, n: u32) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / f64::from(n);
            [centre[0] + r * a.cos(), centre[1] + r * a.sin()]
        })
        .collect()
}

/// Points strictly between `a` and `b` on the circle about `centre` through `a`, going
/// counter-clockwise, at most 15° apart.
fn around(centre: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Vec<[f64; 2]> {
    let r = v2::dist(a, centre);
    let angle = |p: [f64; 2]| (p[1] - centre[1]).atan2(p[0] - centre[0]);
    let a0 = angle(a);
    let span = (angle(b) - a0).rem_euclid(std::f64::consts::TAU);
    let steps = (span / 15f64.to_radians()).ceil().max(1.0) as usize;
    (1..steps)
        .map(|k| {
            let t = a0 + span * k as f64 / steps as f64;
            v2::add(centre, [r * t.cos(), r * t.sin()])
        })
        .collect()
}

/// Offset of a lane's centre to the right of the road centre line (m).
pub fn lane_offset_m(road: &Road, lane_width_m: f64, kind: LaneKind, index: u32) -> f64 {
    let k = f64::from(road.spec.lanes_per_direction);
    match kind {
        LaneKind::Bike => k * lane_width_m + BIKE_LANE_M / 2.0,
        _ => (k - f64::from(index) - 0.5) * lane_width_m,
    }
}

/// Offset of the parking strip's centre to the right of the centre line (m).
pub fn parking_offset_m(road: &Road, lane_width_m: f64) -> f64 {
    let bike = if road.spec.bike_lane {
        BIKE_LANE_M
    } else {
        0.0
    };
    f64::from(road.spec.lanes_per_direction) * lane_width_m + bike + PARKING_M / 2.0
}

pub(super) fn sample_line(a: [f64; 2], b: [f64; 2], spacing: f64) -> Vec<[f64; 2]> {
    let n = (v2::dist(a, b) / spacing).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| v2::add(a, v2::scale(v2::sub(b, a), i as f64 / n as f64)))
        .collect()
}

/// The path of a dead end's turnaround ("lollipop"): from the arriving lane's end `a`, swerve
/// out to a loop of [`TURNAROUND_RADIUS_M`] centred [`TURNAROUND_REACH_M`] beyond the road's
/// end on its centre line, go round it, and swerve back to the leaving lane's start `b`.
pub fn turnaround(a: [f64; 2], b: [f64; 2], dir: [f64; 2]) -> Vec<[f64; 2]> {
    let centre_line = v2::scale(v2::add(a, b), 0.5);
    let left = [-dir[1], dir[0]];
    let r = TURNAROUND_RADIUS_M;
    let c = v2::add(centre_line, v2::scale(dir, TURNAROUND_REACH_M));
    let bottom = v2::sub(c, v2::scale(left, r));
    let top = v2::add(c, v2::scale(left, r));
    let k = TURNAROUND_REACH_M / 2.5;
    let mut pts = bezier(
        a,
        v2::add(a, v2::scale(dir, k)),
        v2::sub(bottom, v2::scale(dir, k)),
        bottom,
        12,
    );
    for i in 1..24 {
        let t = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(i) / 24.0;
        pts.push(v2::add(
            c,
            v2::add(v2::scale(dir, r * t.cos()), v2::scale(left, r * t.sin())),
        ));
    }
    pts.extend(bezier(
        top,
        v2::sub(top, v2::scale(dir, k)),
        v2::add(b, v2::scale(dir, k)),
        b,
        12,
    ));
    pts
}

pub(super) fn bezier(
    p0: [f64; 2],
    p1: [f64; 2],
    p2: [f64; 2],
    p3: [f64; 2],
    n: usize,
) -> Vec<[f64; 2]> {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let u = 1.0 - t;
            let w = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            [
                w[0] * p0[0] + w[1] * p1[0] + w[2] * p2[0] + w[3] * p3[0],
                w[0] * p0[1] + w[1] * p1[1] + w[2] * p2[1] + w[3] * p3[1],
            ]
        })
        .collect()
}

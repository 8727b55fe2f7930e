//! The paved surfaces of a town as three meshes: the road (carriageways, turnaround bulbs at
//! dead ends, junction areas), the bike lanes and the sidewalks (along the roads, and the
//! corner pads or walkways around each junction, a roundabout's island).

use crate::sim::mesh::TriMesh;
use crate::town::Control;
use crate::town::network::{
    BIKE_LANE_M, LaneKind, Network, circle, lane_offset_m, sidewalk_corner, v2,
};

/// The road, bike-lane and sidewalk meshes.
pub(super) fn surfaces(net: &Network) -> (TriMesh, TriMesh, TriMesh) {
    let mut road = TriMesh::new();
    let mut bike = TriMesh::new();
    let mut sidewalk = TriMesh::new();
    along_roads(net, &mut road, &mut bike, &mut sidewalk);
    turnarounds(net, &mut road);
    junctions(net, &mut road, &mut sidewalk);
    (road, bike, sidewalk)
}

/// Each road's carriageway between its junction clearances; its bike lanes and sidewalks.
fn along_roads(net: &Network, road: &mut TriMesh, bike: &mut TriMesh, sidewalk: &mut TriMesh) {
    for r in &net.roads {
        let a = net.nodes[r.spec.from].spec.at;
        let b = net.nodes[r.spec.to].spec.at;
        let s0 = v2::add(a, v2::scale(r.dir, r.clear_from_m));
        let s1 = v2::sub(b, v2::scale(r.dir, r.clear_to_m));
        road.add_strip(s0, s1, r.half_width_m, -0.03, 0.0, 0.0);
        for forward in [true, false] {
            let dir = if forward {
                r.dir
            } else {
                v2::scale(r.dir, -1.0)
            };
            let (p0, p1) = if forward { (s0, s1) } else { (s1, s0) };
            let right = v2::right(dir);
            if r.spec.bike_lane {
                let off = v2::scale(right, lane_offset_m(r, net.lane_width_m, LaneKind::Bike, 0));
                bike.add_strip(
                    v2::add(p0, off),
                    v2::add(p1, off),
                    BIKE_LANE_M / 2.0 - 0.1,
                    -0.03,
                    0.001,
                    0.0,
                );
            }
            // Sidewalk on this side.
            if r.spec.sidewalk_m > 0.0 {
                let off = v2::scale(right, r.half_width_m + r.spec.sidewalk_m / 2.0);
                sidewalk.add_strip(
                    v2::add(p0, off),
                    v2::add(p1, off),
                    r.spec.sidewalk_m / 2.0,
                    -0.03,
                    0.15,
                    0.0,
                );
            }
        }
    }
}

/// Turnaround bulbs at dead ends.
fn turnarounds(net: &Network, road: &mut TriMesh) {
    for n in &net.nodes {
        let [(ri, out)] = n.arms.as_slice() else {
            continue;
        };
        let beyond = v2::scale(*out, -1.0);
        let hw = net.roads[*ri].half_width_m;
        let c = v2::add(
            n.spec.at,
            v2::scale(beyond, crate::town::network::TURNAROUND_REACH_M),
        );
        let r = crate::town::network::TURNAROUND_RADIUS_M + 2.5;
        road.add_strip(n.spec.at, c, hw.max(r * 0.8), -0.03, 0.0, 0.0);
        road.add_polygon_slab(&circle(c, r, 24), -0.03, 0.0);
    }
}

/// Junction areas: each arm's mouth and a square over the middle; then the corners.
fn junctions(net: &Network, road: &mut TriMesh, sidewalk: &mut TriMesh) {
    for (ni, n) in net.nodes.iter().enumerate() {
        if n.arms.len() < 2 {
            continue;
        }
        let c = n.spec.at;
        for (ri, out) in &n.arms {
            let r = &net.roads[*ri];
            road.add_strip(
                c,
                v2::add(c, v2::scale(*out, n.radius_m + 0.05)),
                r.half_width_m,
                -0.03,
                0.0,
                0.0,
            );
        }
        let max_half = n
            .arms
            .iter()
            .map(|(r, _)| net.roads[*r].half_width_m)
            .fold(0.0, f64::max);
        let d0 = n.arms[0].1;
        let d1 = [-d0[1], d0[0]];
        let h = max_half.max(n.radius_m - 1.5);
        let sq = [
            v2::add(c, v2::add(v2::scale(d0, -h), v2::scale(d1, -h))),
            v2::add(c, v2::add(v2::scale(d0, h), v2::scale(d1, -h))),
            v2::add(c, v2::add(v2::scale(d0, h), v2::scale(d1, h))),
            v2::add(c, v2::add(v2::scale(d0, -h), v2::scale(d1, h))),
        ];
        road.add_polygon_slab(&sq, -0.03, 0.0);
        if n.spec.control == Control::Roundabout {
            // The central island, kerbed like a sidewalk.
            sidewalk.add_polygon_slab(&circle(c, n.spec.island_radius_m, 32), -0.03, 0.15);
        }
        corners(net, ni, sidewalk);
    }
}

/// Corner pads between angularly adjacent arms of node `ni`; an outside corner gets a walkway
/// around the junction square instead.
fn corners(net: &Network, ni: usize, sidewalk: &mut TriMesh) {
    let n = &net.nodes[ni];
    let c = n.spec.at;
    for i in 0..n.arms.len() {
        let (ra, ua) = n.arms[i];
        let (rb, ub) = n.arms[(i + 1) % n.arms.len()];
        let (a, b) = (&net.roads[ra], &net.roads[rb]);
        let Some((pa, pb, between)) = sidewalk_corner(net, ni, i) else {
            continue;
        };
        if !between.is_empty() || n.spec.control == Control::Roundabout {
            let w = a.spec.sidewalk_m.min(b.spec.sidewalk_m);
            let mut points = vec![pa];
            points.extend(between);
            points.push(pb);
            for s in points.windows(2) {
                sidewalk.add_strip(s[0], s[1], w / 2.0, -0.03, 0.15, w / 2.0);
            }
            continue;
        }
        // Left of arm a (toward arm b, counter-clockwise) and right of arm b.
        let la = [-ua[1], ua[0]];
        let rb_n = v2::right(ub);
        let (ha, hb) = (a.half_width_m, b.half_width_m);
        let (wa, wb) = (a.spec.sidewalk_m, b.spec.sidewalk_m);
        let pa_in = v2::add(v2::add(c, v2::scale(ua, n.radius_m)), v2::scale(la, ha));
        let pa_out = v2::add(
            v2::add(c, v2::scale(ua, n.radius_m)),
            v2::scale(la, ha + wa),
        );
        let pb_in = v2::add(v2::add(c, v2::scale(ub, n.radius_m)), v2::scale(rb_n, hb));
        let pb_out = v2::add(
            v2::add(c, v2::scale(ub, n.radius_m)),
            v2::scale(rb_n, hb + wb),
        );
        let Some(kerb) = line_intersection(pa_in, ua, pb_in, ub) else {
            continue;
        };
        let Some(outer) = line_intersection(pa_out, ua, pb_out, ub) else {
            continue;
        };
        // Two quads: along arm a, and along arm b, meeting at the kerb–outer diagonal.
        let quad_a = [kerb, pa_in, pa_out, outer];
        let quad_b = [kerb, outer, pb_out, pb_in];
        for q in [quad_a, quad_b] {
            let q = if signed_area(&q) < 0.0 {
                [q[0], q[3], q[2], q[1]]
            } else {
                q
            };
            sidewalk.add_polygon_slab(&q, -0.03, 0.15);
        }
    }
}

fn line_intersection(p: [f64; 2], u: [f64; 2], q: [f64; 2], w: [f64; 2]) -> Option<[f64; 2]> {
    let denom = v2::cross(u, w);
    if denom.abs() < 1e-6 {
        return None;
    }
    let t = v2::cross(v2::sub(q, p), w) / denom;
    Some(v2::add(p, v2::scale(u, t)))
}

fn signed_area(q: &[[f64; 2]; 4]) -> f64 {
    (0..4).map(|i| v2::cross(q[i], q[(i + 1) % 4])).sum::<f64>() / 2.0
}

//! Seeded scenery along a town's roads: buildings set back behind the sidewalks, street trees
//! at the kerb, parked cars in the parking strips. Nothing is placed on a carriageway, a
//! sidewalk, a junction or a crosswalk, and buildings never overlap. Same seed, same town.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::network::{Network, PARKING_M, parking_offset_m, v2};
use super::spec::ScenerySpec;

/// A box building.
#[derive(Debug, Clone, PartialEq)]
pub struct Building {
    /// Footprint centre.
    pub centre: [f64; 2],
    /// Half extents along its own x (road direction) and y.
    pub half: [f64; 2],
    /// Heading of its x axis (rad).
    pub yaw_rad: f64,
    /// Height (m).
    pub height_m: f64,
    /// Material index into the building palette.
    pub material: usize,
}

/// All generated scenery.
#[derive(Debug, Clone, Default)]
pub struct Scenery {
    /// Buildings.
    pub buildings: Vec<Building>,
    /// Tree positions.
    pub trees: Vec<[f64; 2]>,
    /// Parked cars: centre and heading.
    pub parked_cars: Vec<([f64; 2], f64)>,
}

/// Distance from `p` to segment `a`–`b`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = v2::sub(b, a);
    let t = (v2::dot(v2::sub(p, a), ab) / v2::dot(ab, ab).max(1e-12)).clamp(0.0, 1.0);
    v2::dist(p, v2::add(a, v2::scale(ab, t)))
}

/// Whether `p` is on a road corridor (carriageway plus sidewalk plus `margin`).
fn on_corridor(net: &Network, p: [f64; 2], margin: f64) -> bool {
    net.roads.iter().any(|r| {
        let a = net.nodes[r.spec.from].spec.at;
        let b = net.nodes[r.spec.to].spec.at;
        segment_distance(p, a, b) < r.half_width_m + r.spec.sidewalk_m + margin
    }) || net.nodes.iter().any(|n| {
        if let [(_, out)] = n.arms.as_slice() {
            // A dead end's turnaround bulb.
            let c = v2::sub(
                n.spec.at,
                v2::scale(*out, crate::town::network::TURNAROUND_REACH_M),
            );
            v2::dist(p, c) < crate::town::network::TURNAROUND_RADIUS_M + 4.0 + margin
        } else {
            v2::dist(p, n.spec.at) < n.radius_m + margin
        }
    })
}

fn near_crosswalk(net: &Network, p: [f64; 2], clearance: f64) -> bool {
    net.crosswalks
        .iter()
        .any(|c| v2::dist(p, c.centre) < c.half_length_m + clearance)
}

/// Corners of an oriented rectangle.
fn corners(b: &Building) -> [[f64; 2]; 4] {
    let (s, c) = b.yaw_rad.sin_cos();
    let ax = [c * b.half[0], s * b.half[0]];
    let ay = [-s * b.half[1], c * b.half[1]];
    [
        v2::add(v2::add(b.centre, ax), ay),
        v2::add(v2::sub(b.centre, ax), ay),
        v2::sub(v2::sub(b.centre, ax), ay),
        v2::sub(v2::add(b.centre, ax), ay),
    ]
}

/// Separating-axis overlap test of two oriented rectangles, with a gap.
fn overlaps(a: &Building, b: &Building, gap: f64) -> bool {
    let ca = corners(a);
    let cb = corners(b);
    for rect in [&ca, &cb] {
        for i in 0..2 {
            let edge = v2::unit(v2::sub(rect[i + 1], rect[i]));
            let axis = [-edge[1], edge[0]];
            let project = |pts: &[[f64; 2]; 4]| {
                let ds = pts.map(|p| v2::dot(p, axis));
                (
                    ds.iter().copied().fold(f64::INFINITY, f64::min),
                    ds.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            };
            let (amin, amax) = project(&ca);
            let (bmin, bmax) = project(&cb);
            if amax + gap < bmin || bmax + gap < amin {
                return false;
            }
        }
    }
    true
}

/// Generates the scenery of a network.
pub fn generate(net: &Network, spec: &ScenerySpec, palette_len: usize) -> Scenery {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut out = Scenery::default();
    let uniform = |rng: &mut ChaCha8Rng, r: [f64; 2]| {
        if r[1] > r[0] {
            rng.random_range(r[0]..r[1])
        } else {
            r[0]
        }
    };
    for road in &net.roads {
        let a = net.nodes[road.spec.from].spec.at;
        let yaw = road.dir[1].atan2(road.dir[0]);
        for side in [1.0, -1.0] {
            // side = +1: right of the road direction.
            let normal = v2::scale(v2::right(road.dir), side);
            let kerb = road.half_width_m + road.spec.sidewalk_m;
            // Buildings.
            let mut s = road.clear_from_m + uniform(&mut rng, spec.building_gap_m);
            while s < road.length_m - road.clear_to_m {
                let frontage = uniform(&mut rng, spec.building_frontage_m);
                let depth = uniform(&mut rng, spec.building_depth_m);
                let centre = v2::add(
                    v2::add(a, v2::scale(road.dir, s + frontage / 2.0)),
                    v2::scale(normal, kerb + spec.building_setback_m + depth / 2.0),
                );
                let b = Building {
                    centre,
                    half: [frontage / 2.0, depth / 2.0],
                    yaw_rad: yaw,
                    height_m: uniform(&mut rng, spec.building_height_m),
                    material: rng.random_range(0..palette_len.max(1)),
                };
                let pts = corners(&b);
                let mids: Vec<[f64; 2]> = (0..4)
                    .map(|i| v2::scale(v2::add(pts[i], pts[(i + 1) % 4]), 0.5))
                    .collect();
                let clear = pts
                    .iter()
                    .chain(mids.iter())
                    .chain(std::iter::once(&centre))
                    .all(|p| !on_corridor(net, *p, 0.5));
                if clear && out.buildings.iter().all(|o| !overlaps(o, &b, 1.0)) {
                    out.buildings.push(b);
                }
                s += frontage + uniform(&mut rng, spec.building_gap_m);
            }
            // Street trees at the kerb edge of the sidewalk.
            if spec.tree_spacing_m > 0.0 && road.spec.sidewalk_m >= 2.0 {
                let mut s = road.clear_from_m + spec.tree_spacing_m / 2.0;
                while s < road.length_m - road.clear_to_m - 3.0 {
                    let p = v2::add(
                        v2::add(a, v2::scale(road.dir, s)),
                        v2::scale(normal, road.half_width_m + 0.6),
                    );
                    if !near_crosswalk(net, p, 4.0) && rng.random_bool(0.8) {
                        out.trees.push(p);
                    }
                    s += spec.tree_spacing_m;
                }
            }
            // Parked cars in the parking strip.
            if road.spec.parking && spec.parked_car_spacing_m > 0.0 {
                let offset = parking_offset_m(road, net.lane_width_m);
                let heading = if side > 0.0 {
                    yaw
                } else {
                    yaw + std::f64::consts::PI
                };
                let mut s = road.clear_from_m + 8.0;
                while s < road.length_m - road.clear_to_m - 8.0 {
                    let p = v2::add(
                        v2::add(a, v2::scale(road.dir, s)),
                        v2::scale(normal, offset),
                    );
                    if !near_crosswalk(net, p, 6.0)
                        && rng.random_bool(spec.parked_car_probability.clamp(0.0, 1.0))
                    {
                        out.parked_cars.push((p, heading));
                    }
                    s += spec.parked_car_spacing_m.max(PARKING_M * 2.5);
                }
            }
        }
    }
    out
}

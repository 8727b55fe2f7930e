//! Triangle meshes for flat world features (road surfaces, lane markings): many thin slabs in
//! one MJCF `<mesh>` asset, so a road of hundreds of segments is one geom. Geom count is what
//! MuJoCo's per-step kinematics and the renderer's draw calls scale with. Also cylinders with
//! MuJoCo's outline but tessellated along their length and across their caps only as finely
//! as their look needs (signal poles and lamps, bicycle wheels), with their own normals:
//! MuJoCo's built-in cylinder has 16 stacks and 16 cap rings, and these were a quarter of a
//! town frame's vertex work on a software rasteriser. Capsules likewise (people): MuJoCo's
//! end caps, a side of few stacks. Ellipsoids (tree crowns, heads) as MuJoCo tessellates its
//! sphere, or coarser for far away ([`super::lod`]).

use std::fmt::Write as _;

/// A triangle mesh in world coordinates.
#[derive(Debug, Clone, Default)]
pub struct TriMesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    /// One normal per vertex, or none (MuJoCo then computes them).
    normals: Vec<[f64; 3]>,
}

impl TriMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.faces.len()
    }

    /// A closed slab over the quadrilateral `corners` (counter-clockwise seen from above),
    /// without normals (not to be added to a [`TriMesh::cylinder`]),
    /// from `bottom_z` to `top_z`.
    pub fn add_slab(&mut self, corners: [[f64; 2]; 4], bottom_z: f64, top_z: f64) {
        let base = self.vertices.len() as u32;
        for z in [bottom_z, top_z] {
            for c in corners {
                self.vertices.push([c[0], c[1], z]);
            }
        }
        let (b, t) = (base, base + 4);
        // Top (normal up) and bottom (normal down).
        self.faces.extend([[t, t + 1, t + 2], [t, t + 2, t + 3]]);
        self.faces.extend([[b, b + 2, b + 1], [b, b + 3, b + 2]]);
        // Sides, outward for a counter-clockwise outline.
        for i in 0..4 {
            let j = (i + 1) % 4;
            self.faces
                .extend([[b + i, b + j, t + j], [b + i, t + j, t + i]]);
        }
    }

    /// A closed slab over a convex polygon (counter-clockwise seen from above).
    pub fn add_polygon_slab(&mut self, outline: &[[f64; 2]], bottom_z: f64, top_z: f64) {
        let n = outline.len();
        if n < 3 {
            return;
        }
        let base = self.vertices.len() as u32;
        for z in [bottom_z, top_z] {
            for c in outline {
                self.vertices.push([c[0], c[1], z]);
            }
        }
        let (b, t) = (base, base + n as u32);
        for i in 1..n as u32 - 1 {
            self.faces.push([t, t + i, t + i + 1]);
            self.faces.push([b, b + i + 1, b + i]);
        }
        for i in 0..n as u32 {
            let j = (i + 1) % n as u32;
            self.faces
                .extend([[b + i, b + j, t + j], [b + i, t + j, t + i]]);
        }
    }

    /// A slab along the segment `a`→`b`, `half_width` to each side, extended by `overlap`
    /// at both ends so consecutive segments meet without gaps.
    pub fn add_strip(
        &mut self,
        a: [f64; 2],
        b: [f64; 2],
        half_width: f64,
        bottom_z: f64,
        top_z: f64,
        overlap: f64,
    ) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 1e-9 {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let (nx, ny) = (-uy * half_width, ux * half_width);
        let a = [a[0] - ux * overlap, a[1] - uy * overlap];
        let b = [b[0] + ux * overlap, b[1] + uy * overlap];
        self.add_slab(
            [
                [a[0] - nx, a[1] - ny],
                [b[0] - nx, b[1] - ny],
                [b[0] + nx, b[1] + ny],
                [a[0] + nx, a[1] + ny],
            ],
            bottom_z,
            top_z,
        );
    }

    /// A closed cylinder about the z axis, centred on the origin: `slices` around (vertex 0 on
    /// +x, as MuJoCo's own cylinder, so the outline is the same at the same slice count),
    /// `stacks` along the side and `rings` across each cap. The side has radial normals (it
    /// shades round), the caps axial ones (flat). Per-vertex lighting from spot lights is as
    /// smooth as the stacks and rings are fine.
    pub fn cylinder(radius: f64, half_height: f64, slices: u32, stacks: u32, rings: u32) -> Self {
        let (slices, stacks, rings) = (slices.max(3), stacks.max(1), rings.max(1));
        let mut m = Self::new();
        let angle = |k: u32| f64::from(k % slices) / f64::from(slices) * std::f64::consts::TAU;
        // Side: a column of stacks + 1 vertices per slice.
        let column = stacks + 1;
        for k in 0..slices {
            let (c, s) = (angle(k).cos(), angle(k).sin());
            for r in 0..column {
                let z = half_height * (2.0 * f64::from(r) / f64::from(stacks) - 1.0);
                m.vertices.push([radius * c, radius * s, z]);
                m.normals.push([c, s, 0.0]);
            }
        }
        for k in 0..slices {
            let j = (k + 1) % slices;
            for r in 0..stacks {
                let (b0, t0) = (k * column + r, k * column + r + 1);
                let (b1, t1) = (j * column + r, j * column + r + 1);
                m.faces.extend([[b0, b1, t1], [b0, t1, t0]]);
            }
        }
        // Caps: a centre and `rings` rings of `slices` vertices, wound to face outward.
        for up in [false, true] {
            let (z, nz) = if up {
                (half_height, 1.0)
            } else {
                (-half_height, -1.0)
            };
            let centre = m.vertices.len() as u32;
            m.vertices.push([0.0, 0.0, z]);
            m.normals.push([0.0, 0.0, nz]);
            for q in 1..=rings {
                let rr = radius * f64::from(q) / f64::from(rings);
                for k in 0..slices {
                    m.vertices
                        .push([rr * angle(k).cos(), rr * angle(k).sin(), z]);
                    m.normals.push([0.0, 0.0, nz]);
                }
            }
            let at = |q: u32, k: u32| {
                if q == 0 {
                    centre
                } else {
                    centre + 1 + (q - 1) * slices + k % slices
                }
            };
            let mut triangle = |a: u32, b: u32, c: u32| {
                m.faces.push(if up { [a, b, c] } else { [a, c, b] });
            };
            for k in 0..slices {
                triangle(centre, at(1, k), at(1, k + 1));
            }
            for q in 1..rings {
                for k in 0..slices {
                    triangle(at(q, k), at(q + 1, k), at(q + 1, k + 1));
                    triangle(at(q, k), at(q + 1, k + 1), at(q, k + 1));
                }
            }
        }
        m
    }

    /// A capsule about the z axis, centred on the origin, with MuJoCo's own outline at
    /// `slices` around and `cap_stacks` per end cap (MuJoCo's are half its sphere stacks: 8 by
    /// default), so its silhouette is the same as the built-in capsule's; but with only
    /// `side_stacks` along the straight side, where MuJoCo draws its full 16. Vertex 0 is on
    /// +x and the end caps' rings stand at the same elevations as MuJoCo's, with a fan to each
    /// pole; normals are the sphere's and the side's. Without `top_cap` the upper end is left
    /// open, for a capsule whose top lies inside another shape (a pedestrian's legs inside the
    /// torso), where it is never seen.
    pub fn capsule(
        radius: f64,
        half_length: f64,
        slices: u32,
        cap_stacks: u32,
        side_stacks: u32,
        top_cap: bool,
    ) -> Self {
        let (slices, cap_stacks) = (slices.max(3), cap_stacks.max(1));
        let mut m = Self::new();
        let azimuth = |k: u32| f64::from(k % slices) / f64::from(slices) * std::f64::consts::TAU;
        // The side: an open cylinder.
        let column = side_stacks.max(1) + 1;
        for k in 0..slices {
            let (c, s) = (azimuth(k).cos(), azimuth(k).sin());
            for r in 0..column {
                let z = half_length * (2.0 * f64::from(r) / f64::from(column - 1) - 1.0);
                m.vertices.push([radius * c, radius * s, z]);
                m.normals.push([c, s, 0.0]);
            }
        }
        for k in 0..slices {
            let j = (k + 1) % slices;
            for r in 0..column - 1 {
                let (b0, t0) = (k * column + r, k * column + r + 1);
                let (b1, t1) = (j * column + r, j * column + r + 1);
                m.faces.extend([[b0, b1, t1], [b0, t1, t0]]);
            }
        }
        let signs: &[f64] = if top_cap { &[1.0, -1.0] } else { &[-1.0] };
        for &sign in signs {
            m.add_cap(sign, half_length, [radius; 3], slices, cap_stacks);
        }
        m
    }

    /// An ellipsoid centred on the origin with semi-axes `radii`, drawn as MuJoCo draws its
    /// sphere scaled to them: `slices` around, `half_stacks` rings from the equator to each
    /// pole (MuJoCo's are half its sphere stacks: 8 by default), vertex 0 on +x, normals the
    /// ellipsoid's.
    pub fn ellipsoid(radii: [f64; 3], slices: u32, half_stacks: u32) -> Self {
        let (slices, half_stacks) = (slices.max(3), half_stacks.max(1));
        let mut m = Self::new();
        for sign in [1.0, -1.0] {
            m.add_cap(sign, 0.0, radii, slices, half_stacks);
        }
        m
    }

    /// A half-ellipsoid end cap on the `sign` side (+1 up, −1 down), its equator at
    /// `sign × offset_z`: rings at elevations π/2 · i / `cap_stacks` for i < `cap_stacks`,
    /// then a fan to the pole. Normals are the ellipsoid's.
    fn add_cap(&mut self, sign: f64, offset_z: f64, radii: [f64; 3], slices: u32, cap_stacks: u32) {
        let azimuth = |k: u32| f64::from(k % slices) / f64::from(slices) * std::f64::consts::TAU;
        let normal = |u: [f64; 3]| {
            let n = [u[0] / radii[0], u[1] / radii[1], u[2] / radii[2]];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n.map(|v| v / len)
        };
        let first = self.vertices.len() as u32;
        for i in 0..cap_stacks {
            let el = sign * std::f64::consts::FRAC_PI_2 * f64::from(i) / f64::from(cap_stacks);
            for k in 0..slices {
                let (c, s) = (azimuth(k).cos(), azimuth(k).sin());
                let u = [c * el.cos(), s * el.cos(), el.sin()];
                self.vertices.push([
                    radii[0] * u[0],
                    radii[1] * u[1],
                    sign * offset_z + radii[2] * u[2],
                ]);
                self.normals.push(normal(u));
            }
        }
        let pole = self.vertices.len() as u32;
        self.vertices.push([0.0, 0.0, sign * (offset_z + radii[2])]);
        self.normals.push([0.0, 0.0, sign]);
        let at = |i: u32, k: u32| first + i * slices + k % slices;
        let faces = &mut self.faces;
        let mut triangle = |a: u32, b: u32, c: u32| {
            faces.push(if sign > 0.0 { [a, b, c] } else { [a, c, b] });
        };
        for i in 0..cap_stacks - 1 {
            for k in 0..slices {
                triangle(at(i, k), at(i, k + 1), at(i + 1, k + 1));
                triangle(at(i, k), at(i + 1, k + 1), at(i + 1, k));
            }
        }
        for k in 0..slices {
            triangle(at(cap_stacks - 1, k), at(cap_stacks - 1, k + 1), pole);
        }
    }

    /// Each face's centroid.
    #[cfg(test)]
    pub(crate) fn face_centroids(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        self.faces.iter().map(|t| {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
        })
    }

    /// The `<mesh>` asset element. `inertia="shell"` keeps MuJoCo's compiler content with
    /// thin, possibly overlapping slabs; these meshes are visual (world body, no collisions).
    pub fn to_mjcf_asset(&self, name: &str) -> String {
        let mut v = String::with_capacity(self.vertices.len() * 30);
        for p in &self.vertices {
            let _ = write!(v, "{:.4} {:.4} {:.4} ", p[0], p[1], p[2]);
        }
        let mut f = String::with_capacity(self.faces.len() * 15);
        for t in &self.faces {
            let _ = write!(f, "{} {} {} ", t[0], t[1], t[2]);
        }
        let mut n = String::new();
        if self.normals.len() == self.vertices.len() {
            n.push_str(r#" normal=""#);
            for p in &self.normals {
                let _ = write!(n, "{:.5} {:.5} {:.5} ", p[0], p[1], p[2]);
            }
            n.truncate(n.trim_end().len());
            n.push('"');
        }
        format!(
            r#"    <mesh name="{name}" inertia="shell" vertex="{}"{n} face="{}"/>"#,
            v.trim_end(),
            f.trim_end()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume from the divergence theorem: positive for outward-facing triangles.
    fn signed_volume(m: &TriMesh) -> f64 {
        m.faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    #[test]
    fn a_slab_is_closed_with_outward_faces() {
        let mut m = TriMesh::new();
        m.add_strip([0.0, 0.0], [2.0, 0.0], 0.5, 0.0, 0.1, 0.0);
        assert_eq!(m.triangle_count(), 12);
        let volume = signed_volume(&m);
        assert!((volume - 2.0 * 1.0 * 0.1).abs() < 1e-12, "{volume}");
    }

    #[test]
    fn a_cylinder_is_closed_outward_and_shaded_round_on_the_side() {
        let m = TriMesh::cylinder(0.5, 1.0, 28, 4, 2);
        assert_eq!(m.normals.len(), m.vertices.len());
        // Side 28 × 4 × 2, caps 2 × (28 + 28 × 2).
        assert_eq!(m.triangle_count(), 28 * 4 * 2 + 2 * (28 + 28 * 2));
        let volume = signed_volume(&m);
        // A 28-gon of circumradius 0.5, 2 m tall.
        let area = 0.5 * 28.0 * 0.25 * (std::f64::consts::TAU / 28.0).sin();
        assert!((volume - area * 2.0).abs() < 1e-9, "{volume}");
        // The first vertex is on +x, as MuJoCo's cylinder starts; side normals are radial.
        assert_eq!(m.vertices[0], [0.5, 0.0, -1.0]);
        assert_eq!(m.normals[0], [1.0, 0.0, 0.0]);
        let asset = m.to_mjcf_asset("c");
        assert!(asset.contains(r#" normal=""#), "{asset}");
    }

    #[test]
    fn a_capsule_is_closed_outward_with_mujocos_outline() {
        let (r, h) = (0.2, 0.5);
        let m = TriMesh::capsule(r, h, 28, 8, 2, true);
        assert_eq!(m.normals.len(), m.vertices.len());
        // Side 28 × 2 × 2; each cap 7 rows of 28 quads and a fan of 28.
        assert_eq!(m.triangle_count(), 28 * 2 * 2 + 2 * (7 * 28 * 2 + 28));
        // Outward, and about the capsule's volume (the 28-gon's area is 0.8 % under the circle's).
        let exact = std::f64::consts::PI * r * r * (2.0 * h + 4.0 / 3.0 * r);
        let volume = signed_volume(&m);
        assert!(
            volume > 0.95 * exact && volume < exact,
            "{volume} against {exact}"
        );
        // Every vertex lies on the capsule's surface, where its normal points.
        for (v, n) in m.vertices.iter().zip(&m.normals) {
            let axis = [0.0, 0.0, v[2].clamp(-h, h)];
            let d = [v[0] - axis[0], v[1] - axis[1], v[2] - axis[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!((len - r).abs() < 1e-9, "{v:?}");
            for i in 0..3 {
                assert!((d[i] / len - n[i]).abs() < 1e-9, "{v:?} {n:?}");
            }
        }
        // The cap rings stand where MuJoCo's do: at elevation π/2 · 7/8 before the pole.
        let el = std::f64::consts::FRAC_PI_2 * 7.0 / 8.0;
        let top = h + r * el.sin();
        assert!(
            m.vertices
                .iter()
                .any(|v| (v[2] - top).abs() < 1e-12 && (v[0] - r * el.cos()).abs() < 1e-12)
        );
        assert_eq!(
            m.vertices.iter().map(|v| v[2]).fold(f64::MIN, f64::max),
            h + r
        );
        // Open at the top: one cap fewer, nothing above the side.
        let open = TriMesh::capsule(r, h, 28, 8, 2, false);
        assert_eq!(open.triangle_count(), 28 * 2 * 2 + 7 * 28 * 2 + 28);
        assert_eq!(
            open.vertices.iter().map(|v| v[2]).fold(f64::MIN, f64::max),
            h
        );
    }

    #[test]
    fn an_ellipsoid_is_closed_outward_and_lies_on_its_surface() {
        let radii = [1.9, 1.9, 1.6];
        let m = TriMesh::ellipsoid(radii, 28, 8);
        // MuJoCo's sphere: a fan and seven bands per half.
        assert_eq!(m.triangle_count(), 2 * (28 + 2 * 7 * 28));
        assert_eq!(m.normals.len(), m.vertices.len());
        for (p, n) in m.vertices.iter().zip(&m.normals) {
            let on = (0..3).map(|k| (p[k] / radii[k]).powi(2)).sum::<f64>();
            assert!((on - 1.0).abs() < 1e-9, "{p:?}");
            // The normal is the gradient's direction: along (x/a², y/b², z/c²).
            let g = [0, 1, 2].map(|k| p[k] / radii[k].powi(2));
            let cross = [
                g[1] * n[2] - g[2] * n[1],
                g[2] * n[0] - g[0] * n[2],
                g[0] * n[1] - g[1] * n[0],
            ];
            assert!(cross.iter().all(|c| c.abs() < 1e-9), "{p:?} {n:?}");
        }
        assert_eq!(m.vertices[0], [1.9, 0.0, 0.0]);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * radii.iter().product::<f64>();
        let v = signed_volume(&m);
        assert!(v > 0.97 * exact && v < exact, "{v} {exact}");
    }
}

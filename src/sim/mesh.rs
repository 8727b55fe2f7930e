//! Triangle meshes for flat world features (road surfaces, lane markings): many thin slabs in
//! one MJCF `<mesh>` asset per square tile of the town ([`TriMesh::tiles`]), so a road of
//! hundreds of segments is a few geoms, and a camera draws only the tiles in its view. Geom
//! count is what MuJoCo's per-step kinematics and the renderer's draw calls scale with; the
//! triangles drawn are what a software rasteriser's vertex work scales with. Also cylinders with
//! MuJoCo's outline but tessellated along their length and across their caps only as finely
//! as their look needs (signal poles and lamps, bicycle wheels), with their own normals:
//! MuJoCo's built-in cylinder has 16 stacks and 16 cap rings, and these were a quarter of a
//! town frame's vertex work on a software rasteriser.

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

    /// The mesh cut into square tiles of `cell_m` on the ground plane. Each connected piece
    /// (a slab, a cylinder) goes whole to the tile its centroid lies in, with its normals.
    /// Tiles come in a fixed order (by row, then column), empty ones left out; a tile of
    /// fewer than four vertices (MuJoCo's least for a mesh) joins the one before it. A
    /// town-wide mesh is one geom that no camera's frustum ever excludes; its tiles are
    /// culled one by one.
    pub fn tiles(&self, cell_m: f64) -> Vec<TriMesh> {
        let cell = cell_m.max(1e-3);
        // An infinite cell keeps the mesh whole (every coordinate / ∞ floors to 0).
        let pieces = self.pieces();
        // Each piece's tile, from the mean of its vertices.
        let mut sums: Vec<([f64; 2], f64)> = vec![([0.0; 2], 0.0); self.vertices.len()];
        for (v, &p) in self.vertices.iter().zip(&pieces) {
            let s = &mut sums[p];
            s.0[0] += v[0];
            s.0[1] += v[1];
            s.1 += 1.0;
        }
        let tile_of = |piece: usize| {
            let (sum, n) = sums[piece];
            (
                (sum[1] / n / cell).floor() as i64,
                (sum[0] / n / cell).floor() as i64,
            )
        };
        let mut tiles: std::collections::BTreeMap<(i64, i64), (TriMesh, Vec<u32>)> =
            std::collections::BTreeMap::new();
        let with_normals = self.normals.len() == self.vertices.len();
        for face in &self.faces {
            let (tile, index) = tiles
                .entry(tile_of(pieces[face[0] as usize]))
                .or_insert_with(|| (TriMesh::new(), vec![u32::MAX; self.vertices.len()]));
            let mapped = face.map(|i| {
                let slot = &mut index[i as usize];
                if *slot == u32::MAX {
                    *slot = tile.vertices.len() as u32;
                    tile.vertices.push(self.vertices[i as usize]);
                    if with_normals {
                        tile.normals.push(self.normals[i as usize]);
                    }
                }
                *slot
            });
            tile.faces.push(mapped);
        }
        let mut out: Vec<TriMesh> = Vec::with_capacity(tiles.len());
        for (tile, _) in tiles.into_values() {
            match out.last_mut() {
                Some(last) if tile.vertices.len() < 4 || last.vertices.len() < 4 => {
                    last.append(&tile);
                }
                _ => out.push(tile),
            }
        }
        out
    }

    /// For each vertex, the smallest vertex index of the connected piece it belongs to.
    fn pieces(&self) -> Vec<usize> {
        let mut parent: Vec<usize> = (0..self.vertices.len()).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for face in &self.faces {
            let a = root(&mut parent, face[0] as usize);
            for &v in &face[1..] {
                let b = root(&mut parent, v as usize);
                let (lo, hi) = (a.min(b), a.max(b));
                parent[hi] = lo;
            }
        }
        (0..self.vertices.len())
            .map(|i| root(&mut parent, i))
            .collect()
    }

    /// Adds `other`'s triangles (and normals, when both have them) to this mesh.
    fn append(&mut self, other: &TriMesh) {
        let base = self.vertices.len() as u32;
        let both_normals = self.normals.len() == self.vertices.len()
            && other.normals.len() == other.vertices.len();
        self.vertices.extend_from_slice(&other.vertices);
        if both_normals {
            self.normals.extend_from_slice(&other.normals);
        } else {
            self.normals.clear();
        }
        self.faces
            .extend(other.faces.iter().map(|f| f.map(|i| i + base)));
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
    fn tiles_share_out_every_piece_whole_by_its_centroid() {
        let mut m = TriMesh::new();
        // Strips centred at x = 5, 15, 25, 35 on one row: 10 m tiles take one each.
        for k in 0..4 {
            let x = 10.0 * f64::from(k);
            m.add_strip([x + 1.0, 2.0], [x + 9.0, 2.0], 0.5, 0.0, 0.1, 0.0);
        }
        let tiles = m.tiles(10.0);
        assert_eq!(tiles.len(), 4);
        assert!(
            tiles
                .iter()
                .all(|t| t.triangle_count() == 12 && t.vertices.len() == 8)
        );
        // In order of the column, and the volume is all there.
        assert!(tiles[0].vertices.iter().all(|v| v[0] < 10.0));
        assert!(tiles[3].vertices.iter().all(|v| v[0] > 30.0));
        let total: f64 = tiles.iter().map(signed_volume).sum();
        assert!((total - signed_volume(&m)).abs() < 1e-9);
        // One tile wider than the mesh keeps it whole; normals travel with their vertices.
        assert_eq!(m.tiles(1000.0)[0].triangle_count(), m.triangle_count());
        // A slab is never split, even across a tile border: this one straddles x = 10.
        let mut straddling = TriMesh::new();
        straddling.add_strip([8.0, 0.0], [12.5, 0.0], 0.5, 0.0, 0.1, 0.0);
        let split = straddling.tiles(10.0);
        assert_eq!(split.len(), 1);
        assert_eq!(split[0].vertices.len(), 8);
        let c = TriMesh::cylinder(0.5, 1.0, 8, 1, 1);
        let whole = &c.tiles(100.0)[0];
        assert_eq!(whole.normals.len(), whole.vertices.len());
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
}

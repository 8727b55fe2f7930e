//! Triangle meshes for flat world features (road surfaces, lane markings): many thin slabs in
//! one MJCF `<mesh>` asset, so a road of hundreds of segments is one geom. Geom count is what
//! MuJoCo's per-step kinematics and the renderer's draw calls scale with.

use std::fmt::Write as _;

/// A triangle mesh in world coordinates.
#[derive(Debug, Clone, Default)]
pub struct TriMesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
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
        format!(
            r#"    <mesh name="{name}" inertia="shell" vertex="{}" face="{}"/>"#,
            v.trim_end(),
            f.trim_end()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slab_is_closed_with_outward_faces() {
        let mut m = TriMesh::new();
        m.add_strip([0.0, 0.0], [2.0, 0.0], 0.5, 0.0, 0.1, 0.0);
        assert_eq!(m.triangle_count(), 12);
        // Signed volume from the divergence theorem: positive for outward-facing triangles.
        let volume: f64 = m
            .faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum();
        assert!((volume - 2.0 * 1.0 * 0.1).abs() < 1e-12, "{volume}");
    }
}

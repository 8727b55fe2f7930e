//! Levels of detail in a model: a mesh that may be drawn coarser far from the camera. The
//! model carries the mesh `NAME` (drawn near), its coarse twin `NAME_far`, and a custom
//! numeric `rco_lod_NAME` holding how far (m) the twin's surface may lie from the mesh's.
//! The towns' compiler writes them ([`LodMesh::write`]); the renderer reads them and swaps in
//! the twin where that distance projects to less than its pixel budget
//! (`render::lod`). Nothing else in the model changes: collisions, names and segmentation
//! stay those of the mesh.

use std::fmt::Write as _;

use super::mesh::TriMesh;

/// Prefix of the custom numeric that names a mesh with a coarse twin.
pub const LOD_NUMERIC_PREFIX: &str = "rco_lod_";

/// Suffix of the coarse twin's mesh name.
pub const FAR_SUFFIX: &str = "_far";

/// Slices round the coarse twins of round shapes (MuJoCo draws 28).
pub const FAR_SLICES: u32 = 14;

/// Rings from the equator to each pole of the coarse twins (MuJoCo draws 8).
pub const FAR_HALF_STACKS: u32 = 4;

/// A mesh with its coarse twin and how far apart their surfaces may lie.
#[derive(Debug, Clone)]
pub struct LodMesh {
    near: TriMesh,
    far: TriMesh,
    deviation_m: f64,
}

impl LodMesh {
    /// An ellipsoid with MuJoCo's sphere tessellation near and [`FAR_SLICES`] ×
    /// [`FAR_HALF_STACKS`] far.
    pub fn ellipsoid(radii: [f64; 3]) -> Self {
        let largest = radii.iter().copied().fold(0.0, f64::max);
        Self {
            near: TriMesh::ellipsoid(radii, 28, 8),
            far: TriMesh::ellipsoid(radii, FAR_SLICES, FAR_HALF_STACKS),
            deviation_m: tessellation_depth(largest, FAR_SLICES, FAR_HALF_STACKS),
        }
    }

    /// A capsule with MuJoCo's outline near (its 28 slices and 8-stack caps, two side
    /// stacks) and [`FAR_SLICES`] × [`FAR_HALF_STACKS`] far (one side stack); without
    /// `top_cap` both leave the upper end open ([`TriMesh::capsule`]).
    pub fn capsule(radius: f64, half_length: f64, top_cap: bool) -> Self {
        Self {
            near: TriMesh::capsule(radius, half_length, 28, 8, 2, top_cap),
            far: TriMesh::capsule(radius, half_length, FAR_SLICES, FAR_HALF_STACKS, 1, top_cap),
            deviation_m: tessellation_depth(radius, FAR_SLICES, FAR_HALF_STACKS),
        }
    }

    /// A cylinder with MuJoCo's 28-slice outline near, with `stacks` along its side and
    /// `rings` across each cap ([`TriMesh::cylinder`]), and [`FAR_SLICES`] with one stack and
    /// one ring far: its side is straight and its caps flat, so only the slices move the
    /// outline.
    pub fn cylinder(radius: f64, half_height: f64, stacks: u32, rings: u32) -> Self {
        Self {
            near: TriMesh::cylinder(radius, half_height, 28, stacks, rings),
            far: TriMesh::cylinder(radius, half_height, FAR_SLICES, 1, 1),
            deviation_m: polygon_depth(radius, FAR_SLICES),
        }
    }

    /// The mesh drawn near.
    pub fn near(&self) -> &TriMesh {
        &self.near
    }

    /// The coarse twin.
    pub fn far(&self) -> &TriMesh {
        &self.far
    }

    /// How far the twin's surface may lie from the mesh's (m).
    pub fn deviation_m(&self) -> f64 {
        self.deviation_m
    }

    /// Writes both `<mesh>` assets (`name`, `name_far`) into `assets` and the numeric that
    /// pairs them into `custom` (the body of a `<custom>` section).
    pub fn write(&self, name: &str, assets: &mut String, custom: &mut String) {
        assets.push_str(&self.near.to_mjcf_asset(name));
        assets.push('\n');
        assets.push_str(&self.far.to_mjcf_asset(&format!("{name}{FAR_SUFFIX}")));
        assets.push('\n');
        let _ = writeln!(
            *custom,
            r#"    <numeric name="{LOD_NUMERIC_PREFIX}{name}" data="{:.5}"/>"#,
            self.deviation_m
        );
    }
}

/// The deepest a tessellated round surface of largest radius `radius` lies under the true
/// one (m): the sagitta across a quad's diagonal, `slices` round and `half_stacks` from the
/// equator to a pole. Both a shape's meshes have their vertices on the true surface, so
/// the coarser one's depth bounds how far apart the two lie.
pub fn tessellation_depth(radius: f64, slices: u32, half_stacks: u32) -> f64 {
    let around = std::f64::consts::TAU / f64::from(slices.max(3));
    let along = std::f64::consts::FRAC_PI_2 / f64::from(half_stacks.max(1));
    let diagonal = around.hypot(along);
    radius * (1.0 - (diagonal / 2.0).cos())
}

/// The deepest a regular polygon of `slices` sides inscribed in a circle of `radius` lies
/// inside it (m): the sagitta of one side.
pub fn polygon_depth(radius: f64, slices: u32) -> f64 {
    radius * (1.0 - (std::f64::consts::PI / f64::from(slices.max(3))).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_depth_bound_covers_every_face_of_the_coarse_sphere() {
        // Each face's centroid lies inside the unit sphere by at most the bound.
        let sphere = TriMesh::ellipsoid([1.0; 3], FAR_SLICES, FAR_HALF_STACKS);
        let bound = tessellation_depth(1.0, FAR_SLICES, FAR_HALF_STACKS);
        let deepest = sphere
            .face_centroids()
            .map(|c| 1.0 - norm(c))
            .fold(0.0, f64::max);
        assert!(
            deepest > 0.5 * bound && deepest <= bound,
            "{deepest} {bound}"
        );
        // MuJoCo's own tessellation lies shallower.
        assert!(tessellation_depth(1.0, 28, 8) < bound / 3.0);
    }

    #[test]
    fn a_pair_writes_two_meshes_and_its_numeric() {
        let pair = LodMesh::capsule(0.19, 0.22, true);
        assert!(pair.far().triangle_count() * 4 < pair.near().triangle_count());
        let (mut assets, mut custom) = (String::new(), String::new());
        pair.write("torso", &mut assets, &mut custom);
        assert!(assets.contains(r#"<mesh name="torso" "#), "{assets}");
        assert!(assets.contains(r#"<mesh name="torso_far" "#), "{assets}");
        assert!(
            custom.contains(r#"<numeric name="rco_lod_torso" data="0.0"#),
            "{custom}"
        );
        assert!((pair.deviation_m() - tessellation_depth(0.19, 14, 4)).abs() < 1e-12);
        // A trunk: 280 triangles near, 56 far; only its outline's polygon moves.
        let trunk = LodMesh::cylinder(0.18, 1.6, 4, 1);
        assert_eq!(
            (trunk.near().triangle_count(), trunk.far().triangle_count()),
            (280, 56)
        );
        assert!(trunk.deviation_m() < pair.deviation_m());
        assert!((polygon_depth(1.0, 4) - (1.0 - 0.5f64.sqrt())).abs() < 1e-12);
    }

    fn norm(v: [f64; 3]) -> f64 {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

//! Levels of detail in a model: a mesh that may be drawn coarser far from the camera. The
//! model carries the mesh `NAME` (drawn near), its coarse twin `NAME_far`, and a custom
//! numeric `rco_lod_NAME` holding how far (m) the twin's surface may lie from the mesh's.
//! A twin may have a twin of its own in the same way (`NAME_far_far`, paired by
//! `rco_lod_NAME_far`), drawn farther still. The towns' compiler writes them
//! ([`LodMesh::write`]); the renderer reads them and swaps in the coarsest twin whose
//! distance from the mesh (the sum of the steps' deviations) projects to less than its
//! pixel budget (`render::lod`). Nothing else in the model changes: collisions, names and
//! segmentation stay those of the mesh.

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

/// Slices round the coarsest twins of round shapes (the twin's twin), for a shape a few
/// pixels across.
pub const FARTHEST_SLICES: u32 = 6;

/// Rings from the equator to each pole of the coarsest twins.
pub const FARTHEST_HALF_STACKS: u32 = 2;

/// A mesh with its coarser twins and how far each lies from the one before.
#[derive(Debug, Clone)]
pub struct LodMesh {
    near: TriMesh,
    /// The twins, finest first, each with how far (m) its surface may lie from the level
    /// before it.
    coarser: Vec<(TriMesh, f64)>,
}

impl LodMesh {
    /// An ellipsoid with MuJoCo's sphere tessellation near, [`FAR_SLICES`] ×
    /// [`FAR_HALF_STACKS`] far and [`FARTHEST_SLICES`] × [`FARTHEST_HALF_STACKS`] farthest.
    pub fn ellipsoid(radii: [f64; 3]) -> Self {
        let largest = radii.iter().copied().fold(0.0, f64::max);
        let level = |slices, half_stacks| {
            (
                TriMesh::ellipsoid(radii, slices, half_stacks),
                tessellation_depth(largest, slices, half_stacks),
            )
        };
        Self {
            near: TriMesh::ellipsoid(radii, 28, 8),
            coarser: vec![
                level(FAR_SLICES, FAR_HALF_STACKS),
                level(FARTHEST_SLICES, FARTHEST_HALF_STACKS),
            ],
        }
    }

    /// A capsule with MuJoCo's outline near (its 28 slices and 8-stack caps, two side
    /// stacks), [`FAR_SLICES`] × [`FAR_HALF_STACKS`] far and [`FARTHEST_SLICES`] ×
    /// [`FARTHEST_HALF_STACKS`] farthest (one side stack each); without `top_cap` all leave
    /// the upper end open ([`TriMesh::capsule`]).
    pub fn capsule(radius: f64, half_length: f64, top_cap: bool) -> Self {
        let level = |slices, half_stacks| {
            (
                TriMesh::capsule(radius, half_length, slices, half_stacks, 1, top_cap),
                tessellation_depth(radius, slices, half_stacks),
            )
        };
        Self {
            near: TriMesh::capsule(radius, half_length, 28, 8, 2, top_cap),
            coarser: vec![
                level(FAR_SLICES, FAR_HALF_STACKS),
                level(FARTHEST_SLICES, FARTHEST_HALF_STACKS),
            ],
        }
    }

    /// A cylinder with MuJoCo's 28-slice outline near, with `stacks` along its side and
    /// `rings` across each cap ([`TriMesh::cylinder`]), and [`FAR_SLICES`] with one stack and
    /// one ring far: its side is straight and its caps flat, so only the slices move the
    /// outline. It has no farthest twin: the signal lamps are cylinders, and their colour is
    /// read from few pixels.
    pub fn cylinder(radius: f64, half_height: f64, stacks: u32, rings: u32) -> Self {
        Self {
            near: TriMesh::cylinder(radius, half_height, 28, stacks, rings),
            coarser: vec![(
                TriMesh::cylinder(radius, half_height, FAR_SLICES, 1, 1),
                polygon_depth(radius, FAR_SLICES),
            )],
        }
    }

    /// The cylinder of [`Self::cylinder`] with a farthest twin of [`FARTHEST_SLICES`] too
    /// (tree trunks, bicycle wheels).
    pub fn cylinder_with_farthest(radius: f64, half_height: f64, stacks: u32, rings: u32) -> Self {
        let mut pair = Self::cylinder(radius, half_height, stacks, rings);
        pair.coarser.push((
            TriMesh::cylinder(radius, half_height, FARTHEST_SLICES, 1, 1),
            polygon_depth(radius, FARTHEST_SLICES),
        ));
        pair
    }

    /// The mesh drawn near.
    pub fn near(&self) -> &TriMesh {
        &self.near
    }

    /// The coarse twin.
    pub fn far(&self) -> &TriMesh {
        &self.coarser[0].0
    }

    /// How far the twin's surface may lie from the mesh's (m).
    pub fn deviation_m(&self) -> f64 {
        self.coarser[0].1
    }

    /// The twins, finest first, each with how far (m) it may lie from the level before it.
    pub fn coarser(&self) -> &[(TriMesh, f64)] {
        &self.coarser
    }

    /// Writes the `<mesh>` assets (`name`, `name_far`, `name_far_far`, …) into `assets` and
    /// the numerics that pair each with the next into `custom` (the body of a `<custom>`
    /// section).
    pub fn write(&self, name: &str, assets: &mut String, custom: &mut String) {
        assets.push_str(&self.near.to_mjcf_asset(name));
        assets.push('\n');
        let mut finer = name.to_owned();
        for (mesh, deviation_m) in &self.coarser {
            let coarse = format!("{finer}{FAR_SUFFIX}");
            assets.push_str(&mesh.to_mjcf_asset(&coarse));
            assets.push('\n');
            let _ = writeln!(
                *custom,
                r#"    <numeric name="{LOD_NUMERIC_PREFIX}{finer}" data="{deviation_m:.5}"/>"#
            );
            finer = coarse;
        }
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
    fn the_depth_bound_covers_every_face_of_the_coarse_spheres() {
        // Each face's centroid lies inside the unit sphere by at most the bound, at both
        // coarse levels.
        for (slices, half_stacks) in [
            (FAR_SLICES, FAR_HALF_STACKS),
            (FARTHEST_SLICES, FARTHEST_HALF_STACKS),
        ] {
            let sphere = TriMesh::ellipsoid([1.0; 3], slices, half_stacks);
            let bound = tessellation_depth(1.0, slices, half_stacks);
            let deepest = sphere
                .face_centroids()
                .map(|c| 1.0 - norm(c))
                .fold(0.0, f64::max);
            assert!(
                deepest > 0.5 * bound && deepest <= bound,
                "{slices} × {half_stacks}: {deepest} {bound}"
            );
        }
        // MuJoCo's own tessellation lies shallower, and each level deeper than the one before.
        let far = tessellation_depth(1.0, FAR_SLICES, FAR_HALF_STACKS);
        assert!(tessellation_depth(1.0, 28, 8) < far / 3.0);
        assert!(far < tessellation_depth(1.0, FARTHEST_SLICES, FARTHEST_HALF_STACKS) / 3.0);
    }

    #[test]
    fn a_chain_writes_its_meshes_and_a_numeric_per_step() {
        let pair = LodMesh::capsule(0.19, 0.22, true);
        assert!(pair.far().triangle_count() * 4 < pair.near().triangle_count());
        let farthest = &pair.coarser()[1];
        assert!(farthest.0.triangle_count() * 4 < pair.far().triangle_count());
        assert!((farthest.1 - tessellation_depth(0.19, 6, 2)).abs() < 1e-12);
        let (mut assets, mut custom) = (String::new(), String::new());
        pair.write("torso", &mut assets, &mut custom);
        for name in ["torso", "torso_far", "torso_far_far"] {
            assert!(
                assets.contains(&format!(r#"<mesh name="{name}" "#)),
                "{assets}"
            );
        }
        assert_eq!(assets.matches("<mesh ").count(), 3, "{assets}");
        for name in ["rco_lod_torso", "rco_lod_torso_far"] {
            assert!(
                custom.contains(&format!(r#"<numeric name="{name}" data="0.0"#)),
                "{custom}"
            );
        }
        assert_eq!(custom.matches("<numeric ").count(), 2, "{custom}");
        assert!((pair.deviation_m() - tessellation_depth(0.19, 14, 4)).abs() < 1e-12);
        // A lamp's disc keeps one twin; a trunk has a farthest one, a hexagon.
        assert_eq!(LodMesh::cylinder(0.31, 0.02, 1, 4).coarser().len(), 1);
        let trunk_chain = LodMesh::cylinder_with_farthest(0.18, 1.6, 4, 1);
        assert_eq!(trunk_chain.coarser()[1].0.triangle_count(), 24);
        assert!((trunk_chain.coarser()[1].1 - polygon_depth(0.18, 6)).abs() < 1e-12);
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

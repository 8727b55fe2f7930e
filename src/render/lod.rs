//! Levels of detail at draw time: after culling, a mesh with a coarse twin in the model
//! (`sim::lod`: `NAME`, `NAME_far`, numeric `rco_lod_NAME`) is drawn as its twin where the
//! twin's surface, at most `deviation` metres from the mesh's, moves the outline by at most
//! the pixel budget, and as the twin's own twin (`NAME_far_far`, numeric `rco_lod_NAME_far`)
//! where the two steps' deviations together do, and so on down a chain of twins: the
//! coarsest that fits. A twin fits beyond depth `deviation × focal length × k / budget`,
//! with `k` the frustum corner's stretch, and only where the geom is small in the image
//! (its bounding sphere's radius at most a sixteenth of the image's height: a long outline
//! moved by a fraction of a pixel still flips many pixels). Only the scene's mesh id
//! changes: the geom keeps its object, segmentation id and pose, so masks and depth move by
//! under a pixel along far outlines. It is off unless a budget is set (`RenderConfig::lod`).

use mujoco_rs::mujoco_c::{mjvGLCamera, mjvGeom, mjvScene};
use mujoco_rs::prelude::*;

use super::frustum::{Frustum, scene_geoms};
use crate::sim::lod::{FAR_SUFFIX, LOD_NUMERIC_PREFIX};

/// The coarse twin of a mesh and how far apart their surfaces may lie.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Twin {
    far_mesh: i32,
    deviation_m: f32,
}

/// A model's meshes with coarse twins, by mesh id.
#[derive(Debug, Clone, Default)]
pub(crate) struct LevelsOfDetail {
    twins: Vec<Option<Twin>>,
}

impl LevelsOfDetail {
    /// The twins `model` declares. A numeric that names a missing mesh or twin, or holds a
    /// deviation that is not a positive number, declares none, with a warning: the mesh is
    /// then always drawn as it is.
    pub(crate) fn of_model(model: &MjModel) -> Self {
        Self::read(model, true)
    }

    /// The twins `model` declares, as [`Self::of_model`] reads them but without its warnings
    /// (for a second reader of a model the scene has already read).
    pub(crate) fn of_model_quietly(model: &MjModel) -> Self {
        Self::read(model, false)
    }

    /// The coarse twin of mesh `mesh`, if it has one.
    pub(crate) fn far_mesh(&self, mesh: usize) -> Option<usize> {
        self.twin(mesh)
            .and_then(|t| usize::try_from(t.far_mesh).ok())
    }

    /// Mesh `mesh`'s twins, finest first: its twin, the twin's twin, and so on.
    pub(crate) fn coarser_meshes(&self, mesh: usize) -> impl Iterator<Item = usize> + '_ {
        // Each step's name is the step before's with a suffix, so a chain never meets
        // itself; the bound guards a model read some other way.
        std::iter::successors(self.far_mesh(mesh), |&m| self.far_mesh(m)).take(self.twins.len())
    }

    fn twin(&self, mesh: usize) -> Option<Twin> {
        self.twins.get(mesh).copied().flatten()
    }

    fn read(model: &MjModel, warn: bool) -> Self {
        let nmesh = model.nmesh().max(0) as usize;
        let mut twins = vec![None; nmesh];
        let (adr, data) = (model.numeric_adr(), model.numeric_data());
        for n in 0..model.nnumeric().max(0) as usize {
            let Some(mesh) = model
                .id_to_name(MjtObjBase::mjOBJ_NUMERIC, n)
                .and_then(|name| name.strip_prefix(LOD_NUMERIC_PREFIX))
            else {
                continue;
            };
            let far_name = format!("{mesh}{FAR_SUFFIX}");
            let near = model.name_to_id(MjtObjBase::mjOBJ_MESH, mesh);
            let far = model.name_to_id(MjtObjBase::mjOBJ_MESH, &far_name);
            let deviation = adr
                .get(n)
                .and_then(|&a| usize::try_from(a).ok())
                .and_then(|a| data.get(a))
                .map(|&d| d as f32)
                .filter(|d| d.is_finite() && *d > 0.0);
            match (near.and_then(|m| twins.get_mut(m)), far, deviation) {
                (Some(slot), Some(far), Some(deviation_m)) => {
                    *slot = Some(Twin {
                        far_mesh: far as i32,
                        deviation_m,
                    });
                }
                _ if warn => log::warn!(
                    "{LOD_NUMERIC_PREFIX}{mesh}: needs meshes `{mesh}` and `{far_name}` and a \
                     positive deviation; `{mesh}` is drawn as it is"
                ),
                _ => {}
            }
        }
        Self { twins }
    }

    /// Whether the model declares no twin.
    pub(crate) fn is_empty(&self) -> bool {
        self.twins.iter().all(Option::is_none)
    }

    /// Draws as their twins the meshes of `scene`, seen by its first camera in an image of
    /// `size` (width, height px), whose twin moves the outline by at most `budget_px`;
    /// returns how many.
    ///
    /// # Safety
    /// `scene` must be a scene MuJoCo has updated: `geoms` points at `ngeom` valid geoms.
    pub(crate) unsafe fn apply(
        &self,
        scene: &mut mjvScene,
        size: [u32; 2],
        budget_px: f32,
    ) -> usize {
        let Some(view) = View::of(&scene.camera[0], size) else {
            return 0;
        };
        if budget_px.is_nan() || budget_px <= 0.0 || self.is_empty() {
            return 0;
        }
        // SAFETY: the caller guarantees the scene's geoms are valid.
        let geoms = unsafe { scene_geoms(scene) };
        let mut swapped = 0;
        for g in geoms.iter_mut() {
            if g.type_ != MjtGeom::mjGEOM_MESH as i32 || g.dataid < 0 {
                continue;
            }
            // MuJoCo's scene names a mesh 2 × id, plus 1 for its convex hull.
            let (mesh, hull) = (g.dataid / 2, g.dataid % 2);
            let Ok(mesh) = usize::try_from(mesh) else {
                continue;
            };
            if self.twin(mesh).is_none() || !view.is_small(g) {
                continue;
            }
            let shift = |deviation_m| view.outline_shift_px(g, deviation_m);
            if let Some(far_mesh) = self.coarsest_within(mesh, shift, budget_px) {
                g.dataid = 2 * far_mesh as i32 + hull;
                swapped += 1;
            }
        }
        swapped
    }

    /// The coarsest twin down mesh `mesh`'s chain whose deviation from it (the steps'
    /// deviations summed) moves the outline by at most `budget_px`, with `shift_px` the
    /// outline's move for a deviation (m); `None` when not even the first twin fits.
    fn coarsest_within(
        &self,
        mesh: usize,
        shift_px: impl Fn(f32) -> f32,
        budget_px: f32,
    ) -> Option<usize> {
        let (mut drawn, mut deviation_m, mut next) = (None, 0.0, self.twin(mesh));
        // A chain is at most as long as the model has meshes.
        for _ in 0..self.twins.len() {
            let Some(twin) = next else { break };
            deviation_m += twin.deviation_m;
            let Ok(far_mesh) = usize::try_from(twin.far_mesh) else {
                break;
            };
            // A move that cannot be measured (NaN) does not fit.
            let fits = shift_px(deviation_m) <= budget_px;
            if !fits {
                break;
            }
            drawn = Some(far_mesh);
            next = self.twin(far_mesh);
        }
        drawn
    }
}

/// What the outline shift of a far geom depends on: the camera's frustum, the focal
/// length in pixels and the stretch toward the frustum's corners.
struct View {
    frustum: Frustum,
    focal_px: f32,
    stretch: f32,
    /// The largest projected bounding radius a coarse geom may have (px).
    small_px: f32,
}

/// The largest projected bounding radius of a geom drawn coarse, as a share of the image's
/// height.
const SMALL_OF_HEIGHT: f32 = 1.0 / 16.0;

impl View {
    fn of(camera: &mjvGLCamera, [width_px, height_px]: [u32; 2]) -> Option<Self> {
        if height_px == 0 {
            return None;
        }
        let frustum = Frustum::of_camera(camera, width_px as f32 / height_px as f32)?;
        let tan = frustum.widest_tangent();
        Some(Self {
            focal_px: height_px as f32 / frustum.vertical_extent_per_depth(),
            stretch: (1.0 + tan * tan).sqrt(),
            small_px: SMALL_OF_HEIGHT * height_px as f32,
            frustum,
        })
    }

    /// The depth of a geom's bounding sphere's nearest point along the view.
    fn nearest_depth(&self, g: &mjvGeom) -> f32 {
        self.frustum.depth_of(g.pos) - g.modelrbound.max(0.0)
    }

    /// Whether geom `g`'s bounding sphere, at its nearest depth, has a radius of at most
    /// `small_px` in the image.
    fn is_small(&self, g: &mjvGeom) -> bool {
        let depth = self.nearest_depth(g);
        depth > self.frustum.near()
            && g.modelrbound.max(0.0) * self.focal_px <= self.small_px * depth
    }

    /// The most a surface moved by `deviation_m` anywhere on geom `g` can move in the image
    /// (px); infinite for a geom reaching in front of the near plane.
    fn outline_shift_px(&self, g: &mjvGeom, deviation_m: f32) -> f32 {
        let depth = self.nearest_depth(g);
        if depth.is_nan() || depth <= self.frustum.near() {
            return f32::INFINITY;
        }
        deviation_m * self.focal_px * self.stretch / depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::lod::LodMesh;
    use crate::sim::mjcf::MjcfSource;

    /// A model with the twins `custom` declares, over meshes `ball` and `ball_far`.
    fn model(custom: &str) -> MjModel {
        let pair = LodMesh::ellipsoid([0.5; 3]);
        let (mut assets, mut numerics) = (String::new(), String::new());
        pair.write("ball", &mut assets, &mut numerics);
        let xml = format!(
            "<mujoco><asset>{assets}</asset><custom>{custom}</custom><worldbody>\
             <geom type=\"mesh\" mesh=\"ball\"/></worldbody></mujoco>"
        );
        let source = MjcfSource {
            origin: "a test model".into(),
            main_xml: xml.replace("NUMERICS", &numerics),
            includes: Vec::new(),
        };
        source.load().expect("the test model loads")
    }

    #[test]
    fn the_twins_a_model_declares_are_read_and_bad_ones_ignored() {
        let good = LevelsOfDetail::of_model(&model("NUMERICS"));
        let ball = 0;
        assert_eq!(good.twins[ball].map(|t| t.far_mesh), Some(1));
        assert_eq!(good.far_mesh(ball), Some(1));
        assert_eq!(good.far_mesh(1), Some(2), "the twin's own twin");
        assert_eq!(good.far_mesh(2), None, "the coarsest has none");
        assert_eq!(good.coarser_meshes(ball).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(good.coarser_meshes(2).count(), 0);
        assert_eq!(good.far_mesh(7), None, "no such mesh");
        assert!(!good.is_empty());
        for bad in [
            r#"<numeric name="rco_lod_ball" data="0"/>"#,
            r#"<numeric name="rco_lod_ball" data="-1"/>"#,
            r#"<numeric name="rco_lod_cube" data="0.1"/>"#,
            r#"<numeric name="rco_lod_ball_far_far" data="0.1"/>"#,
        ] {
            assert!(LevelsOfDetail::of_model(&model(bad)).is_empty(), "{bad}");
        }
        assert!(LevelsOfDetail::of_model(&model("")).is_empty());
        // Only the step from the twin declared: the mesh itself keeps its look.
        let second_only =
            LevelsOfDetail::of_model(&model(r#"<numeric name="rco_lod_ball_far" data="0.1"/>"#));
        assert_eq!(second_only.far_mesh(ball), None);
        assert_eq!(second_only.far_mesh(1), Some(2));
    }

    #[test]
    fn the_coarsest_twin_whose_summed_deviation_fits_is_drawn() {
        let chain = LevelsOfDetail::of_model(&model(
            r#"<numeric name="rco_lod_ball" data="0.01"/><numeric name="rco_lod_ball_far" data="0.04"/>"#,
        ));
        // An outline's move at depth 10 m with a focal length of 100 px: deviation × 10.
        let at_10_m = |deviation_m: f32| deviation_m * 100.0 / 10.0;
        // 0.01 m moves it 0.1 px, 0.05 m (both steps) 0.5 px.
        assert_eq!(chain.coarsest_within(0, at_10_m, 0.05), None);
        assert_eq!(chain.coarsest_within(0, at_10_m, 0.1), Some(1));
        assert_eq!(
            chain.coarsest_within(0, at_10_m, 0.49),
            Some(1),
            "0.4 px would not do: the steps add"
        );
        assert_eq!(chain.coarsest_within(0, at_10_m, 0.5), Some(2));
        assert_eq!(
            chain.coarsest_within(0, at_10_m, 100.0),
            Some(2),
            "the chain ends"
        );
        // From the twin, only its own step counts.
        assert_eq!(chain.coarsest_within(1, at_10_m, 0.4), Some(2));
        assert_eq!(chain.coarsest_within(2, at_10_m, 100.0), None);
        // An outline that cannot be placed (NaN) or is in front of the near plane keeps the mesh.
        assert_eq!(chain.coarsest_within(0, |_| f32::INFINITY, 0.5), None);
        assert_eq!(chain.coarsest_within(0, |_| f32::NAN, 0.5), None);
    }
}

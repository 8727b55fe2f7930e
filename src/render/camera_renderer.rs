//! Renders the car's cameras offscreen: RGB, metric depth and per-pixel object segmentation,
//! over mujoco-rs's `MjvScene` and `MjrContext` on a headless EGL context.
//!
//! Segmentation is MuJoCo's own: a second pass with `mjRND_SEGMENT | mjRND_IDCOLOR` encodes
//! each pixel's scene-geom index + 1 in its colour; the scene geom names the model geom, and
//! the [`ObjectTable`] names its object and class.
//!
//! [`CameraRenderer`] updates and draws on the calling thread; the
//! [`ParallelRenderer`](super::ParallelRenderer) draws several cameras at once.

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::RenderError;
use super::draw_target::DrawTarget;
use super::frustum::Culled;
use super::gl_target;
use super::objects::ObjectTable;
use super::preset::RenderConfig;
use super::scene_view::SceneView;
use super::triangles::{ClassTriangles, TriangleTable};

pub use super::frame::{CameraFrame, Passes};

/// The offscreen renderer: one scene and one GL context, used for each camera in turn.
pub struct CameraRenderer {
    view: SceneView,
    target: DrawTarget,
    config: RenderConfig,
    objects: ObjectTable,
    triangles: TriangleTable,
    last_triangles: ClassTriangles,
}

impl std::fmt::Debug for CameraRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraRenderer")
            .field("config", &self.config)
            .field("device", &self.device())
            .finish_non_exhaustive()
    }
}

impl CameraRenderer {
    /// A renderer for `model` at the configured resolution and preset.
    ///
    /// # Errors
    /// [`RenderError::BadResolution`] for a zero or oversized image, [`RenderError::NoEgl`]
    /// when no headless GL context can be opened.
    pub fn new(model: &MjModel, config: RenderConfig) -> Result<Self, RenderError> {
        gl_target::check_resolution(config)?;
        let render_model = gl_target::render_model(model, config);
        let objects = ObjectTable::new(model);
        let target = DrawTarget::new(&render_model, config, &objects)?;
        Ok(Self {
            view: SceneView::new(&render_model, config, gl_target::wants_fog(model)),
            target,
            config,
            triangles: TriangleTable::new(&render_model, &objects),
            objects,
            last_triangles: ClassTriangles::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> RenderConfig {
        self.config
    }

    /// Turns view-frustum culling on or off (on by default where the preset allows it; it
    /// stays off with shadows or reflections). The images are the same either way: this is
    /// for benchmarks and for the test that shows it.
    pub fn set_frustum_culling(&mut self, on: bool) {
        self.view.set_frustum_culling(on);
    }

    /// How many geoms the last render dropped as outside the camera's view or under the
    /// ground.
    pub fn culled_geoms(&self) -> usize {
        self.view.culled().total()
    }

    /// What the last render culled: outside the view, and under the ground.
    pub fn culled(&self) -> Culled {
        self.view.culled()
    }

    /// The objects segmentation indices refer to.
    pub fn objects(&self) -> &ObjectTable {
        &self.objects
    }

    /// The triangles the last render set up in each pass, by class (see
    /// [`triangles`](super::triangles)).
    pub fn last_triangles(&self) -> ClassTriangles {
        self.last_triangles
    }

    /// How many geoms the last render drew as their coarse twins (levels of detail,
    /// [`RenderConfig::lod`]).
    pub fn last_coarsened(&self) -> usize {
        self.view.coarsened()
    }

    /// The EGL device in use.
    pub fn device(&self) -> &str {
        self.target.device()
    }

    /// Near and far clipping distances (m).
    pub fn clip_range_m(&self) -> (f32, f32) {
        self.target.clip_range_m()
    }

    /// Renders camera `camera_id` of the model in its current state.
    ///
    /// # Errors
    /// [`RenderError`] when the camera id is out of range or GL fails.
    pub fn render<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        camera_id: usize,
        passes: Passes,
    ) -> Result<CameraFrame, RenderError> {
        self.view.update(data, camera_id)?;
        self.last_triangles = self.triangles.count(self.view.geoms());
        self.target.draw(&mut self.view, &self.objects, passes)
    }
}

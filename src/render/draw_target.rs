//! The GL side that draws a camera's scene, whichever renderer the configuration names:
//! MuJoCo's ([`GlTarget`]) or the renderer of its own ([`OwnTarget`]). Both live on the
//! thread that made them.

use mujoco_rs::prelude::*;

use super::RenderError;
use super::frame::{CameraFrame, Passes};
use super::gl_target::GlTarget;
use super::objects::ObjectTable;
use super::own::OwnTarget;
use super::preset::{RenderConfig, RenderPreset, Renderer};
use super::scene_view::SceneView;

/// A renderer's GL side.
pub(crate) enum DrawTarget {
    /// MuJoCo's renderer: a colour pass and a segmentation pass.
    Mujoco(GlTarget),
    /// The renderer of its own: one pass.
    Own(Box<OwnTarget>),
}

impl DrawTarget {
    /// Opens the configured renderer's context on this thread for `render_model`.
    ///
    /// # Errors
    /// [`RenderError::NoEgl`] without a context; [`RenderError::Context`] for the renderer
    /// of its own with another preset than `fast`, or a driver that lacks what it needs.
    pub(crate) fn new(
        render_model: &MjModel,
        config: RenderConfig,
        objects: &ObjectTable,
    ) -> Result<Self, RenderError> {
        match config.renderer {
            Renderer::Mujoco => Ok(Self::Mujoco(GlTarget::new(render_model, config)?)),
            Renderer::Own if config.preset != RenderPreset::Fast => Err(RenderError::Context {
                detail: format!(
                    "the renderer of its own draws the fast preset only, not {}",
                    config.preset.label()
                ),
            }),
            Renderer::Own => Ok(Self::Own(Box::new(OwnTarget::new(
                render_model,
                config,
                objects,
            )?))),
        }
    }

    /// The EGL device in use.
    pub(crate) fn device(&self) -> &str {
        match self {
            Self::Mujoco(t) => t.device(),
            Self::Own(t) => t.device(),
        }
    }

    /// Near and far clipping distances (m).
    pub(crate) fn clip_range_m(&self) -> (f32, f32) {
        match self {
            Self::Mujoco(t) => t.clip_range_m(),
            Self::Own(t) => t.clip_range_m(),
        }
    }

    /// Draws `view` (updated for its camera) and reads back what `passes` asks for.
    ///
    /// # Errors
    /// [`RenderError::Context`] when GL fails.
    pub(crate) fn draw(
        &mut self,
        view: &mut SceneView,
        objects: &ObjectTable,
        passes: Passes,
    ) -> Result<CameraFrame, RenderError> {
        match self {
            Self::Mujoco(t) => t.draw(view, objects, passes),
            Self::Own(t) => t.draw(view, objects, passes),
        }
    }

    /// Draws each of `views` (each updated for its camera) and reads back what `passes` asks
    /// for; one result per view, in order, the images [`draw`](Self::draw)'s. The renderer
    /// of its own overlaps their draws in this one context
    /// ([`Renderer::draws_cameras_in_one_context`]); MuJoCo's draws them one after another.
    pub(crate) fn draw_all(
        &mut self,
        views: &mut [SceneView],
        objects: &ObjectTable,
        passes: Passes,
    ) -> Vec<Result<CameraFrame, RenderError>> {
        match self {
            Self::Mujoco(t) => views
                .iter_mut()
                .map(|view| t.draw(view, objects, passes))
                .collect(),
            Self::Own(t) => t.draw_all(views, objects, passes),
        }
    }
}

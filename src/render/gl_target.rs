//! The GL side of a renderer: a headless EGL context, MuJoCo's GL objects made in it
//! (`MjrContext`, the offscreen framebuffer at the image size) and the passes that draw a
//! [`SceneView`] into it and read the images back: colour and depth in one pass, MuJoCo's
//! segmentation colouring in a second.
//!
//! Everything here lives on the thread that made it (the context is `!Send`); MuJoCo's GL
//! objects are freed in `drop` with their own context made current (another renderer's may
//! be current on this thread), before the GL context itself goes (field order).

use std::mem::ManuallyDrop;
use std::sync::MutexGuard;

use mujoco_rs::prelude::*;

use super::RenderError;
use super::egl_context::{self, HeadlessGl};
use super::frame::{CameraFrame, Passes};
use super::gl_wait::Issued;
use super::objects::ObjectTable;
use super::preset::RenderConfig;
use super::scene_view::SceneView;

/// A GL context with MuJoCo's rendering objects, sized for one image configuration.
pub(crate) struct GlTarget {
    context: ManuallyDrop<MjrContext>,
    /// The context's GL functions, for the fences MuJoCo's API has none of.
    functions: Box<glow::Context>,
    gl: HeadlessGl,
    config: RenderConfig,
    near_m: f32,
    far_m: f32,
    raw_rgb: Vec<u8>,
    raw_depth: Vec<f32>,
}

impl Drop for GlTarget {
    fn drop(&mut self) {
        let _gl = egl_context::gl_calls();
        match self.gl.make_current() {
            // SAFETY: dropped once, here, with its own GL context current.
            Ok(()) => unsafe { ManuallyDrop::drop(&mut self.context) },
            // Freeing GL objects with no context current would crash: leak them instead.
            Err(e) => log::warn!("leaking the renderer's GL objects: {e}"),
        }
    }
}

/// A copy of `model` as the renderer draws it: the preset's multisampling and tessellation
/// and an offscreen buffer of exactly the image size.
pub(crate) fn render_model(model: &MjModel, config: RenderConfig) -> MjModel {
    let mut render_model = model.clone();
    let vis = render_model.vis_mut();
    vis.global.offwidth = config.width as i32;
    vis.global.offheight = config.height as i32;
    vis.quality.offsamples = config.preset.msaa_samples();
    if let Some(t) = config.preset.tessellation() {
        vis.quality.numslices = t.slices;
        vis.quality.numstacks = t.stacks;
        vis.quality.numquads = t.quads;
    }
    render_model
}

/// Whether the world asks for fog (`<numeric name="rco_fog" data="1"/>`).
pub(crate) fn wants_fog(model: &MjModel) -> bool {
    model
        .name_to_id(MjtObjBase::mjOBJ_NUMERIC, "rco_fog")
        .and_then(|n| model.numeric_adr().get(n).map(|&a| a as usize))
        .and_then(|a| model.numeric_data().get(a).copied())
        .is_some_and(|v| v > 0.5)
}

/// Checks that an image size is renderable.
///
/// # Errors
/// [`RenderError::BadResolution`] for a zero side or one above 4096.
pub(crate) fn check_resolution(config: RenderConfig) -> Result<(), RenderError> {
    if config.width == 0 || config.height == 0 || config.width > 4096 || config.height > 4096 {
        return Err(RenderError::BadResolution {
            width: config.width,
            height: config.height,
        });
    }
    Ok(())
}

impl GlTarget {
    /// Opens a GL context on this thread and makes MuJoCo's objects for `render_model` (see
    /// [`render_model`]) in it.
    ///
    /// # Errors
    /// [`RenderError::NoEgl`] when no headless GL context can be opened.
    pub(crate) fn new(render_model: &MjModel, config: RenderConfig) -> Result<Self, RenderError> {
        let gl = HeadlessGl::open()?;
        let (context, functions) = {
            let _gl = egl_context::gl_calls();
            // SAFETY: `gl` was just made current on this thread and outlives `context` (field
            // order); `drop` frees it with `gl` current.
            let mut context = unsafe { MjrContext::new(render_model) };
            context.offscreen();
            // SAFETY: the context is current on this thread; the loader gives its functions.
            let functions = Box::new(unsafe {
                glow::Context::from_loader_function_cstr(|s| gl.proc_address(s))
            });
            (context, functions)
        };
        let extent = render_model.stat().extent as f32;
        let map = &render_model.vis().map;
        let pixels = (config.width * config.height) as usize;
        Ok(Self {
            context: ManuallyDrop::new(context),
            functions,
            gl,
            config,
            near_m: map.znear * extent,
            far_m: map.zfar * extent,
            raw_rgb: vec![0; pixels * 3],
            raw_depth: vec![0.0; pixels],
        })
    }

    /// The EGL device in use.
    pub(crate) fn device(&self) -> &str {
        self.gl.device()
    }

    /// Near and far clipping distances (m).
    pub(crate) fn clip_range_m(&self) -> (f32, f32) {
        (self.near_m, self.far_m)
    }

    /// Renders `view` into the offscreen buffer under the GL lock and waits for it without
    /// the lock (`gl_wait`); returns the lock, taken again, for the read-back, which then
    /// only copies.
    fn render_finished(
        &self,
        view: &mut SceneView,
        viewport: &MjrRectangle,
    ) -> Result<MutexGuard<'static, ()>, RenderError> {
        let issued = {
            let _gl = egl_context::gl_calls();
            self.gl.make_current()?;
            view.scene_mut().render(viewport, &self.context);
            // SAFETY: this thread's context is current and the GL lock is held.
            unsafe { Issued::fence(&self.functions)? }
        };
        // SAFETY: this thread's context made the fence and is current; the lock is not held.
        unsafe { issued.finish(&self.functions) }
    }

    /// Draws `view` (already updated for its camera) and reads back the images `passes` asks
    /// for; segmentation pixels are named through `objects`.
    ///
    /// # Errors
    /// [`RenderError::Context`] when GL fails.
    pub(crate) fn draw(
        &mut self,
        view: &mut SceneView,
        objects: &ObjectTable,
        passes: Passes,
    ) -> Result<CameraFrame, RenderError> {
        let (w, h) = (self.config.width as usize, self.config.height as usize);
        let viewport = MjrRectangle::new(0, 0, w as i32, h as i32);
        let mut frame = CameraFrame {
            width: self.config.width,
            height: self.config.height,
            ..CameraFrame::default()
        };

        if passes.rgb || passes.depth {
            view.set_segmentation(false);
            let read_back = self.render_finished(view, &viewport)?;
            self.context
                .read_pixels(
                    passes.rgb.then_some(self.raw_rgb.as_mut_slice()),
                    passes.depth.then_some(self.raw_depth.as_mut_slice()),
                    &viewport,
                )
                .map_err(|e| RenderError::Context {
                    detail: e.to_string(),
                })?;
            drop(read_back);
            if passes.rgb {
                frame.rgb = flip_rows(&self.raw_rgb, w * 3, h);
            }
            if passes.depth {
                let (near, far) = (self.near_m, self.far_m);
                let linear: Vec<f32> = self
                    .raw_depth
                    .iter()
                    .map(|&d| near / (1.0 - d * (1.0 - near / far)))
                    .collect();
                frame.depth_m = flip_rows(&linear, w, h);
            }
        }

        if passes.segmentation {
            view.set_segmentation(true);
            let read_back = match self.render_finished(view, &viewport) {
                Ok(read_back) => read_back,
                Err(e) => {
                    view.set_segmentation(false);
                    return Err(e);
                }
            };
            let read = self
                .context
                .read_pixels(Some(self.raw_rgb.as_mut_slice()), None, &viewport)
                .map_err(|e| RenderError::Context {
                    detail: e.to_string(),
                });
            drop(read_back);
            view.set_segmentation(false);
            read?;
            let geoms = view.geoms();
            let segment_object = |px: &[u8]| -> i32 {
                let id = px[0] as i64 + ((px[1] as i64) << 8) + ((px[2] as i64) << 16) - 1;
                if id < 0 {
                    return -1;
                }
                let Some(g) = geoms.get(id as usize) else {
                    return -1;
                };
                if g.objtype != MjtObj::mjOBJ_GEOM as i32 || g.objid < 0 {
                    return -1;
                }
                objects
                    .object_of_geom(g.objid as usize)
                    .map_or(-1, |o| o as i32)
            };
            let ids: Vec<i32> = self.raw_rgb.chunks_exact(3).map(segment_object).collect();
            frame.segmentation = flip_rows(&ids, w, h);
        }
        Ok(frame)
    }
}

/// OpenGL reads bottom row first; images are stored top row first.
fn flip_rows<T: Copy>(data: &[T], row_len: usize, rows: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(data.len());
    for r in (0..rows).rev() {
        out.extend_from_slice(&data[r * row_len..(r + 1) * row_len]);
    }
    out
}

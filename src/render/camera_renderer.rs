//! Renders the car's cameras offscreen: RGB, metric depth and per-pixel object segmentation,
//! over mujoco-rs's `MjvScene` and `MjrContext` on a headless EGL context.
//!
//! Segmentation is MuJoCo's own: a second pass with `mjRND_SEGMENT | mjRND_IDCOLOR` encodes
//! each pixel's scene-geom index + 1 in its colour; the scene geom names the model geom, and
//! the [`ObjectTable`] names its object and class.

use std::mem::ManuallyDrop;

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::RenderError;
use super::egl_context::{self, HeadlessGl};
use super::frustum::{Culled, cull_scene};
use super::objects::ObjectTable;
use super::preset::RenderConfig;

/// Which images a render produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Passes {
    /// The colour image.
    pub rgb: bool,
    /// Metric depth (read with the colour pass).
    pub depth: bool,
    /// Object segmentation (a second pass).
    pub segmentation: bool,
}

impl Passes {
    /// Everything.
    pub const ALL: Passes = Passes {
        rgb: true,
        depth: true,
        segmentation: true,
    };
    /// What perception uses: colour, depth and segmentation.
    pub const PERCEPTION: Passes = Passes::ALL;
    /// Colour only.
    pub const RGB: Passes = Passes {
        rgb: true,
        depth: false,
        segmentation: false,
    };
}

/// One camera's images. Row-major, top row first.
#[derive(Debug, Clone, Default)]
pub struct CameraFrame {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB, 3 bytes per pixel (empty if not rendered).
    pub rgb: Vec<u8>,
    /// Distance along the optical axis (m) per pixel (empty if not rendered).
    pub depth_m: Vec<f32>,
    /// Object index per pixel ([`ObjectTable`]), −1 for sky (empty if not rendered).
    pub segmentation: Vec<i32>,
}

/// The offscreen renderer. MuJoCo's GL objects are freed in `drop` with their own context
/// made current (another renderer's may be current on this thread), before the GL context
/// itself goes (field order).
pub struct CameraRenderer {
    scene: MjvScene,
    context: ManuallyDrop<MjrContext>,
    gl: HeadlessGl,
    option: MjvOption,
    config: RenderConfig,
    objects: ObjectTable,
    near_m: f32,
    far_m: f32,
    raw_rgb: Vec<u8>,
    raw_depth: Vec<f32>,
    /// Drop geoms outside the camera's frustum before drawing.
    frustum_culling: bool,
    /// Geoms the last render culled.
    culled: Culled,
}

impl std::fmt::Debug for CameraRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraRenderer")
            .field("config", &self.config)
            .field("device", &self.gl.device())
            .finish_non_exhaustive()
    }
}

impl Drop for CameraRenderer {
    fn drop(&mut self) {
        let _one = egl_context::one_at_a_time();
        match self.gl.make_current() {
            // SAFETY: dropped once, here, with its own GL context current.
            Ok(()) => unsafe { ManuallyDrop::drop(&mut self.context) },
            // Freeing GL objects with no context current would crash: leak them instead.
            Err(e) => log::warn!("leaking the renderer's GL objects: {e}"),
        }
    }
}

impl CameraRenderer {
    /// A renderer for `model` at the configured resolution and preset.
    ///
    /// # Errors
    /// [`RenderError::BadResolution`] for a zero or oversized image, [`RenderError::NoEgl`]
    /// when no headless GL context can be opened.
    pub fn new(model: &MjModel, config: RenderConfig) -> Result<Self, RenderError> {
        if config.width == 0 || config.height == 0 || config.width > 4096 || config.height > 4096 {
            return Err(RenderError::BadResolution {
                width: config.width,
                height: config.height,
            });
        }
        // The rendering context is sized from a copy of the model with the preset's
        // multisampling and an offscreen buffer of exactly the requested size.
        let mut render_model = model.clone();
        {
            let vis = render_model.vis_mut();
            vis.global.offwidth = config.width as i32;
            vis.global.offheight = config.height as i32;
            vis.quality.offsamples = config.preset.msaa_samples();
            if let Some(t) = config.preset.tessellation() {
                vis.quality.numslices = t.slices;
                vis.quality.numstacks = t.stacks;
                vis.quality.numquads = t.quads;
            }
        }
        let gl = HeadlessGl::open()?;
        let mut context = {
            let _one = egl_context::one_at_a_time();
            // SAFETY: `gl` was just made current on this thread and outlives `context` (field
            // order); `drop` frees it with `gl` current.
            unsafe { MjrContext::new(&render_model) }
        };
        context.offscreen();
        let mut scene = MjvScene::new(&render_model, render_model.ngeom() as usize + 100);
        // SAFETY: only render flags are written, indices in range.
        unsafe {
            let flags = &mut scene.ffi_mut().flags;
            flags[MjtRndFlag::mjRND_SHADOW as usize] = config.preset.shadows() as u8;
            flags[MjtRndFlag::mjRND_REFLECTION as usize] = config.preset.reflections() as u8;
            flags[MjtRndFlag::mjRND_SKYBOX as usize] = 1;
            // Worlds with fog say so in a custom numeric (weather).
            let fog = wants_fog(model) as u8;
            flags[MjtRndFlag::mjRND_FOG as usize] = fog;
            flags[MjtRndFlag::mjRND_HAZE as usize] = fog;
        }
        let option = MjvOption {
            sitegroup: [0; 6],
            ..MjvOption::default()
        };
        let extent = model.stat().extent as f32;
        let map = &model.vis().map;
        let pixels = (config.width * config.height) as usize;
        Ok(Self {
            scene,
            context: ManuallyDrop::new(context),
            gl,
            option,
            config,
            objects: ObjectTable::new(model),
            near_m: map.znear * extent,
            far_m: map.zfar * extent,
            raw_rgb: vec![0; pixels * 3],
            raw_depth: vec![0.0; pixels],
            frustum_culling: config.preset.culls_to_frustum(),
            culled: Culled::default(),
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
        self.frustum_culling = on && self.config.preset.culls_to_frustum();
    }

    /// How many geoms the last render dropped as outside the camera's view or under the
    /// ground.
    pub fn culled_geoms(&self) -> usize {
        self.culled.total()
    }

    /// What the last render culled: outside the view, and under the ground.
    pub fn culled(&self) -> Culled {
        self.culled
    }

    /// The objects segmentation indices refer to.
    pub fn objects(&self) -> &ObjectTable {
        &self.objects
    }

    /// The EGL device in use.
    pub fn device(&self) -> &str {
        self.gl.device()
    }

    /// Near and far clipping distances (m).
    pub fn clip_range_m(&self) -> (f32, f32) {
        (self.near_m, self.far_m)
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
        let ncam = data.model().ncam() as usize;
        if camera_id >= ncam {
            return Err(RenderError::NoSuchCamera {
                id: camera_id,
                count: ncam,
            });
        }
        self.gl.make_current()?;
        let mut camera = MjvCamera::new_fixed(camera_id);
        self.scene
            .update(data, &self.option, &MjvPerturb::default(), &mut camera);
        if self.frustum_culling {
            let aspect = self.config.width as f32 / self.config.height as f32;
            // SAFETY: the scene was just updated; only its geom list is filtered.
            self.culled = unsafe { cull_scene(self.scene.ffi_mut(), aspect) };
        } else {
            self.culled = Culled::default();
        }
        let (w, h) = (self.config.width as usize, self.config.height as usize);
        let viewport = MjrRectangle::new(0, 0, w as i32, h as i32);
        let mut frame = CameraFrame {
            width: self.config.width,
            height: self.config.height,
            ..CameraFrame::default()
        };

        if passes.rgb || passes.depth {
            self.set_segmentation(false);
            self.scene.render(&viewport, &self.context);
            self.context
                .read_pixels(
                    passes.rgb.then_some(self.raw_rgb.as_mut_slice()),
                    passes.depth.then_some(self.raw_depth.as_mut_slice()),
                    &viewport,
                )
                .map_err(|e| RenderError::Context {
                    detail: e.to_string(),
                })?;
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
            self.set_segmentation(true);
            self.scene.render(&viewport, &self.context);
            self.context
                .read_pixels(Some(self.raw_rgb.as_mut_slice()), None, &viewport)
                .map_err(|e| RenderError::Context {
                    detail: e.to_string(),
                })?;
            self.set_segmentation(false);
            let geoms = self.scene.geoms();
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
                self.objects
                    .object_of_geom(g.objid as usize)
                    .map_or(-1, |o| o as i32)
            };
            let ids: Vec<i32> = self.raw_rgb.chunks_exact(3).map(segment_object).collect();
            frame.segmentation = flip_rows(&ids, w, h);
        }
        Ok(frame)
    }

    fn set_segmentation(&mut self, on: bool) {
        // SAFETY: only render flags are written, indices in range.
        unsafe {
            let flags = &mut self.scene.ffi_mut().flags;
            flags[MjtRndFlag::mjRND_SEGMENT as usize] = on as u8;
            flags[MjtRndFlag::mjRND_IDCOLOR as usize] = on as u8;
        }
    }
}

/// Whether the world asks for fog (`<numeric name="rco_fog" data="1"/>`).
fn wants_fog(model: &MjModel) -> bool {
    model
        .name_to_id(MjtObjBase::mjOBJ_NUMERIC, "rco_fog")
        .and_then(|n| model.numeric_adr().get(n).map(|&a| a as usize))
        .and_then(|a| model.numeric_data().get(a).copied())
        .is_some_and(|v| v > 0.5)
}

/// OpenGL reads bottom row first; images are stored top row first.
fn flip_rows<T: Copy>(data: &[T], row_len: usize, rows: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(data.len());
    for r in (0..rows).rev() {
        out.extend_from_slice(&data[r * row_len..(r + 1) * row_len]);
    }
    out
}

//! A renderer of its own over MuJoCo's model and scene (`--renderer own`): one pass per
//! camera writes colour, object id and depth together (two render targets and a depth
//! buffer), and the geoms that never move are drawn from one world-space buffer cut into
//! tiles instead of one draw per geom. It draws what MuJoCo's classic renderer draws in the
//! fast preset, the same way: MuJoCo's tessellation, projection (reversed depth), fixed
//! pipeline lighting, fog, textured ground, skybox and transparency order. MuJoCo's renderer
//! stays the reference (`tests/own_renderer.rs` holds the two together).

mod buffers;
mod framebuffer;
mod geoms;
mod program;
mod scene_draw;
mod shapes;
mod textures;

use std::collections::BTreeMap;

use glow::HasContext;
use mujoco_rs::prelude::*;

use self::buffers::{MaterialTable, ShapeStore, StaticBatch};
use self::framebuffer::Framebuffer;
use self::program::{LightKind, Mode, Program};
use self::textures::Textures;
use super::RenderError;
use super::egl_context::{self, HeadlessGl};
use super::frame::{CameraFrame, Passes};
use super::gl_wait::Issued;
use super::lod::LevelsOfDetail;
use super::objects::ObjectTable;
use super::preset::RenderConfig;
use super::scene_view::SceneView;

/// The GL side of the renderer of its own, on one thread's context.
pub(crate) struct OwnTarget {
    gl: glow::Context,
    /// Programs by the kinds of the scene's lights, built when first needed.
    programs: BTreeMap<(Mode, Vec<LightKind>), Program>,
    /// One framebuffer per camera of a [`draw_all`](Self::draw_all) (at least one; the first
    /// also serves [`draw`](Self::draw)).
    framebuffers: Vec<Framebuffer>,
    shapes: ShapeStore,
    batch: StaticBatch,
    materials: MaterialTable,
    textures: Textures,
    model: MjModel,
    multi_draw: Option<scene_draw::MultiDrawElements>,
    near_m: f32,
    far_m: f32,
    headless: HeadlessGl,
}

impl Drop for OwnTarget {
    fn drop(&mut self) {
        let _gl = egl_context::gl_calls();
        if let Err(e) = self.headless.make_current() {
            log::warn!("leaking the renderer's GL objects: {e}");
            return;
        }
        // SAFETY: the context is current; each object is freed once.
        unsafe {
            for framebuffer in &self.framebuffers {
                framebuffer.delete(&self.gl);
            }
            self.shapes.buffer.delete(&self.gl);
            self.batch.buffer.delete(&self.gl);
            self.materials.delete(&self.gl);
            self.textures.delete(&self.gl);
            for program in self.programs.values() {
                self.gl.delete_program(program.program);
            }
        }
    }
}

type ClipControl = unsafe extern "system" fn(u32, u32);

impl OwnTarget {
    /// Opens a GL context on this thread and uploads `render_model`'s shapes, static geoms
    /// and textures.
    ///
    /// # Errors
    /// [`RenderError::NoEgl`] without a context; [`RenderError::Context`] when the driver
    /// lacks what the renderer needs (GLSL 3.30, integer render targets).
    pub(crate) fn new(
        render_model: &MjModel,
        config: RenderConfig,
        objects: &ObjectTable,
    ) -> Result<Self, RenderError> {
        let headless = HeadlessGl::open()?;
        let _gl = egl_context::gl_calls();
        // SAFETY: the context was just made current on this thread; the loader gives its
        // functions.
        let gl = unsafe { glow::Context::from_loader_function_cstr(|s| headless.proc_address(s)) };
        let clip = headless.proc_address(c"glClipControl");
        if clip.is_null() {
            return Err(RenderError::Context {
                detail: "the renderer of its own needs glClipControl (OpenGL 4.5)".into(),
            });
        }
        // SAFETY: a non-null address of glClipControl, whose signature this is.
        unsafe {
            let clip: ClipControl = std::mem::transmute(clip);
            clip(glow::LOWER_LEFT, glow::ZERO_TO_ONE);
        }
        let multi = headless.proc_address(c"glMultiDrawElements");
        // SAFETY: a non-null address of glMultiDrawElements, whose signature this is.
        let multi_draw = (!multi.is_null())
            .then(|| unsafe { std::mem::transmute::<_, scene_draw::MultiDrawElements>(multi) });
        let scene_geoms = every_geom(render_model);
        warn_of_undrawn(render_model, &scene_geoms);
        // With levels of detail on, the static meshes with coarse twins are baked once per level.
        let twins = config
            .lod
            .map(|_| LevelsOfDetail::of_model_quietly(render_model));
        // SAFETY: the context is current on this thread for every call below.
        let (framebuffer, shapes, batch, materials, textures) = unsafe {
            (
                Framebuffer::new(&gl, config.width, config.height)?,
                ShapeStore::new(&gl, render_model)?,
                StaticBatch::new(&gl, render_model, &scene_geoms, twins.as_ref())?,
                MaterialTable::new(&gl, render_model, objects)?,
                Textures::new(&gl, render_model)?,
            )
        };
        let extent = render_model.stat().extent as f32;
        let map = &render_model.vis().map;
        Ok(Self {
            near_m: map.znear * extent,
            far_m: map.zfar * extent,
            gl,
            programs: BTreeMap::new(),
            framebuffers: vec![framebuffer],
            shapes,
            batch,
            materials,
            textures,
            model: render_model.clone(),
            multi_draw,
            headless,
        })
    }

    /// The EGL device in use.
    pub(crate) fn device(&self) -> &str {
        self.headless.device()
    }

    /// Near and far clipping distances (m).
    pub(crate) fn clip_range_m(&self) -> (f32, f32) {
        (self.near_m, self.far_m)
    }

    /// Draws `view` (updated for its camera) in one pass and reads back what `passes` asks for.
    ///
    /// # Errors
    /// [`RenderError::Context`] when GL fails.
    pub(crate) fn draw(
        &mut self,
        view: &SceneView,
        objects: &ObjectTable,
        passes: Passes,
    ) -> Result<CameraFrame, RenderError> {
        let issued = self.issue(0, view, objects)?;
        self.collect(0, issued, passes)
    }

    /// Draws each of `views` into a framebuffer of its own, one after another without
    /// waiting for their pixels, then reads each back: llvmpipe fills one camera's pixels
    /// while the next one bins, in one context, so the shaders are compiled and the static
    /// batch is held once for all the cameras. One result per view, in order; the images
    /// are [`draw`](Self::draw)'s.
    pub(crate) fn draw_all(
        &mut self,
        views: &[SceneView],
        objects: &ObjectTable,
        passes: Passes,
    ) -> Vec<Result<CameraFrame, RenderError>> {
        let issued: Vec<_> = views
            .iter()
            .enumerate()
            .map(|(slot, view)| self.issue(slot, view, objects))
            .collect();
        issued
            .into_iter()
            .enumerate()
            .map(|(slot, issued)| issued.and_then(|i| self.collect(slot, i, passes)))
            .collect()
    }

    /// Draws `view` into framebuffer `slot` (made when first needed) and fences the draws;
    /// the GL lock is let go before this returns.
    fn issue(
        &mut self,
        slot: usize,
        view: &SceneView,
        objects: &ObjectTable,
    ) -> Result<Issued, RenderError> {
        let scene = view.scene().ffi();
        scene_draw::refresh_materials(&mut self.materials, scene);
        let aspect = self.config_aspect();
        let kinds = scene_draw::light_kinds(scene);
        // The static batch's program for geoms outside every spot light's cone.
        let spots_off = kinds
            .contains(&LightKind::Spot)
            .then(|| scene_draw::without_spots(&kinds));
        let needed = Mode::ALL
            .into_iter()
            .map(|mode| (mode, kinds.clone()))
            .chain(spots_off.clone().map(|off| (Mode::Lit, off)));
        let gl_calls = egl_context::gl_calls();
        self.headless.make_current()?;
        for key in needed {
            if !self.programs.contains_key(&key) {
                // SAFETY: the context is current on this thread.
                let program = unsafe { Program::new(&self.gl, key.0, &key.1)? };
                self.programs.insert(key, program);
            }
        }
        while self.framebuffers.len() <= slot {
            let (w, h) = self.framebuffers[0].size();
            // SAFETY: the context is current on this thread and the GL lock is held.
            let more = unsafe { Framebuffer::new(&self.gl, w as u32, h as u32)? };
            self.framebuffers.push(more);
        }
        let lit_outside_spots = spots_off.and_then(|off| self.programs.get(&(Mode::Lit, off)));
        let program = |mode: Mode| self.programs.get(&(mode, kinds.clone()));
        let (Some(lit), Some(textured), Some(sky), Some(unlit)) = (
            program(Mode::Lit),
            program(Mode::LitTextured),
            program(Mode::Sky),
            program(Mode::Unlit),
        ) else {
            return Err(RenderError::Context {
                detail: "the renderer's programs are missing".into(),
            });
        };
        // SAFETY: the context is current on this thread and the GL lock is held; the scene
        // is one MuJoCo updated.
        let (issued, error) = unsafe {
            if self.materials.needs_upload() {
                self.materials.upload(&self.gl);
            }
            self.framebuffers[slot].clear(&self.gl);
            scene_draw::draw(
                &scene_draw::Gpu {
                    gl: &self.gl,
                    programs: [lit, textured, sky, unlit],
                    lit_outside_spots,
                    shapes: &self.shapes,
                    batch: &self.batch,
                    textures: &self.textures,
                    model: &self.model,
                    objects,
                    multi_draw: self.multi_draw,
                },
                &self.materials,
                scene,
                aspect,
            );
            (Issued::fence(&self.gl)?, self.gl.get_error())
        };
        drop(gl_calls);
        if error != glow::NO_ERROR {
            // The fence is freed with the wait, and the lock it hands back let go at once.
            // SAFETY: this thread's context made the fence and is current; no lock is held.
            drop(unsafe { issued.finish(&self.gl) });
            return Err(RenderError::Context {
                detail: format!("the renderer of its own: GL error {error:#x}"),
            });
        }
        Ok(issued)
    }

    /// Waits for framebuffer `slot`'s fenced draws and reads back what `passes` asks for.
    fn collect(
        &mut self,
        slot: usize,
        issued: Issued,
        passes: Passes,
    ) -> Result<CameraFrame, RenderError> {
        // SAFETY: this thread's context made the fence and is current; the lock is not held.
        let read_back = unsafe { issued.finish(&self.gl)? };
        let framebuffer = &mut self.framebuffers[slot];
        // SAFETY: the context is current on this thread and the GL lock is held.
        unsafe { framebuffer.read(&self.gl, passes) };
        drop(read_back);
        Ok(framebuffer.frame(passes, self.near_m, self.far_m))
    }

    fn config_aspect(&self) -> f32 {
        let (w, h) = self.framebuffers[0].size();
        w as f32 / h as f32
    }
}

/// Every geom of the model as MuJoCo's scene holds it, in its initial state (for the static
/// batch: the geoms that never move are where they start).
fn every_geom(model: &MjModel) -> Vec<mujoco_rs::mujoco_c::mjvGeom> {
    let mut data = MjData::new(model);
    data.forward();
    let mut scene = MjvScene::new(model, model.ngeom() as usize + 100);
    let option = MjvOption {
        sitegroup: [0; 6],
        ..MjvOption::default()
    };
    let mut camera = MjvCamera::default();
    scene.update(&mut data, &option, &MjvPerturb::default(), &mut camera);
    scene.geoms().to_vec()
}

/// Warns once per renderer of what in the model this renderer leaves out (height fields,
/// signed-distance fields, point and image lights), so that a user's world drawn without
/// them is not silent.
fn warn_of_undrawn(model: &MjModel, scene_geoms: &[mujoco_rs::mujoco_c::mjvGeom]) {
    let undrawn: Vec<String> = scene_geoms
        .iter()
        .filter(|g| {
            g.type_ == MjtGeom::mjGEOM_HFIELD as i32 || g.type_ == MjtGeom::mjGEOM_SDF as i32
        })
        .filter_map(geoms::model_geom)
        .map(|id| {
            model
                .id_to_name(MjtObjBase::mjOBJ_GEOM, id)
                .map_or_else(|| format!("geom {id}"), str::to_owned)
        })
        .collect();
    let other_lights = model
        .light_type()
        .iter()
        .filter(|&&t| t != MjtLightType::mjLIGHT_SPOT && t != MjtLightType::mjLIGHT_DIRECTIONAL)
        .count();
    if other_lights > 0 {
        log::warn!(
            "the renderer of its own draws spot and directional lights only: {other_lights} \
             point or image light(s) left out; use --renderer mujoco for this world"
        );
    }
    if !undrawn.is_empty() {
        log::warn!(
            "the renderer of its own does not draw height fields or SDF geoms: {} left out \
             ({}); use --renderer mujoco for this world",
            undrawn.len(),
            undrawn.join(", ")
        );
    }
}

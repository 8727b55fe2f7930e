//! A headless OpenGL context on an EGL device (Mesa's llvmpipe here, an NVIDIA EGL device on
//! a GPU machine), with no X or Wayland. Surfaceless where the driver allows it, else on a
//! 1×1 pbuffer; MuJoCo renders into its own offscreen framebuffer either way.
//!
//! The context is `!Send`: it and every MuJoCo rendering object made while it is current
//! live on one thread. Renderers on many threads at once (the test harness's threads, a
//! suite's workers, a dataset build, the cameras drawn at once) share one EGL display,
//! opened on first use and kept for the life of the process. They make and free their
//! contexts one at a time and never while another thread draws (`one_at_a_time`, the
//! exclusive side of one lock); draw in parallel with other draws of the same renderer but
//! never beside the other renderer's (`drawing`, which takes that lock's shared side); issue
//! their draws and wait for them in parallel (`binning`, the shared side of a second lock),
//! and read their pixels back or upload a texture one at a time with no context drawing
//! (`mapping`, its exclusive side). The second lock is the cure: to map a resource, Mesa 22's
//! llvmpipe walks the resource lists of every context's scenes without a lock the other
//! contexts take while they bin draws or reset their scenes, and each crash here was a
//! SIGSEGV at one offset of `swrast_dri.so` (the walk, `lp_scene_is_resource_referenced` by
//! its code) reading a freed block. Before it: opening and closing contexts on several threads
//! at once crashed once in a few hundred episodes; with several contexts reading back at once,
//! two of four runs of `tests/rco_closed_loop.rs` crashed, one of eight with the making and
//! freeing kept apart, none of ten with the read-backs one at a time; with MuJoCo's renderer
//! and the renderer of its own side by side, `tests/own_renderer.rs` crashed in five of
//! nineteen runs (none of ten with the renderers' turns); and once in about forty lone
//! `rco bench-loop --renderer own` runs, a read-back beside another camera's draw.

use std::mem::ManuallyDrop;
use std::num::NonZeroU32;
use std::sync::{Condvar, Mutex, OnceLock, RwLock, RwLockReadGuard, RwLockWriteGuard};

use glutin::api::egl::config::Config;
use glutin::api::egl::context::PossiblyCurrentContext;
use glutin::api::egl::device::Device;
use glutin::api::egl::display::Display;
use glutin::api::egl::surface::Surface;
use glutin::config::{ConfigSurfaceTypes, ConfigTemplateBuilder};
use glutin::context::{ContextApi, ContextAttributesBuilder, GlProfile, Version};
use glutin::prelude::*;
use glutin::surface::{PbufferSurface, SurfaceAttributesBuilder};

use super::RenderError;
use super::preset::Renderer;

/// Contexts' lives (exclusive) against their draws (shared).
static LIFECYCLE: RwLock<()> = RwLock::new(());

/// Held while a GL context, or MuJoCo's objects in one, are made or freed: one thread at a
/// time in the whole process, and no thread drawing.
pub(super) fn one_at_a_time() -> RwLockWriteGuard<'static, ()> {
    // A panic while held poisons nothing that the lock protects (it guards no data).
    LIFECYCLE
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Contexts' scenes being built and drawn (shared) against resources mapped (exclusive).
static SCENES: RwLock<()> = RwLock::new(());

/// Held while a context issues its draws and waits for them (`glFinish`, `mjr_finish`): any
/// number of contexts at once, never while one maps a resource ([`mapping`]). Mesa 22's
/// llvmpipe, to map a resource (a read-back, a texture upload), walks the resource lists of
/// every context's scenes, without a lock those contexts take while they bin draws and reset
/// their scenes: a context drawing while another read back crashed there (a SIGSEGV in
/// `swrast_dri.so` reading a scene's freed block, at the same offset in each crash).
pub(super) fn binning() -> RwLockReadGuard<'static, ()> {
    SCENES
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Held while a context reads its pixels back or uploads a texture: one context at a time,
/// and none drawing ([`binning`]). Its own draws are finished first, so the read-back only
/// copies.
pub(super) fn mapping() -> RwLockWriteGuard<'static, ()> {
    SCENES
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The slot of `renderer` in [`Turns::waiting`], and the other renderer's.
fn slots(renderer: Renderer) -> (usize, usize) {
    match renderer {
        Renderer::Mujoco => (0, 1),
        Renderer::Own => (1, 0),
    }
}

/// Whose turn it is to draw: the renderer drawing now, how many of its draws are under way,
/// and how many draws of each renderer wait (MuJoCo's, the own).
#[derive(Debug)]
struct Turns {
    renderer: Option<Renderer>,
    inside: usize,
    waiting: [usize; 2],
}

static TURNS: Mutex<Turns> = Mutex::new(Turns {
    renderer: None,
    inside: 0,
    waiting: [0, 0],
});
static TURN_CHANGED: Condvar = Condvar::new();

/// A draw's turn (see [`drawing`]): held until dropped.
#[derive(Debug)]
pub(super) struct DrawTurn {
    // Dropped after the turn is given back (fields drop in order).
    _lifecycle: RwLockReadGuard<'static, ()>,
}

impl Drop for DrawTurn {
    fn drop(&mut self) {
        let mut turns = TURNS
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        turns.inside = turns.inside.saturating_sub(1);
        if turns.inside == 0 {
            turns.renderer = None;
            TURN_CHANGED.notify_all();
        }
    }
}

/// Held while a context of `renderer` draws and reads back: any number of threads of one
/// renderer at once, never beside a draw of the other renderer (a draw of MuJoCo's renderer
/// beside one of the renderer of its own crashed Mesa's software driver in a quarter of the
/// runs of `tests/own_renderer.rs`, while either alone on many threads did not), and never
/// while a context is made or freed. A renderer waiting gets the next turn: draws of the one
/// drawing that arrive after it wait too.
pub(super) fn drawing(renderer: Renderer) -> DrawTurn {
    let mut turns = TURNS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let (mine, theirs) = slots(renderer);
    turns.waiting[mine] += 1;
    while !(turns.renderer.is_none()
        || (turns.renderer == Some(renderer) && turns.waiting[theirs] == 0))
    {
        turns = TURN_CHANGED
            .wait(turns)
            .unwrap_or_else(std::sync::PoisonError::into_inner);
    }
    turns.waiting[mine] -= 1;
    turns.renderer = Some(renderer);
    turns.inside += 1;
    drop(turns);
    DrawTurn {
        _lifecycle: LIFECYCLE
            .read()
            .unwrap_or_else(std::sync::PoisonError::into_inner),
    }
}

/// The process's EGL display and the config its contexts use.
#[derive(Debug)]
struct SharedDisplay {
    display: Display,
    config: Config,
    name: String,
}

/// The display, found on first use; an error here is kept too (EGL does not appear later).
fn shared_display() -> Result<&'static SharedDisplay, RenderError> {
    static SHARED: OnceLock<Result<SharedDisplay, String>> = OnceLock::new();
    SHARED
        .get_or_init(find_display)
        .as_ref()
        .map_err(|detail| RenderError::NoEgl {
            detail: detail.clone(),
        })
}

/// The first EGL device whose display gives a config and a context.
fn find_display() -> Result<SharedDisplay, String> {
    let devices = Device::query_devices().map_err(|e| {
        format!(
            "EGL device enumeration failed ({e}); install Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) or an NVIDIA driver with EGL"
        )
    })?;
    let mut tried = Vec::new();
    for device in devices {
        let name = describe(&device);
        match display_on(&device) {
            Ok((display, config)) => {
                let shared = SharedDisplay {
                    display,
                    config,
                    name,
                };
                // A device that gives a display but no context is no use: try the next.
                match context_on(&shared) {
                    Ok((trial, _surface, _)) => {
                        if let Err(e) = trial.make_not_current_in_place() {
                            log::warn!("releasing the trial GL context: {e}");
                        }
                        return Ok(shared);
                    }
                    Err(e) => tried.push(format!("{}: {e}", shared.name)),
                }
            }
            Err(e) => tried.push(format!("{name}: {e}")),
        }
    }
    Err(if tried.is_empty() {
        "no EGL device found; install Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri)".into()
    } else {
        format!("no EGL device opened a context: {}", tried.join("; "))
    })
}

fn display_on(device: &Device) -> Result<(Display, Config), glutin::error::Error> {
    // SAFETY: the device comes from `query_devices`; no raw display handle is passed.
    let display = unsafe { Display::with_device(device, None)? };
    let template = ConfigTemplateBuilder::new()
        .with_surface_type(ConfigSurfaceTypes::PBUFFER)
        .with_alpha_size(0)
        .with_depth_size(24)
        .with_stencil_size(8)
        .build();
    // SAFETY: the display is valid and the template asks for ordinary attributes.
    let config = unsafe { display.find_configs(template)? }.next().ok_or(
        glutin::error::ErrorKind::NotSupported("no pbuffer-capable EGL config"),
    )?;
    Ok((display, config))
}

/// A new context on the shared display, current on this thread, with its pbuffer where
/// the driver cannot go surfaceless, and how a log line names it.
fn context_on(
    shared: &SharedDisplay,
) -> Result<
    (
        PossiblyCurrentContext,
        Option<Surface<PbufferSurface>>,
        String,
    ),
    glutin::error::Error,
> {
    let (display, config) = (&shared.display, &shared.config);
    let attrs = ContextAttributesBuilder::new()
        .with_profile(GlProfile::Compatibility)
        .with_context_api(ContextApi::OpenGl(Some(Version::new(2, 0))))
        .build(None);
    // Surfaceless first: no default framebuffer is needed.
    // SAFETY: display and config are valid and belong together.
    let context = unsafe { display.create_context(config, &attrs)? };
    if let Ok(context) = context.make_current_surfaceless() {
        return Ok((context, None, format!("{} (surfaceless)", shared.name)));
    }
    // SAFETY: as above.
    let context = unsafe { display.create_context(config, &attrs)? };
    let one = NonZeroU32::MIN;
    let surface_attrs = SurfaceAttributesBuilder::<PbufferSurface>::new().build(one, one);
    // SAFETY: display and config are valid; the size is non-zero.
    let surface = unsafe { display.create_pbuffer_surface(config, &surface_attrs)? };
    let context = context.make_current(&surface)?;
    Ok((context, Some(surface), format!("{} (pbuffer)", shared.name)))
}

/// A current-able headless GL context.
#[derive(Debug)]
pub struct HeadlessGl {
    /// Released and destroyed in `drop`, under `one_at_a_time`.
    context: ManuallyDrop<PossiblyCurrentContext>,
    surface: ManuallyDrop<Option<Surface<PbufferSurface>>>,
    device: String,
}

impl HeadlessGl {
    /// Opens a context on the process's EGL display (the first EGL device that gives one),
    /// current on this thread.
    ///
    /// # Errors
    /// [`RenderError::NoEgl`] when EGL is missing or no device opens a context, with what each
    /// device answered.
    pub fn open() -> Result<Self, RenderError> {
        let _one = one_at_a_time();
        let shared = shared_display()?;
        let (context, surface, device) = context_on(shared).map_err(|e| RenderError::NoEgl {
            detail: format!("{}: {e}", shared.name),
        })?;
        Ok(Self {
            context: ManuallyDrop::new(context),
            surface: ManuallyDrop::new(surface),
            device,
        })
    }

    /// Makes the context current on this thread.
    ///
    /// # Errors
    /// [`RenderError::Context`] when EGL refuses.
    pub fn make_current(&self) -> Result<(), RenderError> {
        let result = match &*self.surface {
            Some(surface) => self.context.make_current(surface),
            None => self.context.make_current_surfaceless(),
        };
        result.map_err(|e| RenderError::Context {
            detail: e.to_string(),
        })
    }

    /// Which device the context is on.
    pub fn device(&self) -> &str {
        &self.device
    }

    /// The address of a GL function, for a loader (`glow`); null where the driver lacks it.
    pub fn proc_address(&self, name: &std::ffi::CStr) -> *const std::ffi::c_void {
        match shared_display() {
            Ok(shared) => shared.display.get_proc_address(name),
            Err(_) => std::ptr::null(),
        }
    }
}

impl Drop for HeadlessGl {
    fn drop(&mut self) {
        let _one = one_at_a_time();
        // Not current anywhere when destroyed, so EGL frees it now, not at this thread's end.
        if let Err(e) = self.context.make_not_current_in_place() {
            log::warn!("releasing the GL context: {e}");
        }
        // SAFETY: each field is dropped once, here, and never used again.
        unsafe {
            ManuallyDrop::drop(&mut self.context);
            ManuallyDrop::drop(&mut self.surface);
        }
    }
}

/// A device as a log line names it.
fn describe(device: &Device) -> String {
    if let Some(path) = device.drm_device_node_path() {
        path.display().to_string()
    } else if device.extensions().contains("EGL_MESA_device_software") {
        "Mesa software device".to_owned()
    } else {
        device
            .name()
            .or(device.vendor())
            .unwrap_or("unnamed EGL device")
            .to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn draws_of_one_renderer_share_a_turn_and_never_meet_the_others() {
        // Threads of both renderers take turns many times; a draw counts itself in while it
        // holds the turn and checks that no draw of the other renderer is in.
        static INSIDE: [AtomicUsize; 2] = [AtomicUsize::new(0), AtomicUsize::new(0)];
        static MOST_AT_ONCE: [AtomicUsize; 2] = [AtomicUsize::new(0), AtomicUsize::new(0)];
        let met = AtomicUsize::new(0);
        std::thread::scope(|scope| {
            for t in 0..6 {
                let renderer = if t % 2 == 0 {
                    Renderer::Mujoco
                } else {
                    Renderer::Own
                };
                let met = &met;
                scope.spawn(move || {
                    let (mine, theirs) = slots(renderer);
                    for _ in 0..300 {
                        let _turn = drawing(renderer);
                        let now = INSIDE[mine].fetch_add(1, Ordering::SeqCst) + 1;
                        MOST_AT_ONCE[mine].fetch_max(now, Ordering::SeqCst);
                        if INSIDE[theirs].load(Ordering::SeqCst) > 0 {
                            met.fetch_add(1, Ordering::SeqCst);
                        }
                        std::thread::sleep(std::time::Duration::from_micros(50));
                        INSIDE[mine].fetch_sub(1, Ordering::SeqCst);
                    }
                });
            }
        });
        assert_eq!(met.load(Ordering::SeqCst), 0, "the renderers drew at once");
        // Three threads of a renderer did draw together at times (the turn is shared).
        assert!(
            MOST_AT_ONCE.iter().any(|m| m.load(Ordering::SeqCst) > 1),
            "draws of one renderer never shared a turn"
        );
    }
}

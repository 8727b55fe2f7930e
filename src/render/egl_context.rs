//! A headless OpenGL context on an EGL device (Mesa's llvmpipe here, an NVIDIA EGL device on
//! a GPU machine), with no X or Wayland. Surfaceless where the driver allows it, else on a
//! 1×1 pbuffer; MuJoCo renders into its own offscreen framebuffer either way.
//!
//! The context is `!Send`: it and every MuJoCo rendering object made while it is current
//! live on one thread. Renderers on many threads at once (the test harness's threads, a
//! suite's workers, a dataset build, the cameras drawn at once) share one EGL display,
//! opened on first use and kept for the life of the process. Every GL call of every context
//! is made under one lock (`gl_calls`), one thread at a time; only the wait for a context's
//! flushed draws is made without it (`gl_wait`), so one camera's rasterisation overlaps the
//! next one's binning.
//!
//! Why: in `llvmpipe_flush_resource` Mesa 22's llvmpipe walks the resource lists of every
//! context's scenes, holding a lock that those contexts do not take while they bin draws into
//! their scenes or free them. Draws call it, not only read-backs and uploads: under `gdb`, a
//! breakpoint on the walk stopped inside `mjr_render` in about half its hits, at a
//! constant-buffer update. Each crash here was a SIGSEGV at one offset of `swrast_dri.so`
//! (the walk, `lp_scene_is_resource_referenced` by its code) reading a freed block. Draws in
//! parallel with only read-backs and uploads kept apart (the cure before this one) still
//! crashed: once in the CI's run of `tests/fair_baselines.rs`, once in a lone closed-loop
//! episode. Before that: opening and closing contexts on several threads at once crashed once
//! in a few hundred episodes; several contexts reading back at once crashed two of four runs
//! of `tests/rco_closed_loop.rs`; MuJoCo's renderer beside the renderer of its own crashed
//! five of nineteen runs of `tests/own_renderer.rs`.

use std::mem::ManuallyDrop;
use std::num::NonZeroU32;
use std::sync::{Mutex, MutexGuard, OnceLock};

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

/// Every GL call of every context in the process, one thread at a time (see [`gl_calls`]).
static GL_CALLS: Mutex<()> = Mutex::new(());

/// Held around every GL call a context makes (made current, made and freed, its draws
/// issued and flushed, its pixels read back, its textures and buffers uploaded): one thread
/// in the whole process at a time. Only the wait for a context's flushed draws
/// ([`super::gl_wait::Issued::finish`]) is made without it, so one context's rasterisation
/// still overlaps another's binning. Mesa 22's llvmpipe walks the resource lists of every
/// context's scenes, with no lock that those contexts take while they change them, in each
/// `llvmpipe_flush_resource`: not only in read-backs and uploads but in draws too (a
/// constant-buffer update inside `mjr_render` does it).
pub(super) fn gl_calls() -> MutexGuard<'static, ()> {
    // A panic while held poisons nothing that the lock protects (it guards no data).
    GL_CALLS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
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
    /// Released and destroyed in `drop`, under `gl_calls`.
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
        let _gl = gl_calls();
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
        let _gl = gl_calls();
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

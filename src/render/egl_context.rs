//! A headless OpenGL context on an EGL device (Mesa's llvmpipe here, an NVIDIA EGL device on
//! a GPU machine), with no X or Wayland. Surfaceless where the driver allows it, else on a
//! 1×1 pbuffer; MuJoCo renders into its own offscreen framebuffer either way.
//!
//! The context is `!Send`: it and every MuJoCo rendering object made while it is current
//! live on one thread.

use std::num::NonZeroU32;

use glutin::api::egl::context::PossiblyCurrentContext;
use glutin::api::egl::device::Device;
use glutin::api::egl::display::Display;
use glutin::api::egl::surface::Surface;
use glutin::config::{ConfigSurfaceTypes, ConfigTemplateBuilder};
use glutin::context::{ContextApi, ContextAttributesBuilder, GlProfile, Version};
use glutin::prelude::*;
use glutin::surface::{PbufferSurface, SurfaceAttributesBuilder};

use super::RenderError;

/// A current-able headless GL context.
#[derive(Debug)]
pub struct HeadlessGl {
    context: PossiblyCurrentContext,
    surface: Option<Surface<PbufferSurface>>,
    device: String,
}

impl HeadlessGl {
    /// Opens a context on the first EGL device that gives one.
    ///
    /// # Errors
    /// [`RenderError::NoEgl`] when EGL is missing or no device opens a context, with what each
    /// device answered.
    pub fn open() -> Result<Self, RenderError> {
        let devices = Device::query_devices().map_err(|e| RenderError::NoEgl {
            detail: format!(
                "EGL device enumeration failed ({e}); install Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) or an NVIDIA driver with EGL"
            ),
        })?;
        let mut tried = Vec::new();
        for device in devices {
            let name = describe(&device);
            match Self::on_device(&device, &name) {
                Ok(gl) => return Ok(gl),
                Err(e) => tried.push(format!("{name}: {e}")),
            }
        }
        Err(RenderError::NoEgl {
            detail: if tried.is_empty() {
                "no EGL device found; install Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri)"
                    .into()
            } else {
                format!("no EGL device opened a context: {}", tried.join("; "))
            },
        })
    }

    fn on_device(device: &Device, name: &str) -> Result<Self, glutin::error::Error> {
        // SAFETY: the device comes from `query_devices`; no raw display handle is passed.
        let display = unsafe { Display::with_device(device, None)? };
        let attrs = ContextAttributesBuilder::new()
            .with_profile(GlProfile::Compatibility)
            .with_context_api(ContextApi::OpenGl(Some(Version::new(2, 0))))
            .build(None);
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

        // Surfaceless first: no default framebuffer is needed.
        // SAFETY: display and config are valid and belong together.
        let context = unsafe { display.create_context(&config, &attrs)? };
        if let Ok(context) = context.make_current_surfaceless() {
            return Ok(Self {
                context,
                surface: None,
                device: format!("{name} (surfaceless)"),
            });
        }
        // SAFETY: as above.
        let context = unsafe { display.create_context(&config, &attrs)? };
        let one = NonZeroU32::MIN;
        let surface_attrs = SurfaceAttributesBuilder::<PbufferSurface>::new().build(one, one);
        // SAFETY: display and config are valid; the size is non-zero.
        let surface = unsafe { display.create_pbuffer_surface(&config, &surface_attrs)? };
        let context = context.make_current(&surface)?;
        Ok(Self {
            context,
            surface: Some(surface),
            device: format!("{name} (pbuffer)"),
        })
    }

    /// Makes the context current on this thread.
    ///
    /// # Errors
    /// [`RenderError::Context`] when EGL refuses.
    pub fn make_current(&self) -> Result<(), RenderError> {
        let result = match &self.surface {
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

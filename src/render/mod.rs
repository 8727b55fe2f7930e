//! Headless rendering of the ego car's three cameras (left, front, right): RGB, metric
//! depth and object segmentation, through EGL with no display server, plus writing them
//! as PNG files, one camera after another or several at once; the pinhole camera model every
//! reader of the frames shares.

pub mod camera_renderer;
mod draw_target;
pub(crate) mod egl_context;
pub mod frame;
pub mod frustum;
mod gl_target;
mod gl_wait;
pub mod image_files;
mod lod;
pub mod objects;
mod own;
pub mod parallel;
pub mod pinhole;
pub mod preset;
mod scene_view;
pub mod triangles;

pub use camera_renderer::{CameraFrame, CameraRenderer, Passes};
pub use objects::{ObjectInfo, ObjectTable, VisibleObject, visible_objects};
pub use parallel::ParallelRenderer;
pub use pinhole::Pinhole;
pub use preset::{LodBudget, RenderConfig, RenderPreset, Renderer, Tessellation};
pub use triangles::ClassTriangles;

/// Rendering errors.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No headless GL context could be opened.
    #[error("no headless OpenGL context: {detail}")]
    NoEgl {
        /// What EGL and each device said.
        detail: String,
    },
    /// The GL context failed after it was opened.
    #[error("OpenGL context error: {detail}")]
    Context {
        /// The driver's message.
        detail: String,
    },
    /// The resolution is zero or larger than 4096.
    #[error("image size {width}x{height} is not renderable (1..=4096 on each side)")]
    BadResolution {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// A camera id beyond the model's cameras.
    #[error("camera {id} does not exist (the model has {count})")]
    NoSuchCamera {
        /// The id asked for.
        id: usize,
        /// How many there are.
        count: usize,
    },
    /// An image file could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
}

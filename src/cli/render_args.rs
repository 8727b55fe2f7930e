//! The cameras' flags (`--width`, `--height`, `--preset`, `--lod-px`, `--renderer`).

use crate::render::{LodBudget, RenderConfig, RenderPreset, Renderer};

/// The cameras' image size and render preset.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// Image width (px).
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Image height (px).
    #[arg(long, default_value_t = 240)]
    pub height: u32,
    /// Render preset.
    #[arg(long, value_enum, default_value_t = RenderPreset::Fast)]
    pub preset: RenderPreset,
    /// Levels of detail: draw far people and tree crowns with coarse meshes (14 slices
    /// instead of 28) where that moves their outline by at most this many pixels (more
    /// than 0, at most 8). Off by default: the images then change along far outlines, and
    /// so may an episode's path (docs/closed-loop.md, *Levels of detail*).
    #[arg(long, value_name = "PX")]
    pub lod_px: Option<LodBudget>,
    /// Which renderer draws the cameras: MuJoCo's (the reference, two passes per camera) or
    /// the renderer of its own (one pass for colour, object id and depth; fast preset only;
    /// docs/architecture.md, *The renderer of its own*).
    #[arg(long, value_enum, default_value_t = Renderer::Mujoco)]
    pub renderer: Renderer,
}

impl RenderArgs {
    /// The render configuration.
    pub fn config(&self) -> RenderConfig {
        RenderConfig {
            width: self.width,
            height: self.height,
            preset: self.preset,
            lod: self.lod_px,
            renderer: self.renderer,
        }
    }
}

/// How the closed loop draws its cameras.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct RenderThreadsArgs {
    /// Cameras drawn at once: 0 (the default) draws every rendered camera at once, 1 one
    /// after another. MuJoCo's renderer draws each by a GL context on a thread of its own;
    /// the renderer of its own draws them all in one context without waiting between them.
    /// Their GL calls still take turns (one lock in the process); what overlaps is one
    /// camera's rasterising with the next one's binning. The images are the same.
    #[arg(long, default_value_t = 0)]
    pub render_threads: usize,
}

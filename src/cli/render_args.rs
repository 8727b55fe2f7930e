//! The cameras' flags (`--width`, `--height`, `--preset`).

use crate::render::{RenderConfig, RenderPreset};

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
}

impl RenderArgs {
    /// The render configuration.
    pub fn config(&self) -> RenderConfig {
        RenderConfig {
            width: self.width,
            height: self.height,
            preset: self.preset,
        }
    }
}

/// How the closed loop draws its cameras.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct RenderThreadsArgs {
    /// Cameras drawn at once, each by a GL context on a thread of its own: 0 (the default)
    /// draws every rendered camera at once, 1 one after another. The images are the same.
    #[arg(long, default_value_t = 0)]
    pub render_threads: usize,
}

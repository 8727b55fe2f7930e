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

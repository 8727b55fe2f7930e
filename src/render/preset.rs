//! Render presets and resolution.

use serde::{Deserialize, Serialize};

/// How much image quality to pay for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum RenderPreset {
    /// No shadows, no reflections, no multisampling: the default, for closed-loop runs.
    #[default]
    Fast,
    /// Shadows, reflections and 4× multisampling: for figures and videos.
    Quality,
}

impl RenderPreset {
    /// Whether shadows are drawn.
    pub fn shadows(self) -> bool {
        matches!(self, Self::Quality)
    }

    /// Whether reflections are drawn.
    pub fn reflections(self) -> bool {
        matches!(self, Self::Quality)
    }

    /// Multisample count of the offscreen buffer.
    pub fn msaa_samples(self) -> i32 {
        match self {
            Self::Fast => 0,
            Self::Quality => 4,
        }
    }

    /// The preset's name.
    pub fn label(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Quality => "quality",
        }
    }
}

/// Image size and preset of every camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RenderConfig {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Preset.
    pub preset: RenderPreset,
}

impl Default for RenderConfig {
    /// 320×240, fast preset.
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            preset: RenderPreset::Fast,
        }
    }
}

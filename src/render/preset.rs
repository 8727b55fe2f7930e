//! Render presets and resolution.

use serde::{Deserialize, Serialize};

/// How much image quality to pay for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum RenderPreset {
    /// No shadows, no reflections, no multisampling, single-quad box faces and view-frustum
    /// culling: the default, for closed-loop runs.
    #[default]
    Fast,
    /// Shadows, reflections, 4× multisampling and MuJoCo's default tessellation: for
    /// figures and videos.
    Quality,
}

/// How finely MuJoCo tessellates shapes for drawing (`visual/quality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tessellation {
    /// Slices around cylinders, capsules, spheres and ellipsoids (MuJoCo's default: 28).
    pub slices: i32,
    /// Stacks along them (default 16).
    pub stacks: i32,
    /// Quads per side of a box face (default 4).
    pub quads: i32,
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

    /// The tessellation to draw with; `None` keeps the model's own. The fast preset draws box
    /// faces as single quads instead of MuJoCo's 4×4 (a box is 12 triangles, not 192): on a
    /// software rasteriser the vertex work is most of a frame, and a flat face under
    /// directional light looks the same. Round shapes keep MuJoCo's 28 slices: coarser ones
    /// (12) made rendering 2.3× faster but changed pedestrian silhouettes enough to change
    /// what LLM-RCO's rules reasoner decided on the pedestrian-deficit fixture.
    pub fn tessellation(self) -> Option<Tessellation> {
        match self {
            Self::Fast => Some(Tessellation {
                slices: 28,
                stacks: 16,
                quads: 1,
            }),
            Self::Quality => None,
        }
    }

    /// Whether geoms outside a camera's view are dropped before drawing. Only without
    /// shadows and reflections, which draw what the camera does not see; the images are
    /// the same either way.
    pub fn culls_to_frustum(self) -> bool {
        !self.shadows() && !self.reflections()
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

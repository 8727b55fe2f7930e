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

/// Which renderer draws the cameras.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    clap::ValueEnum,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Renderer {
    /// MuJoCo's own renderer: a colour pass and a segmentation pass per camera, one draw
    /// per geom. The reference.
    #[default]
    Mujoco,
    /// The renderer of its own (`render::own`): one pass per camera for colour, object id
    /// and depth, the geoms that never move drawn from one buffer. Fast preset only.
    Own,
}

impl Renderer {
    /// Whether this is MuJoCo's renderer (the default, left out of written configurations).
    pub fn is_mujoco(&self) -> bool {
        matches!(self, Self::Mujoco)
    }

    /// Whether the cameras drawn at once share one GL context and thread, their draws
    /// overlapping in it (the renderer of its own), rather than a context and a thread each
    /// (MuJoCo's renderer, whose offscreen buffer is one per context). See `render::parallel`.
    pub fn draws_cameras_in_one_context(self) -> bool {
        matches!(self, Self::Own)
    }

    /// The renderer's name.
    pub fn label(self) -> &'static str {
        match self {
            Self::Mujoco => "mujoco",
            Self::Own => "own",
        }
    }
}

/// Image size, preset, levels of detail and renderer of every camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RenderConfig {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Preset.
    pub preset: RenderPreset,
    /// Draw far meshes with coarse twins (people, tree crowns) as those, within this budget
    /// (`render::lod`); `None` (the default) draws every mesh as it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lod: Option<LodBudget>,
    /// Which renderer draws (MuJoCo's by default).
    #[serde(default, skip_serializing_if = "Renderer::is_mujoco")]
    pub renderer: Renderer,
}

/// The most, in pixels, that drawing a far mesh as its coarse twin may move its outline:
/// a positive, finite number of at most [`LodBudget::MAX_PX`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "f32", into = "f32")]
pub struct LodBudget(f32);

impl LodBudget {
    /// The largest budget accepted (px).
    pub const MAX_PX: f32 = 8.0;

    /// A budget of `px` pixels.
    ///
    /// # Errors
    /// A message when `px` is not in (0, [`LodBudget::MAX_PX`]].
    pub fn new(px: f32) -> Result<Self, String> {
        if px.is_finite() && px > 0.0 && px <= Self::MAX_PX {
            Ok(Self(px))
        } else {
            Err(format!(
                "a level-of-detail budget must be more than 0 and at most {} px, not {px}",
                Self::MAX_PX
            ))
        }
    }

    /// The budget (px).
    pub fn px(self) -> f32 {
        self.0
    }
}

// Budgets are finite by construction, so equality is total.
impl Eq for LodBudget {}

impl TryFrom<f32> for LodBudget {
    type Error = String;
    fn try_from(px: f32) -> Result<Self, String> {
        Self::new(px)
    }
}

impl From<LodBudget> for f32 {
    fn from(b: LodBudget) -> f32 {
        b.0
    }
}

impl std::str::FromStr for LodBudget {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let px: f32 = s
            .trim()
            .parse()
            .map_err(|e| format!("{s:?} is not a number of pixels: {e}"))?;
        Self::new(px)
    }
}

impl Default for RenderConfig {
    /// 320×240, fast preset.
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            preset: RenderPreset::Fast,
            lod: None,
            renderer: Renderer::Mujoco,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_is_a_positive_finite_number_of_pixels_up_to_the_most() {
        assert_eq!("0.5".parse::<LodBudget>().map(LodBudget::px), Ok(0.5));
        assert_eq!(LodBudget::new(8.0).map(LodBudget::px), Ok(8.0));
        for bad in ["0", "-1", "8.5", "NaN", "inf", "half"] {
            assert!(bad.parse::<LodBudget>().is_err(), "{bad}");
        }
        // Read and written as a plain number; off when absent.
        let config: RenderConfig =
            serde_json::from_str(r#"{"width": 320, "height": 240, "preset": "fast", "lod": 1.5}"#)
                .expect("reads");
        assert_eq!(config.lod.map(LodBudget::px), Some(1.5));
        let json = serde_json::to_value(RenderConfig::default()).expect("writes");
        assert!(json.get("lod").is_none(), "{json}");
        assert!(serde_json::from_str::<LodBudget>("0").is_err());
    }
}

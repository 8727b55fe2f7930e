//! What a render produces: which images a render is asked for ([`Passes`]) and one camera's
//! images ([`CameraFrame`]).

/// Which images a render produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Passes {
    /// The colour image.
    pub rgb: bool,
    /// Metric depth (read with the colour pass).
    pub depth: bool,
    /// Object segmentation (a second pass).
    pub segmentation: bool,
}

impl Passes {
    /// Everything.
    pub const ALL: Passes = Passes {
        rgb: true,
        depth: true,
        segmentation: true,
    };
    /// What perception uses: colour, depth and segmentation.
    pub const PERCEPTION: Passes = Passes::ALL;
    /// Colour only.
    pub const RGB: Passes = Passes {
        rgb: true,
        depth: false,
        segmentation: false,
    };
}

/// One camera's images. Row-major, top row first.
#[derive(Debug, Clone, Default)]
pub struct CameraFrame {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB, 3 bytes per pixel (empty if not rendered).
    pub rgb: Vec<u8>,
    /// Distance along the optical axis (m) per pixel (empty if not rendered).
    pub depth_m: Vec<f32>,
    /// Object index per pixel ([`ObjectTable`](super::ObjectTable)), −1 for sky (empty if not rendered).
    pub segmentation: Vec<i32>,
}

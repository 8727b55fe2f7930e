//! Charts as PNG files, for reports: grouped bar charts in stacked panels (the dataset's
//! statistics, the VLM benchmark's per-class accuracy like the paper's hazard-inference
//! figure, and later suite reports). Drawn by `plotters` into an RGB buffer, with text from a
//! font embedded in the binary (`epaint_default_fonts`' Hack), so no system font is needed;
//! encoded with `png` and written atomically.
//!
//! | file | owns |
//! |---|---|
//! | [`bars`] | the grouped bar chart: panels, groups, series, value labels, legend |

pub mod bars;

use std::path::Path;
use std::sync::OnceLock;

pub use bars::{BarChart, BarPanel, BarSeries};

/// The font family the charts ask for.
const FAMILY: &str = "sans-serif";

/// Why a chart could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The chart has nothing to draw or a bad size.
    #[error("chart: {0}")]
    Shape(String),
    /// plotters failed.
    #[error("drawing the chart: {0}")]
    Draw(String),
    /// The file could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
}

/// Registers the embedded font once for the whole process.
fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font(
            FAMILY,
            plotters::style::FontStyle::Normal,
            epaint_default_fonts::HACK_REGULAR,
        )
        .map_err(|_| "the embedded font does not parse".to_owned())
    })
    .clone()
    .map_err(PlotError::Draw)
}

/// An RGB image encoded as PNG.
///
/// # Errors
/// [`PlotError::Draw`] when the encoder fails.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| PlotError::Draw(e.to_string()))?;
        w.write_image_data(rgb)
            .map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(out)
}

/// Writes `bytes` to `path` atomically (a temporary file beside it, renamed into place), with
/// the mode `File::create` would give (the umask applies), not a temporary file's 0600.
///
/// # Errors
/// [`PlotError::Write`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| err(&e))?;
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| err(&e))?;
    std::io::Write::write_all(&mut tmp, bytes).map_err(|e| err(&e))?;
    tmp.persist(path).map_err(|e| err(&e.error))?;
    Ok(())
}

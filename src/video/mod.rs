//! Offscreen video of an episode (`rco run --video out.mp4`): per perception frame a three-view
//! mosaic (left, front, right, as the agent saw them) with overlays — detection boxes (yellow),
//! deficit regions (red), and a strip below with throttle (green), brake (red) and steer bars
//! and the speed in km/h — encoded to H.264 with OpenH264 (the `openh264` crate builds its bundled
//! sources) and muxed into MP4 by the pure-Rust `mp4` crate. Frame rate = the perception rate.
//!
//! Built with the `video` cargo feature (on by default).

pub mod mosaic;

#[cfg(feature = "video")]
mod h264_mp4;
#[cfg(feature = "video")]
pub use h264_mp4::VideoWriter;

#[cfg(not(feature = "video"))]
mod disabled;
#[cfg(not(feature = "video"))]
pub use disabled::VideoWriter;

/// Why video failed.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// This build has no video.
    #[error(
        "video needs the `video` cargo feature, which this build has off: `scripts/main --video FILE` builds it, or `cargo build --release` (default features)"
    )]
    NotBuilt,
    /// The encoder failed.
    #[error("H.264 encoder: {0}")]
    Encoder(String),
    /// The file could not be written.
    #[error("writing {path}: {message}")]
    Io {
        /// Path.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
}

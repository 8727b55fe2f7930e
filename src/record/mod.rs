//! Episodes streamed to Rerun (`rco run --record FILE.rrd`, `--connect [URL]`): the cameras as
//! the agent sees them, detections and the deficit regions the verifier found, the 3-D world
//! (lanes, buildings, route, ego and trail, actors by class, light states), time series of the
//! car and of LLM-RCO's constraints, and events (infractions, hand-overs, plans, denials), on
//! the timelines `sim_time` and `tick`.
//!
//! Entity paths (stable; docs/recording.md lists them):
//!
//! | path | what |
//! |---|---|
//! | `world/map/lanes`, `world/map/buildings`, `world/route` | static map |
//! | `world/ego`, `world/ego/trail` | the car and where it went |
//! | `world/actors`, `world/lights` | every actor as a box coloured by class; lamps by state |
//! | `world/cameras/{left,front,right}` | camera pose and intrinsics (pinhole) |
//! | `world/cameras/{c}/rgb` | the frame as the agent sees it, deficit painted |
//! | `world/cameras/{c}/clean`, `…/segmentation` (class ids), `…/depth` (m) | on demand (`--record-clean`) |
//! | `world/cameras` | the segmentation classes (annotation context) |
//! | `world/cameras/{c}/detections`, `…/deficits` | 2-D boxes |
//! | `plots/{speed_mps,throttle,brake,steer,accel_x_mps2,yaw_rate_rps,route_completion}` | series |
//! | `plots/constraints/{name}` | 1 while a safety constraint fires |
//! | `events/infractions`, `events/rco`, `events/scenarios` | text logs |
//! | `events/llm` | each LLM call: prompt, replies, outcome; images as references to the frames |
//!
//! The recording carries a viewer layout (a blueprint) from `viz/blueprint.toml` unless the
//! configuration names another file or none ([`LayoutChoice`]).
//!
//! Scalars and boxes are batched by the SDK; the recorder flushes every `flush_every_ticks` and
//! at every infraction, with a short timeout, so a crashed episode keeps what it logged; a viewer
//! that does not listen makes flushes time out, which is logged once and never fails the episode.
//!
//! Built with the `record` cargo feature (on by default); without it [`Recorder::new`] says so.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub mod layout;
pub use layout::{Layout, LayoutChoice, LayoutError};

/// What to record and where.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordConfig {
    /// Save to this `.rrd` file.
    pub path: Option<PathBuf>,
    /// Stream to a running viewer at this gRPC URL (`rerun+http://127.0.0.1:9876/proxy`).
    pub connect: Option<String>,
    /// Also log the clean frames, segmentation and depth.
    pub clean_frames: bool,
    /// Flush this often (ticks of the control loop; 0: the default, 100).
    pub flush_every_ticks: u64,
    /// The viewer layout sent with the recording (default: `viz/blueprint.toml`).
    pub layout: LayoutChoice,
}

impl RecordConfig {
    /// Whether anything is to be recorded.
    pub fn enabled(&self) -> bool {
        self.path.is_some() || self.connect.is_some()
    }
}

/// The default viewer URL for `--connect` without one.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Why recording could not start.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// This binary was built without the `record` feature.
    #[error(
        "recording needs the `record` cargo feature, which this build has off: `scripts/main --record FILE` builds it, or `cargo build --release` (default features)"
    )]
    NotBuilt,
    /// The SDK refused.
    #[error("Rerun: {0}")]
    Sdk(String),
    /// The layout file is unreadable or invalid.
    #[error(transparent)]
    Layout(#[from] LayoutError),
}

/// One camera's frame for the recording.
#[derive(Debug, Clone, Copy)]
pub struct CameraLog<'a> {
    /// `left`, `front`, `right`.
    pub label: &'a str,
    /// The camera in the world at the frame.
    pub world_from_camera: crate::render::Pinhole,
    /// The frame as the agent saw it (deficit painted).
    pub frame: &'a crate::render::CameraFrame,
    /// The clean RGB, if kept.
    pub clean_rgb: Option<&'a [u8]>,
}

/// A 2-D box with a label.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledBox {
    /// The box.
    pub bbox: crate::deficit::PixelBox,
    /// Label.
    pub label: String,
}

/// A box in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldBox {
    /// Centre (m).
    pub centre: [f64; 3],
    /// Half sizes (m).
    pub half: [f64; 3],
    /// Heading (rad).
    pub yaw_rad: f64,
    /// Colour.
    pub rgb: [u8; 3],
    /// Label.
    pub label: String,
}

/// The car's series at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickSeries {
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Throttle.
    pub throttle: f64,
    /// Brake.
    pub brake: f64,
    /// Steer.
    pub steer: f64,
    /// Longitudinal acceleration (m/s²).
    pub accel_x_mps2: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate_rps: f64,
    /// Route completion (%).
    pub route_completion: f64,
}

/// Quaternion (x, y, z, w) of a row-major rotation matrix.
pub fn quaternion_of(m: &[f64; 9]) -> [f64; 4] {
    let (m00, m01, m02, m10, m11, m12, m20, m21, m22) =
        (m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
    let trace = m00 + m11 + m22;
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s]
    } else if m00 > m11 && m00 > m22 {
        let s = (1.0 + m00 - m11 - m22).sqrt() * 2.0;
        [0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s]
    } else if m11 > m22 {
        let s = (1.0 + m11 - m00 - m22).sqrt() * 2.0;
        [(m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s]
    } else {
        let s = (1.0 + m22 - m00 - m11).sqrt() * 2.0;
        [(m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s]
    };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

#[cfg(feature = "record")]
pub mod blueprint;
#[cfg(feature = "record")]
mod rerun_recorder;
#[cfg(feature = "record")]
pub use rerun_recorder::Recorder;

#[cfg(not(feature = "record"))]
mod disabled;
#[cfg(not(feature = "record"))]
pub use disabled::Recorder;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternions_of_rotations_about_z() {
        for yaw in [0.0f64, 0.7, -2.0, 3.1] {
            let (s, c) = yaw.sin_cos();
            let q = quaternion_of(&[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
            let (hs, hc) = (yaw / 2.0).sin_cos();
            let want = [0.0, 0.0, hs, hc];
            let same = (0..4).all(|i| (q[i] - want[i]).abs() < 1e-9);
            let opposite = (0..4).all(|i| (q[i] + want[i]).abs() < 1e-9);
            assert!(same || opposite, "{yaw}: {q:?} vs {want:?}");
        }
        // A camera looking along +x (right = −y, up = +z, back = −x): a proper rotation.
        let q = quaternion_of(&[0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert!((q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-9);
    }
}

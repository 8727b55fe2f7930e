//! The recorder on the `rerun` SDK: a recording stream saving to a file, streaming to a viewer
//! over gRPC, or both; every logging error is swallowed after the first is reported, so a
//! recording problem never ends an episode.

use std::cell::Cell;
use std::time::Duration;

use super::{
    CameraLog, DEFAULT_CONNECT_URL, LabelledBox, RecordConfig, RecordError, TickSeries, WorldBox,
    quaternion_of,
};

/// The recorder.
pub struct Recorder {
    rec: rerun::RecordingStream,
    clean_frames: bool,
    warned: Cell<bool>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").finish_non_exhaustive()
    }
}

fn quat(m: &[f64; 9]) -> rerun::Quaternion {
    let q = quaternion_of(m);
    rerun::Quaternion::from_xyzw([q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32])
}

fn yaw_quat(yaw: f64) -> rerun::Quaternion {
    let (s, c) = (yaw / 2.0).sin_cos();
    rerun::Quaternion::from_xyzw([0.0, 0.0, s as f32, c as f32])
}

fn colour(rgb: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])
}

impl Recorder {
    /// A recorder for `config`, naming the recording `name`.
    ///
    /// # Errors
    /// When the file cannot be created or the stream cannot start.
    pub fn new(config: &RecordConfig, name: &str) -> Result<Self, RecordError> {
        let builder = rerun::RecordingStreamBuilder::new("rco").recording_name(name);
        let sdk = |e: &dyn std::fmt::Display| RecordError::Sdk(e.to_string());
        let rec = match (&config.path, &config.connect) {
            (Some(path), None) => builder.save(path).map_err(|e| sdk(&e))?,
            (None, Some(url)) => {
                let url = if url.is_empty() { DEFAULT_CONNECT_URL } else { url };
                builder.connect_grpc_opts(url).map_err(|e| sdk(&e))?
            }
            (Some(path), Some(url)) => {
                let url = if url.is_empty() { DEFAULT_CONNECT_URL } else { url };
                let rec = builder.buffered().map_err(|e| sdk(&e))?;
                let file = rerun::sink::FileSink::new(path).map_err(|e| sdk(&e))?;
                let grpc = rerun::sink::GrpcSink::new(
                    url.parse::<rerun::external::re_uri::ProxyUri>()
                        .map_err(|e| sdk(&e))?,
                );
                rec.set_sinks((file, grpc));
                rec
            }
            (None, None) => return Err(RecordError::Sdk("nothing to record to".into())),
        };
        Ok(Self {
            rec,
            clean_frames: config.clean_frames,
            warned: Cell::new(false),
        })
    }

    fn ok<T, E: std::fmt::Display>(&self, r: Result<T, E>) {
        if let Err(e) = r
            && !self.warned.replace(true)
        {
            log::warn!("recording: {e} (further recording errors are not reported)");
        }
    }

    /// Sets both timelines.
    pub fn set_time(&self, t: f64, tick: i64) {
        self.rec.set_time_sequence("tick", tick);
        self.rec
            .set_time("sim_time", Duration::from_secs_f64(t.max(0.0)));
    }

    /// The static map: lane centre lines, buildings, the route.
    pub fn map(&self, lanes: &[Vec<[f64; 2]>], buildings: &[WorldBox], route: &[[f64; 2]]) {
        let strips: Vec<Vec<[f32; 3]>> = lanes
            .iter()
            .map(|l| l.iter().map(|p| [p[0] as f32, p[1] as f32, 0.02]).collect())
            .collect();
        self.ok(self.rec.log_static(
            "world/map/lanes",
            &rerun::LineStrips3D::new(strips)
                .with_colors([rerun::Color::from_rgb(160, 160, 160)])
                .with_radii([0.05f32]),
        ));
        self.ok(self.rec.log_static("world/map/buildings", &boxes(buildings)));
        let route: Vec<[f32; 3]> = route.iter().map(|p| [p[0] as f32, p[1] as f32, 0.05]).collect();
        self.ok(self.rec.log_static(
            "world/route",
            &rerun::LineStrips3D::new([route])
                .with_colors([rerun::Color::from_rgb(40, 120, 255)])
                .with_radii([0.15f32]),
        ));
    }

    /// One perception frame of the three cameras.
    pub fn cameras(
        &self,
        cams: &[CameraLog<'_>],
        detections: &[Vec<LabelledBox>],
        deficits: &[Vec<LabelledBox>],
    ) {
        for (i, c) in cams.iter().enumerate() {
            let base = format!("world/cameras/{}", c.label);
            let f = c.frame;
            self.ok(self.rec.log(
                base.as_str(),
                &rerun::Transform3D::from_translation_rotation(
                    [c.pos[0] as f32, c.pos[1] as f32, c.pos[2] as f32],
                    quat(&c.mat),
                ),
            ));
            self.ok(self.rec.log(
                base.as_str(),
                &rerun::Pinhole::from_focal_length_and_resolution(
                    [c.focal_px as f32, c.focal_px as f32],
                    [f.width as f32, f.height as f32],
                )
                .with_camera_xyz(rerun::components::ViewCoordinates::RUB)
                .with_image_plane_distance(2.0f32),
            ));
            if !f.rgb.is_empty() {
                self.ok(self.rec.log(
                    format!("{base}/rgb"),
                    &rerun::Image::from_rgb24(f.rgb.clone(), [f.width, f.height]),
                ));
            }
            if self.clean_frames {
                if let Some(clean) = c.clean_rgb {
                    self.ok(self.rec.log(
                        format!("{base}/clean"),
                        &rerun::Image::from_rgb24(clean.to_vec(), [f.width, f.height]),
                    ));
                }
                if !f.depth_m.is_empty() {
                    let grey: Vec<u8> = f
                        .depth_m
                        .iter()
                        .flat_map(|&d| {
                            let v = (255.0 * (1.0 - (d / 80.0).clamp(0.0, 1.0))) as u8;
                            [v, v, v]
                        })
                        .collect();
                    self.ok(self.rec.log(
                        format!("{base}/depth"),
                        &rerun::Image::from_rgb24(grey, [f.width, f.height]),
                    ));
                }
            }
            for (path, list, rgb) in [
                ("detections", detections.get(i), [255, 220, 0]),
                ("deficits", deficits.get(i), [255, 40, 40]),
            ] {
                let list = list.map_or(&[][..], Vec::as_slice);
                let mins: Vec<(f32, f32)> =
                    list.iter().map(|b| (b.bbox.x0 as f32, b.bbox.y0 as f32)).collect();
                let sizes: Vec<(f32, f32)> = list
                    .iter()
                    .map(|b| ((b.bbox.x1 - b.bbox.x0) as f32, (b.bbox.y1 - b.bbox.y0) as f32))
                    .collect();
                self.ok(self.rec.log(
                    format!("{base}/{path}"),
                    &rerun::Boxes2D::from_mins_and_sizes(mins, sizes)
                        .with_labels(list.iter().map(|b| b.label.clone()))
                        .with_colors([colour(rgb)]),
                ));
            }
        }
    }

    /// The ego, its trail, the actors and the lights.
    pub fn world(
        &self,
        ego: &WorldBox,
        trail: Option<&[[f64; 2]]>,
        actors: &[WorldBox],
        lights: &[([f64; 3], [u8; 3], String)],
    ) {
        self.ok(self.rec.log("world/ego", &boxes(std::slice::from_ref(ego))));
        if let Some(trail) = trail {
            let pts: Vec<[f32; 3]> = trail.iter().map(|p| [p[0] as f32, p[1] as f32, 0.1]).collect();
            self.ok(self.rec.log(
                "world/ego/trail",
                &rerun::LineStrips3D::new([pts])
                    .with_colors([rerun::Color::from_rgb(255, 120, 0)])
                    .with_radii([0.1f32]),
            ));
        }
        self.ok(self.rec.log("world/actors", &boxes(actors)));
        self.ok(self.rec.log(
            "world/lights",
            &rerun::Points3D::new(
                lights
                    .iter()
                    .map(|(p, _, _)| [p[0] as f32, p[1] as f32, p[2] as f32]),
            )
            .with_colors(lights.iter().map(|(_, c, _)| colour(*c)))
            .with_labels(lights.iter().map(|(_, _, l)| l.clone()))
            .with_radii([0.6f32]),
        ));
    }

    /// Which safety constraints fired this tick (while LLM-RCO drives).
    pub fn series_constraints(&self, constraints: &[(&str, bool)]) {
        self.series_inner(None, constraints);
    }

    /// The car's series and which constraints fired.
    pub fn series(&self, s: &TickSeries, constraints: &[(&str, bool)]) {
        self.series_inner(Some(s), constraints);
    }

    fn series_inner(&self, s: Option<&TickSeries>, constraints: &[(&str, bool)]) {
        let Some(s) = s else {
            for (name, on) in constraints {
                self.ok(self.rec.log(
                    format!("plots/constraints/{name}"),
                    &rerun::Scalars::single(if *on { 1.0 } else { 0.0 }),
                ));
            }
            return;
        };
        for (name, v) in [
            ("speed_mps", s.speed_mps),
            ("throttle", s.throttle),
            ("brake", s.brake),
            ("steer", s.steer),
            ("accel_x_mps2", s.accel_x_mps2),
            ("yaw_rate_rps", s.yaw_rate_rps),
            ("route_completion", s.route_completion),
        ] {
            self.ok(self.rec.log(format!("plots/{name}"), &rerun::Scalars::single(v)));
        }
        for (name, on) in constraints {
            self.ok(self.rec.log(
                format!("plots/constraints/{name}"),
                &rerun::Scalars::single(if *on { 1.0 } else { 0.0 }),
            ));
        }
    }

    /// A text event under `path` (`events/...`).
    pub fn event(&self, path: &str, text: &str, warn: bool) {
        let level = if warn {
            rerun::TextLogLevel::WARN
        } else {
            rerun::TextLogLevel::INFO
        };
        self.ok(self
            .rec
            .log(path, &rerun::TextLog::new(text).with_level(level)));
    }

    /// Flushes what is batched, waiting at most half a second.
    pub fn flush(&self) {
        self.ok(self.rec.flush_with_timeout(Duration::from_millis(500)));
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.flush();
    }
}

fn boxes(list: &[WorldBox]) -> rerun::Boxes3D {
    rerun::Boxes3D::from_centers_and_half_sizes(
        list.iter()
            .map(|b| (b.centre[0] as f32, b.centre[1] as f32, b.centre[2] as f32)),
        list.iter()
            .map(|b| (b.half[0] as f32, b.half[1] as f32, b.half[2] as f32)),
    )
    .with_quaternions(list.iter().map(|b| yaw_quat(b.yaw_rad)))
    .with_colors(list.iter().map(|b| colour(b.rgb)))
    .with_labels(list.iter().map(|b| b.label.clone()))
}

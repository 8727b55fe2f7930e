//! What LLM-RCO sees, and so what a reasoner is shown: per perception frame the three painted
//! RGB images, the deficit regions found in their pixels (with where each lies on the ground,
//! from the camera calibration alone), the visible detections, a stop line seen across the lane
//! and the car's own odometry; the navigation (target point, command, road geometry ahead: the
//! route and the next junction's position and turn — its control only when the run allows map
//! priors) and the surroundings (weather, daylight, visible traffic). Nothing here comes from
//! privileged world state.

use std::sync::Arc;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::agent::{JunctionControl, Navigation};
use crate::deficit::PixelBox;
use crate::kinds::ObjectClass;
use crate::kinds::atmosphere::{Daylight, Weather};
use crate::perception::Detection;
use crate::render::Pinhole;
use crate::town::{LightState, Turn};
use crate::vehicle::EgoState;

/// An RGB image as the cameras delivered it (deficit painted in).
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB bytes, row-major.
    pub rgb: Vec<u8>,
}

/// A region of a frame that a deficit painted over, found from the pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct DeficitRegion {
    /// Camera (0 left, 1 front, 2 right).
    pub camera: usize,
    /// Box in the image.
    pub bbox: PixelBox,
    /// Share of the image it covers.
    pub area_fraction: f64,
    /// Where the bottom centre of the box meets the ground, in the car frame (m, x forward,
    /// y left); none when the box floats above the horizon (signs, lights) or lies beyond 80 m.
    pub ground_car_m: Option<[f64; 2]>,
    /// Apparent width at that ground distance (m).
    pub width_m: Option<f64>,
    /// Apparent height at that ground distance (m).
    pub height_m: Option<f64>,
}

/// A visible detection, as a reasoner is told of it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct DetectionBrief {
    /// Camera.
    pub camera: usize,
    /// Class.
    pub class: ObjectClass,
    /// Box in the image.
    pub bbox: PixelBox,
    /// Position in the car frame (m, x forward, y left).
    pub car_xy_m: [f64; 2],
    /// Distance (m).
    pub distance_m: f64,
    /// Lamp colour read from the pixels (traffic lights).
    pub light: Option<LightState>,
}

impl DetectionBrief {
    /// A signal head seen by the front camera at car-frame `(x, y)` showing `light` (tests).
    #[cfg(test)]
    pub fn test_head(x: f64, y: f64, light: Option<LightState>) -> Self {
        Self {
            camera: 1,
            class: ObjectClass::TrafficLight,
            bbox: PixelBox {
                x0: 150,
                y0: 40,
                x1: 158,
                y1: 70,
            },
            car_xy_m: [x, y],
            distance_m: x.hypot(y),
            light,
        }
    }
}

impl From<&Detection> for DetectionBrief {
    fn from(d: &Detection) -> Self {
        Self {
            camera: d.camera,
            class: d.class,
            bbox: d.bbox,
            car_xy_m: d.car_xy_m,
            distance_m: d.distance_m,
            light: d.light,
        }
    }
}

/// The car's own odometry at a frame (GPS/IMU, speedometer).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct EgoBrief {
    /// Position x (m).
    pub x_m: f64,
    /// Position y (m).
    pub y_m: f64,
    /// Heading (rad).
    pub yaw_rad: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Longitudinal acceleration (m/s²).
    pub accel_x_mps2: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate_rps: f64,
    /// How long the car has stood still (s), from the speedometer.
    pub standstill_s: f64,
}

impl From<&EgoState> for EgoBrief {
    fn from(e: &EgoState) -> Self {
        Self {
            x_m: e.x_m,
            y_m: e.y_m,
            yaw_rad: e.yaw_rad,
            speed_mps: e.speed_mps,
            accel_x_mps2: e.accel_x_mps2,
            yaw_rate_rps: e.yaw_rate_rps,
            standstill_s: 0.0,
        }
    }
}

impl EgoBrief {
    /// A car-frame point of this frame in world coordinates.
    pub fn to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw_rad.sin_cos();
        [
            self.x_m + c * p[0] - s * p[1],
            self.y_m + s * p[0] + c * p[1],
        ]
    }

    /// A world point in this frame's car coordinates.
    pub fn to_car(&self, w: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw_rad.sin_cos();
        let (dx, dy) = (w[0] - self.x_m, w[1] - self.y_m);
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

/// One perception frame as RCO keeps it.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct FrameView {
    /// Frame number.
    pub index: u64,
    /// Time (s).
    pub time_s: f64,
    /// Odometry.
    pub ego: EgoBrief,
    /// Deficit regions of all three cameras.
    pub regions: Vec<DeficitRegion>,
    /// Visible detections of all three cameras.
    pub detections: Vec<DetectionBrief>,
    /// Free distance ahead in the ego's corridor from the front depth image, deficit pixels
    /// left out (m); none if nothing within 60 m.
    pub free_distance_m: Option<f64>,
    /// A stop line seen painted across the lane ahead in the front image: its distance along
    /// the route from the car's centre (m); none if none is seen (it shows within about 10 m).
    pub stop_line_m: Option<f64>,
    /// The cameras in the car frame (`car_from_camera`), left, front, right.
    pub calibrations: Vec<Pinhole>,
    /// The painted RGB images (left, front, right), for reasoners that look at pixels.
    #[serde(skip)]
    #[schemars(skip)]
    pub images: Vec<Arc<RgbImage>>,
}

impl FrameView {
    /// Regions of camera `camera`.
    pub fn regions_of(&self, camera: usize) -> impl Iterator<Item = &DeficitRegion> {
        self.regions.iter().filter(move |r| r.camera == camera)
    }
}

/// The next junction on the route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct JunctionBrief {
    /// Distance to its stop line (m, front bumper to line).
    pub stop_line_m: f64,
    /// Distance to where it begins (m).
    pub entry_m: f64,
    /// The turn the route takes.
    pub turn: Turn,
    /// Control on the route's approach, from the map: only with `--map-priors
    /// junction_control` (not the paper's setting); otherwise absent, and the control must be
    /// inferred from the frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<JunctionControl>,
    /// The car has already stopped at this junction and seen it clear (LLM-RCO's memory of
    /// its own stop-observe-move).
    pub stopped_and_observed: bool,
    /// The last state LLM-RCO read on a signal head governing this approach, once the head is
    /// out of view (LLM-RCO's memory of its own frames): a red or yellow until a green is
    /// read or the junction is passed, a green for a moment. Absent when none was read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_last_read: Option<LightSighting>,
}

/// A state read on a signal head, and how long ago.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LightSighting {
    /// The state read.
    pub state: LightState,
    /// Seconds since it was read.
    pub age_s: f64,
}

/// Navigation as a reasoner is told of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct NavigationBrief {
    /// Speed limit (m/s).
    pub speed_limit_mps: f64,
    /// Speed the curvature allows over the next 40 m (m/s).
    pub curve_speed_mps: f64,
    /// The next target point, in the car frame (m).
    pub target_point_car_m: [f64; 2],
    /// The route's centre line ahead every 5 m up to 60 m, in the car frame (m).
    pub path_ahead_car_m: Vec<[f64; 2]>,
    /// The next junction, if within 120 m.
    pub next_junction: Option<JunctionBrief>,
    /// Route driven so far (m).
    pub progress_m: f64,
    /// Route left to drive (m).
    pub remaining_m: f64,
}

/// Front bumper ahead of the centre of mass (m): the sedan's, the same the monitor judges by.
pub const FRONT_OVERHANG_M: f64 = crate::vehicle::FRONT_BUMPER_M;

/// Lateral distance from the route centre within which a hazard is on the path (m).
pub const IN_PATH_M: f64 = 2.0;
/// Lateral distance within which a hazard is beside the path (m).
pub const NEAR_PATH_M: f64 = 4.5;

impl NavigationBrief {
    /// The brief of `nav` for the ego at `ego`, with the target point `target`.
    pub fn new(nav: &Navigation, ego: &EgoState, target: [f64; 2]) -> Self {
        let e = EgoBrief::from(ego);
        let path_ahead_car_m = nav.path_ahead_car(ego, 5.0, 12);
        let next_junction = nav
            .junctions
            .iter()
            .find(|j| j.s_m + 4.0 > nav.progress_m)
            .map(|j| JunctionBrief {
                stop_line_m: j.stop_line_s_m - nav.progress_m - FRONT_OVERHANG_M,
                entry_m: j.s_m - nav.progress_m,
                turn: j.turn,
                control: j.control,
                stopped_and_observed: false,
                light_last_read: None,
            });
        Self {
            speed_limit_mps: nav.speed_limit_mps,
            curve_speed_mps: nav.curve_speed_limit(40.0, 3.0, 3.0).min(40.0),
            target_point_car_m: e.to_car(target),
            path_ahead_car_m,
            next_junction,
            progress_m: nav.progress_m,
            remaining_m: (nav.path.length_m() - nav.progress_m).max(0.0),
        }
    }

    /// Distance from a car-frame point to the route ahead (m; infinite when there is no path)
    /// and how far along it lies (m).
    pub fn offset_from_path(&self, p: [f64; 2]) -> (f64, f64) {
        let (d, _, along) = self.nearest_on_path(p);
        (d, along)
    }

    /// A car-frame point's offset from the route ahead (m, left positive; 0 when there is no
    /// path) and how far along it lies (m).
    pub fn signed_offset_from_path(&self, p: [f64; 2]) -> (f64, f64) {
        let (_, lateral, along) = self.nearest_on_path(p);
        (lateral, along)
    }

    /// The nearest point of the route ahead to `p`: (distance, signed distance, route distance
    /// along the 5 m-spaced path).
    fn nearest_on_path(&self, p: [f64; 2]) -> (f64, f64, f64) {
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for (i, w) in self.path_ahead_car_m.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = (ab[0] * ab[0] + ab[1] * ab[1]).max(1e-9);
            let t = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
            let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            if d < best.0 {
                let side = ab[0] * (p[1] - a[1]) - ab[1] * (p[0] - a[0]);
                best = (d, d.copysign(side), 5.0 * (i as f64 + t));
            }
        }
        best
    }
}

/// The surroundings: weather and daylight (the car's weather service and light sensor) and the
/// traffic it sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Surroundings {
    /// Weather.
    pub weather: Weather,
    /// Daylight.
    pub daylight: Daylight,
    /// Vehicles visible in the latest frames.
    pub visible_vehicles: u32,
    /// Pedestrians visible.
    pub visible_pedestrians: u32,
    /// Bicycles visible.
    pub visible_bicycles: u32,
}

impl Surroundings {
    /// Surroundings with the visible traffic counted from `detections`.
    pub fn new(weather: Weather, daylight: Daylight, detections: &[DetectionBrief]) -> Self {
        let count = |c: ObjectClass| detections.iter().filter(|d| d.class == c).count() as u32;
        Self {
            weather,
            daylight,
            visible_vehicles: count(ObjectClass::Vehicle),
            visible_pedestrians: count(ObjectClass::Pedestrian),
            visible_bicycles: count(ObjectClass::Bicycle),
        }
    }
}

//! The perception-driven agents' short memory of the road users they see: each perception
//! frame's vehicle, bicycle and pedestrian detections placed in the world by the car's own
//! odometry, matched to the frame before by nearest neighbour of the same class, so that one
//! followed over several frames has a velocity. It is what a driver stopped at a stop sign looks
//! at before it goes (whether a vehicle is moving in or toward the junction), and what the
//! cautious agent predicts crossing objects from. Only detections and odometry go in.

use std::collections::VecDeque;

use crate::kinds::ObjectClass;
use crate::perception::Detection;
use crate::vehicle::EgoState;

/// Frames kept: at the cameras' 10 Hz, a little under a second.
const FRAMES_KEPT: usize = 8;
/// The farthest one vehicle moves between two frames and is still matched (m): 20 m/s at
/// 10 Hz.
const MATCH_M: f64 = 2.0;
/// The least time a velocity is measured over (s): a single frame's step is mostly the
/// detection's jitter.
const LEAST_BASELINE_S: f64 = 0.25;

/// A road user of the latest frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// Class: vehicle, bicycle or pedestrian.
    pub class: ObjectClass,
    /// Position in the world (m).
    pub at: [f64; 2],
    /// Velocity in the world (m/s); zero when it was not followed long enough to tell.
    pub velocity_mps: [f64; 2],
}

impl Track {
    /// Speed (m/s).
    pub fn speed_mps(&self) -> f64 {
        self.velocity_mps[0].hypot(self.velocity_mps[1])
    }

    /// Where it will be in `after_s` if it keeps its velocity.
    pub fn predicted(&self, after_s: f64) -> [f64; 2] {
        [
            self.at[0] + self.velocity_mps[0] * after_s,
            self.at[1] + self.velocity_mps[1] * after_s,
        ]
    }
}

/// A road user seen in one frame: class and world position.
type Seen = (ObjectClass, [f64; 2]);

/// The road users of the last frames, newest first.
#[derive(Debug, Clone, Default)]
pub struct RoadUserTracks {
    frames: VecDeque<(f64, Vec<Seen>)>,
    last_frame: Option<u64>,
}

/// Car-frame `(forward, left)` to the world, from the car's pose.
pub fn to_world(ego: &EgoState, car_xy: [f64; 2]) -> [f64; 2] {
    let (s, c) = ego.yaw_rad.sin_cos();
    [
        ego.x_m + c * car_xy[0] - s * car_xy[1],
        ego.y_m + s * car_xy[0] + c * car_xy[1],
    ]
}

/// The world to car-frame `(forward, left)`, from the car's pose.
pub fn to_car(ego: &EgoState, world: [f64; 2]) -> [f64; 2] {
    let (s, c) = ego.yaw_rad.sin_cos();
    let (dx, dy) = (world[0] - ego.x_m, world[1] - ego.y_m);
    [c * dx + s * dy, -s * dx + c * dy]
}

fn nearest(seen: &[Seen], class: ObjectClass, to: [f64; 2], within_m: f64) -> Option<[f64; 2]> {
    seen.iter()
        .filter(|(c, _)| *c == class)
        .map(|&(_, p)| (p, (p[0] - to[0]).hypot(p[1] - to[1])))
        .filter(|&(_, d)| d <= within_m)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| p)
}

impl RoadUserTracks {
    /// Takes in perception frame `frame` (its detections, seen from `ego` at `t_s`); a frame
    /// already taken in is ignored.
    pub fn update(&mut self, frame: u64, t_s: f64, ego: &EgoState, detections: &[Detection]) {
        if self.last_frame == Some(frame) {
            return;
        }
        self.last_frame = Some(frame);
        let seen = detections
            .iter()
            .filter(|d| {
                matches!(
                    d.class,
                    ObjectClass::Vehicle | ObjectClass::Bicycle | ObjectClass::Pedestrian
                )
            })
            .map(|d| (d.class, to_world(ego, d.car_xy_m)))
            .collect();
        self.frames.push_front((t_s, seen));
        self.frames.truncate(FRAMES_KEPT);
    }

    /// The road users of the latest frame, each with its velocity over the frames it can be
    /// followed back through.
    pub fn tracks(&self) -> Vec<Track> {
        let Some((t_now, now)) = self.frames.front() else {
            return Vec::new();
        };
        now.iter()
            .map(|&(class, p)| {
                let (mut cur, mut t_then) = (p, *t_now);
                for (t, seen) in self.frames.iter().skip(1) {
                    let Some(q) = nearest(seen, class, cur, MATCH_M) else {
                        break;
                    };
                    (cur, t_then) = (q, *t);
                }
                let dt = t_now - t_then;
                let velocity_mps = if dt >= LEAST_BASELINE_S {
                    [(p[0] - cur[0]) / dt, (p[1] - cur[1]) / dt]
                } else {
                    [0.0, 0.0]
                };
                Track {
                    class,
                    at: p,
                    velocity_mps,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deficit::PixelBox;

    fn car_at(x: f64, y: f64) -> Detection {
        Detection {
            camera: 1,
            class: ObjectClass::Vehicle,
            bbox: PixelBox {
                x0: 0,
                y0: 0,
                x1: 1,
                y1: 1,
            },
            pixels: 100,
            car_xy_m: [x, y],
            distance_m: x.hypot(y),
            bearing_rad: y.atan2(x),
            light: None,
            lamp_pixels: 0,
        }
    }

    #[test]
    fn a_vehicle_crossing_ahead_gets_its_velocity_and_a_parked_one_none() {
        let ego = EgoState::default();
        let mut tracks = RoadUserTracks::default();
        for k in 0..6 {
            let t = k as f64 * 0.1;
            // One crossing from the right at 8 m/s, 15 m ahead; one parked on the left.
            let frame = [car_at(15.0, -10.0 + 8.0 * t), car_at(6.0, 4.0)];
            tracks.update(k, t, &ego, &frame);
            // The same frame again (a control tick between two frames) changes nothing.
            tracks.update(k, t + 0.05, &ego, &frame);
        }
        let now = tracks.tracks();
        assert_eq!(now.len(), 2);
        let crossing = now[0];
        assert!(
            (crossing.velocity_mps[1] - 8.0).abs() < 1e-6,
            "{crossing:?}"
        );
        assert!(crossing.velocity_mps[0].abs() < 1e-6);
        assert!(now[1].speed_mps() < 1e-6);
        assert_eq!(crossing.predicted(1.0), [15.0, -10.0 + 8.0 * 0.5 + 8.0]);
    }

    #[test]
    fn road_users_are_matched_within_their_class() {
        let ego = EgoState::default();
        let mut tracks = RoadUserTracks::default();
        let person = |x: f64, y: f64| Detection {
            class: ObjectClass::Pedestrian,
            ..car_at(x, y)
        };
        // A car standing where a person walked past it a moment before.
        tracks.update(0, 0.0, &ego, &[person(10.0, 0.5)]);
        tracks.update(1, 0.1, &ego, &[person(10.0, 0.6), car_at(10.0, 0.0)]);
        tracks.update(2, 0.3, &ego, &[person(10.0, 0.8), car_at(10.0, 0.0)]);
        let now = tracks.tracks();
        assert!((now[0].velocity_mps[1] - 1.0).abs() < 1e-6, "{:?}", now[0]);
        assert!(now[1].speed_mps() < 1e-6, "{:?}", now[1]);
    }

    #[test]
    fn car_and_world_frames_are_inverse() {
        let ego = EgoState {
            x_m: 3.0,
            y_m: -2.0,
            yaw_rad: 0.7,
            ..EgoState::default()
        };
        let back = to_car(&ego, to_world(&ego, [5.0, 1.5]));
        assert!((back[0] - 5.0).abs() < 1e-9 && (back[1] - 1.5).abs() < 1e-9);
    }

    #[test]
    fn a_vehicle_seen_in_one_frame_only_has_no_velocity() {
        let ego = EgoState::default();
        let mut tracks = RoadUserTracks::default();
        tracks.update(0, 0.0, &ego, &[car_at(10.0, 0.0)]);
        tracks.update(1, 0.1, &ego, &[car_at(10.0, 30.0)]);
        assert_eq!(tracks.tracks()[0].velocity_mps, [0.0, 0.0]);
    }
}

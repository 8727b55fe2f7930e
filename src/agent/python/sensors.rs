//! The leaderboard's sensor specs (`sensors()` of an agent) matched to what rco's car
//! carries, and the `input_data` of one `run_step` built from the painted frames and the car's
//! own sensors. rco's rig is fixed (three cameras: left, front, right); a requested RGB camera
//! is served by the rig camera nearest its yaw, at the requested size; depth, segmentation,
//! LiDAR, radar and the OpenDRIVE map are not offered (rco's agents see painted RGB only).

use serde_json::{Value, json};

use super::frames::{carla_yaw_deg, gnss, imu};
use crate::perception::CameraView;
use crate::render::Pinhole;
use crate::vehicle::EgoState;

/// How far (degrees) a requested camera's yaw may be from the rig camera that serves it.
pub const CAMERA_YAW_TOLERANCE_DEG: f64 = 20.0;

/// One camera of rco's rig, as a leaderboard agent would describe it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigCamera {
    /// rco's camera index (0 left, 1 front, 2 right).
    pub index: usize,
    /// Yaw in CARLA's convention (degrees, clockwise, 0 ahead).
    pub yaw_deg: f64,
    /// Horizontal field of view (degrees).
    pub fov_deg: f64,
}

impl RigCamera {
    /// The rig camera `index` from its car-frame calibration.
    pub fn of(index: usize, car_from_camera: &Pinhole) -> Self {
        let r = &car_from_camera.rot;
        // The camera looks along its −z (the rotation's third column, negated).
        let (dx, dy) = (-r[2], -r[5]);
        let fov = 2.0 * (f64::from(car_from_camera.width) / 2.0 / car_from_camera.focal_px).atan();
        Self {
            index,
            yaw_deg: carla_yaw_deg(dy.atan2(dx)),
            fov_deg: fov.to_degrees(),
        }
    }
}

/// A sensor the agent asked for, resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum Sensor {
    /// `sensor.camera.rgb`: BGRA `height × width × 4`, from rig camera `camera`.
    Camera {
        /// The agent's id.
        id: String,
        /// rco's camera index.
        camera: usize,
        /// Requested width (px).
        width: u32,
        /// Requested height (px).
        height: u32,
    },
    /// `sensor.speedometer`: `{"speed": m/s}`.
    Speedometer {
        /// The agent's id.
        id: String,
    },
    /// `sensor.other.imu`: accelerometer xyz (m/s²), gyroscope xyz (rad/s), compass (rad).
    Imu {
        /// The agent's id.
        id: String,
    },
    /// `sensor.other.gnss`: latitude, longitude (degrees), altitude (m).
    Gnss {
        /// The agent's id.
        id: String,
    },
}

/// Why the agent's sensors cannot be served.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// A spec is not an object with a `type` and an `id`.
    #[error("sensor {index} of sensors(): {why}")]
    Malformed {
        /// Position in the list.
        index: usize,
        /// What is wrong.
        why: String,
    },
    /// rco does not offer the type.
    #[error(
        "sensor {id:?} is a {kind}, which rco does not offer: its agents see the painted RGB cameras, the speedometer, the IMU and GNSS (depth, segmentation, LiDAR, radar and the OpenDRIVE map are not given)"
    )]
    Unsupported {
        /// The agent's id.
        id: String,
        /// The type asked for.
        kind: String,
    },
    /// No rig camera looks that way.
    #[error(
        "camera {id:?} looks at yaw {yaw_deg:.0}° (CARLA's convention), more than {CAMERA_YAW_TOLERANCE_DEG}° from every camera of rco's rig: {rig}"
    )]
    NoCameraThere {
        /// The agent's id.
        id: String,
        /// Requested yaw.
        yaw_deg: f64,
        /// The rig, described.
        rig: String,
    },
    /// Two sensors share an id.
    #[error("two sensors have the id {0:?}")]
    DuplicateId(String),
}

/// The agent's `sensors()` resolved against the rig; notes for what is served differently
/// from what was asked (a camera's position or field of view).
///
/// # Errors
/// [`SensorError`] naming the first spec that cannot be served.
pub fn resolve(
    specs: &[Value],
    rig: &[RigCamera],
) -> Result<(Vec<Sensor>, Vec<String>), SensorError> {
    let mut out = Vec::with_capacity(specs.len());
    let mut notes = Vec::new();
    let mut ids = std::collections::BTreeSet::new();
    for (index, spec) in specs.iter().enumerate() {
        let malformed = |why: &str| SensorError::Malformed {
            index,
            why: why.to_owned(),
        };
        let kind = spec
            .get("type")
            .and_then(Value::as_str)
            .ok_or_else(|| malformed("no \"type\""))?;
        let id = spec
            .get("id")
            .and_then(Value::as_str)
            .ok_or_else(|| malformed("no \"id\""))?
            .to_owned();
        if !ids.insert(id.clone()) {
            return Err(SensorError::DuplicateId(id));
        }
        let number =
            |key: &str, default: f64| spec.get(key).and_then(Value::as_f64).unwrap_or(default);
        out.push(match kind {
            "sensor.camera.rgb" => {
                let yaw = number("yaw", 0.0);
                let best = rig
                    .iter()
                    .min_by(|a, b| angle_gap(a.yaw_deg, yaw).total_cmp(&angle_gap(b.yaw_deg, yaw)))
                    .filter(|c| angle_gap(c.yaw_deg, yaw) <= CAMERA_YAW_TOLERANCE_DEG)
                    .ok_or_else(|| SensorError::NoCameraThere {
                        id: id.clone(),
                        yaw_deg: yaw,
                        rig: describe(rig),
                    })?;
                let size = |key: &str| -> Result<u32, SensorError> {
                    let v = number(key, 0.0);
                    if (1.0..=4096.0).contains(&v) && v.fract() == 0.0 {
                        Ok(v as u32)
                    } else {
                        Err(malformed(&format!("{key} must be a whole number of pixels in 1..=4096")))
                    }
                };
                let (width, height) = (size("width")?, size("height")?);
                let fov = number("fov", best.fov_deg);
                if (fov - best.fov_deg).abs() > 1.0 || angle_gap(best.yaw_deg, yaw) > 1.0 {
                    notes.push(format!(
                        "camera {id:?} (yaw {yaw:.0}°, fov {fov:.0}°) is served by rco's camera {} (yaw {:.0}°, fov {:.0}°), resized to {width}×{height}",
                        best.index, best.yaw_deg, best.fov_deg
                    ));
                }
                Sensor::Camera {
                    id,
                    camera: best.index,
                    width,
                    height,
                }
            }
            "sensor.speedometer" => Sensor::Speedometer { id },
            "sensor.other.imu" => Sensor::Imu { id },
            "sensor.other.gnss" => Sensor::Gnss { id },
            other => {
                return Err(SensorError::Unsupported {
                    id,
                    kind: other.to_owned(),
                });
            }
        });
    }
    if out.iter().any(|s| matches!(s, Sensor::Camera { .. })) {
        notes.push(
            "camera positions come from rco's rig (models/sedan.xml), not from the specs"
                .to_owned(),
        );
    }
    Ok((out, notes))
}

fn angle_gap(a_deg: f64, b_deg: f64) -> f64 {
    let d = (a_deg - b_deg).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn describe(rig: &[RigCamera]) -> String {
    rig.iter()
        .map(|c| {
            format!(
                "camera {} at yaw {:.0}° (fov {:.0}°)",
                c.index, c.yaw_deg, c.fov_deg
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// One `run_step`'s sensor list (JSON) and the image bytes it refers to, in order.
pub fn input_data(
    sensors: &[Sensor],
    views: &[CameraView],
    ego: &EgoState,
) -> (Vec<Value>, Vec<Vec<u8>>) {
    let mut list = Vec::with_capacity(sensors.len());
    let mut blobs = Vec::new();
    for s in sensors {
        list.push(match s {
            Sensor::Camera {
                id,
                camera,
                width,
                height,
            } => {
                let view = views.iter().find(|v| v.camera == *camera);
                blobs.push(match view {
                    Some(v) => bgra_resized(&v.frame.rgb, v.frame.width, v.frame.height, *width, *height),
                    None => vec![0; 4 * (*width as usize) * (*height as usize)],
                });
                json!({"id": id, "kind": "image", "width": width, "height": height, "blob": blobs.len() - 1})
            }
            Sensor::Speedometer { id } => {
                json!({"id": id, "kind": "dict", "value": {"speed": ego.speed_mps}})
            }
            Sensor::Imu { id } => json!({"id": id, "kind": "array", "values": imu(ego)}),
            Sensor::Gnss { id } => json!({"id": id, "kind": "array", "values": gnss(ego)}),
        });
    }
    (list, blobs)
}

/// RGB (3 bytes a pixel) as BGRA (CARLA's camera layout, alpha 255) at another size,
/// nearest pixel.
pub fn bgra_resized(rgb: &[u8], w: u32, h: u32, out_w: u32, out_h: u32) -> Vec<u8> {
    let (w, h, ow, oh) = (w as usize, h as usize, out_w as usize, out_h as usize);
    let mut out = vec![0u8; 4 * ow * oh];
    if w == 0 || h == 0 || rgb.len() < 3 * w * h {
        return out;
    }
    for y in 0..oh {
        let sy = (y * h) / oh;
        for x in 0..ow {
            let sx = (x * w) / ow;
            let i = 3 * (sy * w + sx);
            let o = 4 * (y * ow + x);
            out[o] = rgb[i + 2];
            out[o + 1] = rgb[i + 1];
            out[o + 2] = rgb[i];
            out[o + 3] = 255;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> Vec<RigCamera> {
        [-60.0, 0.0, 60.0]
            .iter()
            .enumerate()
            .map(|(index, &yaw_deg)| RigCamera {
                index,
                yaw_deg,
                fov_deg: 100.0,
            })
            .collect()
    }

    #[test]
    fn cameras_are_served_by_the_nearest_rig_camera_and_others_are_refused() {
        let specs: Vec<Value> = serde_json::from_str(
            r#"[{"type":"sensor.camera.rgb","x":1.3,"y":0,"z":2.3,"roll":0,"pitch":0,"yaw":0,"width":960,"height":480,"fov":100,"id":"rgb_front"},
                {"type":"sensor.camera.rgb","yaw":-55,"width":320,"height":240,"fov":100,"id":"rgb_left"},
                {"type":"sensor.speedometer","reading_frequency":20,"id":"speed"},
                {"type":"sensor.other.imu","id":"imu"},{"type":"sensor.other.gnss","id":"gps"}]"#,
        )
        .unwrap();
        let (sensors, notes) = resolve(&specs, &rig()).unwrap();
        assert_eq!(
            sensors[0],
            Sensor::Camera {
                id: "rgb_front".into(),
                camera: 1,
                width: 960,
                height: 480
            }
        );
        assert!(matches!(&sensors[1], Sensor::Camera { camera: 0, .. }));
        assert!(notes.iter().any(|n| n.contains("rgb_left")), "{notes:?}");
        assert!(!notes.iter().any(|n| n.contains("rgb_front")), "{notes:?}");

        let back: Vec<Value> = serde_json::from_str(
            r#"[{"type":"sensor.camera.rgb","yaw":180,"width":8,"height":8,"id":"rear"}]"#,
        )
        .unwrap();
        let e = resolve(&back, &rig()).unwrap_err().to_string();
        assert!(e.contains("rear") && e.contains("camera 1 at yaw 0"), "{e}");
        let lidar: Vec<Value> =
            serde_json::from_str(r#"[{"type":"sensor.lidar.ray_cast","id":"lidar"}]"#).unwrap();
        assert!(matches!(
            resolve(&lidar, &rig()),
            Err(SensorError::Unsupported { .. })
        ));
        let twice: Vec<Value> = serde_json::from_str(
            r#"[{"type":"sensor.speedometer","id":"s"},{"type":"sensor.other.imu","id":"s"}]"#,
        )
        .unwrap();
        assert!(matches!(
            resolve(&twice, &rig()),
            Err(SensorError::DuplicateId(_))
        ));
        let no_id: Vec<Value> = serde_json::from_str(r#"[{"type":"sensor.speedometer"}]"#).unwrap();
        assert!(
            resolve(&no_id, &rig())
                .unwrap_err()
                .to_string()
                .contains("no \"id\"")
        );
        let bad_size: Vec<Value> = serde_json::from_str(
            r#"[{"type":"sensor.camera.rgb","yaw":0,"width":-3,"height":8,"id":"c"}]"#,
        )
        .unwrap();
        assert!(
            resolve(&bad_size, &rig())
                .unwrap_err()
                .to_string()
                .contains("width")
        );
    }

    #[test]
    fn frames_are_bgra_at_the_requested_size() {
        // 2×1 RGB: red, blue.
        let rgb = [255, 0, 0, 0, 0, 255];
        let out = bgra_resized(&rgb, 2, 1, 4, 2);
        assert_eq!(out.len(), 4 * 4 * 2);
        assert_eq!(&out[0..4], &[0, 0, 255, 255]); // red as BGRA
        assert_eq!(&out[8..12], &[255, 0, 0, 255]); // blue as BGRA
        assert_eq!(&out[16..20], &[0, 0, 255, 255]); // second row repeats
    }
}

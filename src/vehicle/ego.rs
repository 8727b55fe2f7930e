//! Handles into the compiled model for the ego sedan: joint addresses, actuators, sensors,
//! sites and cameras, looked up once by name so the per-step code indexes arrays directly.

use super::{FRONT_BUMPER_M, REAR_BUMPER_M};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

/// Errors while binding the ego car to a model.
#[derive(Debug, thiserror::Error)]
pub enum EgoError {
    /// A named element the ego car needs is missing from the model.
    #[error("the model has no {kind} named {name:?} (is models/sedan.xml included?)")]
    Missing {
        /// The kind of element (joint, actuator, ...).
        kind: &'static str,
        /// Its name.
        name: String,
    },
}

/// The three cameras of the rig, in the order left, front, right.
pub const CAMERA_NAMES: [&str; 3] = ["ego_cam_left", "ego_cam_front", "ego_cam_right"];

/// Short names of the cameras, used in file names and JSON.
pub const CAMERA_LABELS: [&str; 3] = ["left", "front", "right"];

/// Indices of the ego car's elements in a model.
#[derive(Debug, Clone)]
pub struct EgoHandles {
    /// The ego body id.
    pub body: usize,
    /// qpos addresses of x, y, yaw.
    pub qpos: [usize; 3],
    /// qvel addresses of x, y, yaw.
    pub dof: [usize; 3],
    /// Actuator ids: front longitudinal, front lateral, rear longitudinal, rear lateral.
    pub actuators: [usize; 4],
    /// sensordata addresses of the accelerometer, gyro and velocimeter (3 values each).
    pub accelerometer: usize,
    /// See `accelerometer`.
    pub gyro: usize,
    /// See `accelerometer`.
    pub velocimeter: usize,
    /// Front-left and front-right contact-patch sites.
    pub patch_sites: [usize; 2],
    /// Camera ids, left, front, right.
    pub cameras: [usize; 3],
}

fn id(
    model: &MjModel,
    kind_enum: MjtObjBase,
    kind: &'static str,
    name: &str,
) -> Result<usize, EgoError> {
    model
        .name_to_id(kind_enum, name)
        .ok_or_else(|| EgoError::Missing {
            kind,
            name: name.to_owned(),
        })
}

impl EgoHandles {
    /// Looks up every element of the ego car.
    ///
    /// # Errors
    /// [`EgoError::Missing`] naming the first element not found.
    pub fn find(model: &MjModel) -> Result<Self, EgoError> {
        let body = id(model, MjtObjBase::mjOBJ_BODY, "body", "ego")?;
        let mut qpos = [0; 3];
        let mut dof = [0; 3];
        for (i, name) in ["ego_x", "ego_y", "ego_yaw"].iter().enumerate() {
            let j = id(model, MjtObjBase::mjOBJ_JOINT, "joint", name)?;
            qpos[i] = model.jnt_qposadr()[j] as usize;
            dof[i] = model.jnt_dofadr()[j] as usize;
        }
        let mut actuators = [0; 4];
        for (i, name) in [
            "ego_front_long",
            "ego_front_lat",
            "ego_rear_long",
            "ego_rear_lat",
        ]
        .iter()
        .enumerate()
        {
            actuators[i] = id(model, MjtObjBase::mjOBJ_ACTUATOR, "actuator", name)?;
        }
        let sensor = |name: &str| -> Result<usize, EgoError> {
            let s = id(model, MjtObjBase::mjOBJ_SENSOR, "sensor", name)?;
            Ok(model.sensor_adr()[s] as usize)
        };
        let mut cameras = [0; 3];
        for (i, name) in CAMERA_NAMES.iter().enumerate() {
            cameras[i] = id(model, MjtObjBase::mjOBJ_CAMERA, "camera", name)?;
        }
        Ok(Self {
            body,
            qpos,
            dof,
            actuators,
            accelerometer: sensor("ego_accelerometer")?,
            gyro: sensor("ego_gyro")?,
            velocimeter: sensor("ego_velocimeter")?,
            patch_sites: [
                id(model, MjtObjBase::mjOBJ_SITE, "site", "ego_patch_fl")?,
                id(model, MjtObjBase::mjOBJ_SITE, "site", "ego_patch_fr")?,
            ],
            cameras,
        })
    }
}

/// The ego car's planar state in the world and in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct EgoState {
    /// World position x (m).
    pub x_m: f64,
    /// World position y (m).
    pub y_m: f64,
    /// Heading, counter-clockwise from world +x (rad).
    pub yaw_rad: f64,
    /// Longitudinal velocity in the car frame (m/s), from the velocimeter.
    pub speed_mps: f64,
    /// Lateral velocity in the car frame (m/s, left positive), from the velocimeter.
    pub lateral_speed_mps: f64,
    /// Yaw rate (rad/s, counter-clockwise positive), from the gyro.
    pub yaw_rate_rps: f64,
    /// Longitudinal acceleration (m/s²), from the accelerometer.
    pub accel_x_mps2: f64,
    /// Lateral acceleration (m/s²), from the accelerometer.
    pub accel_y_mps2: f64,
}

impl EgoState {
    /// The centre of the car's bounding box, which sits behind its body origin (m).
    pub fn box_centre(&self) -> [f64; 2] {
        let back = FRONT_BUMPER_M - (FRONT_BUMPER_M + REAR_BUMPER_M) / 2.0;
        let (s, c) = self.yaw_rad.sin_cos();
        [self.x_m + c * back, self.y_m + s * back]
    }
}

impl EgoHandles {
    /// Reads the ego state: pose from the joints, motion from the car's own sensors.
    pub fn state<M: ModelType>(&self, data: &MjData<M>) -> EgoState {
        let qpos = data.qpos();
        let s = data.sensordata();
        EgoState {
            x_m: qpos[self.qpos[0]],
            y_m: qpos[self.qpos[1]],
            yaw_rad: qpos[self.qpos[2]],
            speed_mps: s[self.velocimeter],
            lateral_speed_mps: s[self.velocimeter + 1],
            yaw_rate_rps: s[self.gyro + 2],
            accel_x_mps2: s[self.accelerometer],
            accel_y_mps2: s[self.accelerometer + 1],
        }
    }

    /// Velocity of the car in its own frame (vx, vy, yaw rate), from the joints. Used by the
    /// tyre model inside the physics step, where the sensors lag by one step.
    pub fn body_velocity<M: ModelType>(&self, data: &MjData<M>) -> (f64, f64, f64) {
        let qpos = data.qpos();
        let qvel = data.qvel();
        let yaw = qpos[self.qpos[2]];
        let (sin, cos) = yaw.sin_cos();
        let vxw = qvel[self.dof[0]];
        let vyw = qvel[self.dof[1]];
        (
            cos * vxw + sin * vyw,
            -sin * vxw + cos * vyw,
            qvel[self.dof[2]],
        )
    }
}

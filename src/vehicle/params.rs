//! Physical parameters of the sedan, read from the compiled model: mass, yaw inertia and
//! axle positions from the bodies and sites, powertrain, brake, steering and tyre figures from
//! the `<custom>` numerics of `models/sedan.xml`. The MJCF is the single source of truth.

use mujoco_rs::prelude::*;

use super::ego::EgoError;

/// Standard gravity (m/s²).
pub const GRAVITY_MPS2: f64 = 9.81;
/// Air density at sea level (kg/m³).
pub const AIR_DENSITY_KG_M3: f64 = 1.2;

/// Errors while reading the sedan's parameters.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// An element is missing.
    #[error(transparent)]
    Missing(#[from] EgoError),
    /// A value is out of its physical range.
    #[error("sedan parameter {name} = {value} is out of range ({why})")]
    OutOfRange {
        /// The numeric's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The accepted range.
        why: &'static str,
    },
}

/// The sedan's physical parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SedanParams {
    /// Total mass (kg).
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of mass (kg m²).
    pub yaw_inertia_kg_m2: f64,
    /// Centre of mass to front axle (m).
    pub cg_to_front_m: f64,
    /// Centre of mass to rear axle (m).
    pub cg_to_rear_m: f64,
    /// Wheel power limit (W).
    pub drive_power_w: f64,
    /// Tractive force limit (N).
    pub drive_force_max_n: f64,
    /// Brake system force at full pedal (N), before the friction limit.
    pub brake_force_max_n: f64,
    /// Share of brake force on the front axle.
    pub brake_front_share: f64,
    /// Road-wheel angle at full lock (rad).
    pub max_steer_rad: f64,
    /// Steering rate limit (rad/s).
    pub steer_rate_rad_per_s: f64,
    /// Front axle cornering stiffness (N/rad).
    pub cornering_stiffness_front_n_per_rad: f64,
    /// Rear axle cornering stiffness (N/rad).
    pub cornering_stiffness_rear_n_per_rad: f64,
    /// Drag area Cd·A (m²).
    pub drag_area_m2: f64,
    /// Rolling resistance coefficient.
    pub rolling_coefficient: f64,
}

impl SedanParams {
    /// Wheelbase (m).
    pub fn wheelbase_m(&self) -> f64 {
        self.cg_to_front_m + self.cg_to_rear_m
    }

    /// Static vertical load on the front and rear axle (N).
    pub fn static_axle_loads_n(&self) -> (f64, f64) {
        let weight = self.mass_kg * GRAVITY_MPS2;
        let l = self.wheelbase_m();
        (
            weight * self.cg_to_rear_m / l,
            weight * self.cg_to_front_m / l,
        )
    }

    /// Reads the parameters of the ego sedan from a compiled model.
    ///
    /// # Errors
    /// [`ParamsError`] when an element is missing or a value is not physical.
    pub fn from_model(model: &MjModel) -> Result<Self, ParamsError> {
        let body = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, "ego")
            .ok_or_else(|| EgoError::Missing {
                kind: "body",
                name: "ego".into(),
            })?;
        let site_x = |name: &str| -> Result<f64, ParamsError> {
            let s = model
                .name_to_id(MjtObjBase::mjOBJ_SITE, name)
                .ok_or_else(|| EgoError::Missing {
                    kind: "site",
                    name: name.into(),
                })?;
            Ok(model.site_pos()[s][0] - model.body_ipos()[body][0])
        };
        let numeric = |name: &'static str| -> Result<f64, ParamsError> {
            let n = model
                .name_to_id(MjtObjBase::mjOBJ_NUMERIC, name)
                .ok_or_else(|| EgoError::Missing {
                    kind: "custom numeric",
                    name: name.into(),
                })?;
            let adr = model.numeric_adr()[n] as usize;
            let value = model.numeric_data()[adr];
            if !value.is_finite() || value < 0.0 {
                return Err(ParamsError::OutOfRange {
                    name,
                    value,
                    why: "must be finite and non-negative",
                });
            }
            Ok(value)
        };
        let params = Self {
            mass_kg: model.body_subtreemass()[body],
            yaw_inertia_kg_m2: model.body_inertia()[body][2],
            cg_to_front_m: site_x("ego_front_axle")?,
            cg_to_rear_m: -site_x("ego_rear_axle")?,
            drive_power_w: numeric("sedan_drive_power_w")?,
            drive_force_max_n: numeric("sedan_drive_force_max_n")?,
            brake_force_max_n: numeric("sedan_brake_force_max_n")?,
            brake_front_share: numeric("sedan_brake_front_share")?,
            max_steer_rad: numeric("sedan_max_steer_rad")?,
            steer_rate_rad_per_s: numeric("sedan_steer_rate_rad_per_s")?,
            cornering_stiffness_front_n_per_rad: numeric(
                "sedan_cornering_stiffness_front_n_per_rad",
            )?,
            cornering_stiffness_rear_n_per_rad: numeric(
                "sedan_cornering_stiffness_rear_n_per_rad",
            )?,
            drag_area_m2: numeric("sedan_drag_area_m2")?,
            rolling_coefficient: numeric("sedan_rolling_coefficient")?,
        };
        if params.cg_to_front_m <= 0.0 || params.cg_to_rear_m <= 0.0 {
            return Err(ParamsError::OutOfRange {
                name: "axle sites",
                value: params.cg_to_front_m,
                why: "the front axle must be ahead of and the rear axle behind the centre of mass",
            });
        }
        if params.brake_front_share > 1.0 {
            return Err(ParamsError::OutOfRange {
                name: "sedan_brake_front_share",
                value: params.brake_front_share,
                why: "a share in 0..=1",
            });
        }
        if params.max_steer_rad >= std::f64::consts::FRAC_PI_2 {
            return Err(ParamsError::OutOfRange {
                name: "sedan_max_steer_rad",
                value: params.max_steer_rad,
                why: "below pi/2",
            });
        }
        Ok(params)
    }
}

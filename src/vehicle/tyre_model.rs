//! The single-track (bicycle) tyre model: turns the action [throttle, brake, steer] and the
//! car's velocity into a longitudinal and a lateral force at each axle, in the car frame.
//! These are the controls of the four site actuators of `models/sedan.xml`.
//!
//! Bounds, all physical: wheel power and tractive-force limits; brake force capped by the
//! tyre–road friction circle μ·F_z of each axle (static loads, no load transfer); ABS and
//! traction control, which hold a saturated drive or brake force to what the circle leaves
//! after the cornering force, so a braking or accelerating wheel keeps steering; a road-wheel
//! angle limit and a steering rate limit. Slip angles use the wheel-frame velocity with a
//! low-speed floor, so a standing car with its wheels turned feels no force, and braking to
//! a stop never reverses the car (the brake force is capped by what stops the axle's share of
//! the mass within one step).

use super::action::Action;
use super::params::{AIR_DENSITY_KG_M3, GRAVITY_MPS2, SedanParams};

/// Below this wheel speed (m/s) slip angles are computed as if at this speed.
const SLIP_SPEED_FLOOR_MPS: f64 = 1.0;
/// Speed (m/s) over which rolling resistance fades in, so it never pushes a standing car.
const ROLLING_FADE_MPS: f64 = 0.2;

/// Forces at the two axles in the car frame (N): x forward, y left.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxleForces {
    /// Front axle, longitudinal.
    pub front_long_n: f64,
    /// Front axle, lateral.
    pub front_lat_n: f64,
    /// Rear axle, longitudinal.
    pub rear_long_n: f64,
    /// Rear axle, lateral.
    pub rear_lat_n: f64,
}

/// The tyre model with its one state: the road-wheel angle, moved at most at the rate limit.
#[derive(Debug, Clone)]
pub struct TyreModel {
    params: SedanParams,
    front_load_n: f64,
    rear_load_n: f64,
    /// Current road-wheel angle (rad, left positive).
    steer_angle_rad: f64,
}

impl TyreModel {
    /// A tyre model for the given car, wheels straight.
    pub fn new(params: SedanParams) -> Self {
        let (front_load_n, rear_load_n) = params.static_axle_loads_n();
        Self {
            params,
            front_load_n,
            rear_load_n,
            steer_angle_rad: 0.0,
        }
    }

    /// The car's parameters.
    pub fn params(&self) -> &SedanParams {
        &self.params
    }

    /// The current road-wheel angle (rad, left positive).
    pub fn steer_angle_rad(&self) -> f64 {
        self.steer_angle_rad
    }

    /// Resets the wheels to straight ahead.
    pub fn reset(&mut self) {
        self.steer_angle_rad = 0.0;
    }

    /// Advances the steering by `dt_secs` toward the commanded angle and returns the axle
    /// forces for velocity (`vx_mps`, `vy_mps`, `yaw_rate_rps`) in the car frame on a road
    /// with friction coefficient `mu`.
    pub fn step(
        &mut self,
        action: Action,
        vx_mps: f64,
        vy_mps: f64,
        yaw_rate_rps: f64,
        mu: f64,
        dt_secs: f64,
    ) -> AxleForces {
        let p = &self.params;
        let action = action.clamped();
        // CARLA convention: steer > 0 turns right, i.e. a negative (clockwise) wheel angle.
        let target = -action.steer * p.max_steer_rad;
        let max_delta = p.steer_rate_rad_per_s * dt_secs;
        self.steer_angle_rad += (target - self.steer_angle_rad).clamp(-max_delta, max_delta);
        let delta = self.steer_angle_rad;
        let (sin_d, cos_d) = delta.sin_cos();

        // Velocities of the axle centres in the car frame.
        let vy_front = vy_mps + p.cg_to_front_m * yaw_rate_rps;
        let vy_rear = vy_mps - p.cg_to_rear_m * yaw_rate_rps;
        // Front wheel frame: rolling speed u, lateral slip speed w.
        let u_front = vx_mps * cos_d + vy_front * sin_d;
        let w_front = -vx_mps * sin_d + vy_front * cos_d;
        let u_rear = vx_mps;
        let w_rear = vy_rear;

        let l = p.wheelbase_m();
        let mass_front = p.mass_kg * p.cg_to_rear_m / l;
        let mass_rear = p.mass_kg * p.cg_to_front_m / l;
        let mu = mu.max(0.0);
        let limit_front = mu * self.front_load_n;
        let limit_rear = mu * self.rear_load_n;

        // Longitudinal wheel forces: drive (front-wheel drive), brakes, resistances.
        let drive = action.throttle
            * p.drive_force_max_n
                .min(p.drive_power_w / u_front.abs().max(0.5));
        let brake_total = action.brake * p.brake_force_max_n;
        let resist_rolling = p.rolling_coefficient
            * p.mass_kg
            * GRAVITY_MPS2
            * (vx_mps / ROLLING_FADE_MPS).clamp(-1.0, 1.0);
        let resist_drag = 0.5 * AIR_DENSITY_KG_M3 * p.drag_area_m2 * vx_mps * vx_mps.abs();
        let front_share = self.front_load_n / (self.front_load_n + self.rear_load_n);

        // Lateral wheel forces asked for: linear in slip angle.
        let alpha_front = (-w_front).atan2(u_front.abs().max(SLIP_SPEED_FLOOR_MPS));
        let alpha_rear = (-w_rear).atan2(u_rear.abs().max(SLIP_SPEED_FLOOR_MPS));
        let fy_front_asked = p.cornering_stiffness_front_n_per_rad * alpha_front;
        let fy_rear_asked = p.cornering_stiffness_rear_n_per_rad * alpha_rear;

        let fx_front = stopping_force(
            drive - (resist_rolling + resist_drag) * front_share,
            brake_total * p.brake_front_share,
            u_front,
            mass_front,
            dt_secs,
        );
        let fx_front = wheel_slip_control(fx_front, fy_front_asked, limit_front);
        let fx_rear = stopping_force(
            -(resist_rolling + resist_drag) * (1.0 - front_share),
            brake_total * (1.0 - p.brake_front_share),
            u_rear,
            mass_rear,
            dt_secs,
        );
        let fx_rear = wheel_slip_control(fx_rear, fy_rear_asked, limit_rear);

        // Lateral wheel forces within what the friction circle leaves.
        let fy_front = lateral_force(fy_front_asked, limit_front, fx_front);
        let fy_rear = lateral_force(fy_rear_asked, limit_rear, fx_rear);

        // Front wheel frame → car frame.
        AxleForces {
            front_long_n: fx_front * cos_d - fy_front * sin_d,
            front_lat_n: fx_front * sin_d + fy_front * cos_d,
            rear_long_n: fx_rear,
            rear_lat_n: fy_rear,
        }
    }
}

/// A longitudinal wheel force: the propulsive part `push_n`, plus a brake of up to
/// `brake_n` against the rolling speed `u_mps`, never more than stops `mass_kg` in one step.
fn stopping_force(push_n: f64, brake_n: f64, u_mps: f64, mass_kg: f64, dt_secs: f64) -> f64 {
    if brake_n <= 0.0 {
        return push_n;
    }
    // The force that would bring the axle's mass to rest this step, given the push.
    let to_rest = -u_mps * mass_kg / dt_secs - push_n;
    push_n + to_rest.clamp(-brake_n, brake_n)
}

/// The least share of the friction limit that ABS and traction control leave to braking or
/// driving, however hard the wheel corners: a car turning at the limit can still stop.
const SLIP_CONTROL_MIN_SHARE: f64 = 0.7;

/// ABS and traction control: a longitudinal wheel force `fx_n` beyond what the friction
/// circle of `limit_n` leaves after the cornering force the slip angle asks for
/// (`fy_asked_n`) is held back to it (never below `SLIP_CONTROL_MIN_SHARE` of the limit), so
/// a braking or accelerating wheel keeps steering instead of locking or spinning; a force
/// within the circle is passed unchanged.
fn wheel_slip_control(fx_n: f64, fy_asked_n: f64, limit_n: f64) -> f64 {
    let fy = fy_asked_n.abs().min(limit_n);
    let left = (limit_n * limit_n - fy * fy)
        .sqrt()
        .max(SLIP_CONTROL_MIN_SHARE * limit_n);
    fx_n.clamp(-left, left)
}

/// Saturates a lateral force to the friction circle left after the longitudinal force.
fn lateral_force(linear_n: f64, limit_n: f64, longitudinal_n: f64) -> f64 {
    let remaining = (limit_n * limit_n - longitudinal_n * longitudinal_n)
        .max(0.0)
        .sqrt();
    linear_n.clamp(-remaining, remaining)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SedanParams {
        SedanParams {
            mass_kg: 1500.0,
            yaw_inertia_kg_m2: 2600.0,
            cg_to_front_m: 1.08,
            cg_to_rear_m: 1.62,
            drive_power_w: 74000.0,
            drive_force_max_n: 4700.0,
            brake_force_max_n: 18000.0,
            brake_front_share: 0.6,
            max_steer_rad: 0.61,
            steer_rate_rad_per_s: 1.2,
            cornering_stiffness_front_n_per_rad: 95000.0,
            cornering_stiffness_rear_n_per_rad: 110000.0,
            drag_area_m2: 0.64,
            rolling_coefficient: 0.012,
        }
    }

    #[test]
    fn standing_car_with_turned_wheels_feels_no_force() {
        let mut tyres = TyreModel::new(params());
        for _ in 0..1000 {
            let f = tyres.step(Action::new(0.0, 0.0, 1.0), 0.0, 0.0, 0.0, 0.9, 0.005);
            assert_eq!(f, AxleForces::default());
        }
        assert!((tyres.steer_angle_rad() + 0.61).abs() < 1e-12);
    }

    #[test]
    fn steering_respects_the_rate_limit() {
        let mut tyres = TyreModel::new(params());
        tyres.step(Action::new(0.0, 0.0, -1.0), 10.0, 0.0, 0.0, 0.9, 0.1);
        assert!((tyres.steer_angle_rad() - 0.12).abs() < 1e-12);
    }

    #[test]
    fn braking_is_bounded_by_friction_and_never_reverses() {
        let mut tyres = TyreModel::new(params());
        let f = tyres.step(Action::FULL_BRAKE, 20.0, 0.0, 0.0, 0.6, 0.005);
        let total = f.front_long_n + f.rear_long_n;
        assert!((total + 0.6 * 1500.0 * GRAVITY_MPS2).abs() < 1.0, "{total}");
        // Nearly stopped: the brake removes at most the remaining speed.
        let f = tyres.step(Action::FULL_BRAKE, 0.001, 0.0, 0.0, 0.9, 0.005);
        let total = f.front_long_n + f.rear_long_n;
        assert!(total < 0.0 && total * 0.005 / 1500.0 > -0.0011, "{total}");
    }

    /// The front axle's friction limit for `params()` on a road of friction `mu` (N).
    fn front_limit_n(mu: f64) -> f64 {
        mu * 1500.0 * GRAVITY_MPS2 * 1.62 / 2.7
    }

    #[test]
    fn abs_keeps_a_braking_wheel_steering() {
        // 15 m/s, yawing at 0.3 rad/s with the wheels straight: the front slip angle asks for
        // about 2 kN of cornering force. Full brake on a hard-rain road (μ 0.5) asks for more
        // than the friction circle holds; without ABS the locked wheel would give no cornering
        // force at all.
        let mu = 0.5;
        let limit = front_limit_n(mu);
        let asked = 95000.0 * (-(1.08 * 0.3_f64) / 15.0).atan();
        let mut tyres = TyreModel::new(params());
        let f = tyres.step(Action::FULL_BRAKE, 15.0, 0.0, 0.3, mu, 0.005);
        assert!((f.front_lat_n - asked).abs() < 1.0, "{f:?}, asked {asked}");
        assert!(f.front_long_n < -0.7 * limit, "{f:?}");
        assert!(f.front_long_n.hypot(f.front_lat_n) <= limit + 1e-6, "{f:?}");
        // Braking straight, the whole circle still goes to braking.
        let f = tyres.step(Action::FULL_BRAKE, 15.0, 0.0, 0.0, mu, 0.005);
        assert!((f.front_long_n + limit).abs() < 1e-6, "{f:?}");
    }

    #[test]
    fn traction_control_keeps_an_accelerating_wheel_steering() {
        // Full throttle at 3 m/s asks for 4.7 kN of drive on a front axle that holds 4.4 kN
        // in hard rain, while the slip angle asks for cornering force.
        let mu = 0.5;
        let limit = front_limit_n(mu);
        let asked = 95000.0 * (-(1.08 * 0.3_f64) / 3.0).atan();
        let mut tyres = TyreModel::new(params());
        let f = tyres.step(Action::new(1.0, 0.0, 0.0), 3.0, 0.0, 0.3, mu, 0.005);
        let fy_expected = asked.clamp(-limit, limit);
        let fx_left = (limit * limit - fy_expected * fy_expected)
            .sqrt()
            .max(0.7 * limit);
        assert!((f.front_long_n - fx_left).abs() < 1.0, "{f:?}");
        assert!(f.front_lat_n < -0.5 * limit, "{f:?}");
        // A wheel cornering at the limit still brakes with 70 % of it.
        let f = tyres.step(Action::FULL_BRAKE, 3.0, 0.0, 0.3, mu, 0.005);
        assert!((f.front_long_n + 0.7 * limit).abs() < 1.0, "{f:?}");
    }

    #[test]
    fn drive_force_is_power_limited() {
        let mut tyres = TyreModel::new(params());
        let f = tyres.step(Action::new(1.0, 0.0, 0.0), 30.0, 0.0, 0.0, 0.9, 0.005);
        assert!(
            f.front_long_n < 74000.0 / 30.0 && f.front_long_n > 2000.0,
            "{}",
            f.front_long_n
        );
    }
}

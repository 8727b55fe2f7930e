//! Lateral and longitudinal controllers for following a lane path: pure pursuit on the
//! rear axle for steering, and a proportional-integral speed controller on throttle/brake.

use super::path::LanePath;
use crate::vehicle::{Action, EgoState};

/// Pure-pursuit steering toward a look-ahead point on a path.
#[derive(Debug, Clone)]
pub struct PurePursuit {
    /// Wheelbase of the car (m).
    pub wheelbase_m: f64,
    /// Distance from the centre of mass back to the rear axle (m).
    pub cg_to_rear_m: f64,
    /// Road-wheel angle at full lock (rad).
    pub max_steer_rad: f64,
    /// Look-ahead distance at standstill (m).
    pub lookahead_min_m: f64,
    /// Extra look-ahead per m/s of speed (s).
    pub lookahead_per_mps_s: f64,
}

impl PurePursuit {
    /// The steer command in −1..=1 (CARLA convention: positive turns right).
    pub fn steer(&self, path: &LanePath, state: &EgoState) -> f64 {
        let (sin, cos) = state.yaw_rad.sin_cos();
        let rear = [
            state.x_m - self.cg_to_rear_m * cos,
            state.y_m - self.cg_to_rear_m * sin,
        ];
        let Some(proj) = path.project(rear) else {
            return 0.0;
        };
        let lookahead = self.lookahead_min_m + self.lookahead_per_mps_s * state.speed_mps.max(0.0);
        let target = path.point_at(proj.s_m + lookahead);
        let dx = target[0] - rear[0];
        let dy = target[1] - rear[1];
        // Target in the car frame.
        let local_x = cos * dx + sin * dy;
        let local_y = -sin * dx + cos * dy;
        let dist2 = (local_x * local_x + local_y * local_y).max(1e-6);
        let curvature = 2.0 * local_y / dist2;
        let delta = (self.wheelbase_m * curvature).atan();
        (-delta / self.max_steer_rad).clamp(-1.0, 1.0)
    }
}

/// A proportional-integral speed controller producing throttle or brake.
#[derive(Debug, Clone)]
pub struct SpeedController {
    /// Throttle per m/s of speed error.
    pub kp: f64,
    /// Throttle per m·s⁻¹·s of integrated error.
    pub ki: f64,
    /// Brake per m/s of overspeed.
    pub brake_gain: f64,
    integral: f64,
}

impl SpeedController {
    /// A controller with the given gains.
    pub fn new(kp: f64, ki: f64, brake_gain: f64) -> Self {
        Self {
            kp,
            ki,
            brake_gain,
            integral: 0.0,
        }
    }

    /// Throttle and brake to approach `target_mps` from `speed_mps`, over `dt_secs`.
    pub fn command(&mut self, target_mps: f64, speed_mps: f64, dt_secs: f64) -> (f64, f64) {
        let error = target_mps - speed_mps;
        if target_mps <= 0.05 {
            self.integral = 0.0;
            return (0.0, 1.0);
        }
        if error < -0.5 {
            self.integral = 0.0;
            return (0.0, (self.brake_gain * -error).clamp(0.0, 1.0));
        }
        self.integral = (self.integral + error * dt_secs).clamp(-2.0, 2.0 / self.ki.max(1e-6));
        let throttle = (self.kp * error + self.ki * self.integral).clamp(0.0, 1.0);
        (throttle, 0.0)
    }
}

/// Follows a path at a target speed: pure pursuit plus the speed controller.
#[derive(Debug, Clone)]
pub struct PathFollower {
    /// Steering.
    pub steering: PurePursuit,
    /// Speed.
    pub speed: SpeedController,
}

impl PathFollower {
    /// A follower tuned for the sedan.
    pub fn for_sedan(params: &crate::vehicle::SedanParams) -> Self {
        Self {
            steering: PurePursuit {
                wheelbase_m: params.wheelbase_m(),
                cg_to_rear_m: params.cg_to_rear_m,
                max_steer_rad: params.max_steer_rad,
                // 3 m, not 4: a longer look-ahead at turning speed cut the inside of a tight
                // junction turn by 0.7 m and swung 1.25 m wide out of it (downtown_02, hard rain).
                lookahead_min_m: 3.0,
                lookahead_per_mps_s: 0.6,
            },
            speed: SpeedController::new(0.35, 0.08, 0.25),
        }
    }

    /// The action for this control period.
    pub fn action(
        &mut self,
        path: &LanePath,
        state: &EgoState,
        target_mps: f64,
        dt_secs: f64,
    ) -> Action {
        let steer = self.steering.steer(path, state);
        let (throttle, brake) = self.speed.command(target_mps, state.speed_mps, dt_secs);
        Action::new(throttle, brake, steer)
    }
}

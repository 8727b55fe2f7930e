//! The paper's action A = (throttle, brake, steer) in \[0,1\] × \[0,1\] × \[−1,1\].

use serde::{Deserialize, Serialize};

/// One control command, CARLA's convention: `steer > 0` turns right.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Action {
    /// Throttle pedal, 0..=1.
    pub throttle: f64,
    /// Brake pedal, 0..=1.
    pub brake: f64,
    /// Steering, −1 (full left) ..= 1 (full right).
    pub steer: f64,
}

impl Action {
    /// Full brake, wheels straight: the risk-averse fallback.
    pub const FULL_BRAKE: Action = Action {
        throttle: 0.0,
        brake: 1.0,
        steer: 0.0,
    };

    /// Builds an action, clamped into the valid ranges.
    pub fn new(throttle: f64, brake: f64, steer: f64) -> Self {
        Self {
            throttle,
            brake,
            steer,
        }
        .clamped()
    }

    /// The action with every component clamped into its range; a NaN component becomes the
    /// safe value (no throttle, full brake, straight wheels).
    pub fn clamped(self) -> Self {
        let clamp =
            |v: f64, lo: f64, hi: f64, nan: f64| if v.is_nan() { nan } else { v.clamp(lo, hi) };
        let brake = clamp(self.brake, 0.0, 1.0, 1.0);
        let throttle = if self.throttle.is_nan() || self.brake.is_nan() {
            0.0
        } else {
            clamp(self.throttle, 0.0, 1.0, 0.0)
        };
        Self {
            throttle,
            brake,
            steer: clamp(self.steer, -1.0, 1.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamping_and_nan_fall_back_to_braking() {
        let a = Action::new(2.0, -1.0, -3.0);
        assert_eq!(
            a,
            Action {
                throttle: 1.0,
                brake: 0.0,
                steer: -1.0
            }
        );
        let a = Action::new(0.5, f64::NAN, f64::NAN);
        assert_eq!(
            a,
            Action {
                throttle: 0.0,
                brake: 1.0,
                steer: 0.0
            }
        );
    }
}

//! Action mapping (the paper's Appendix A.1): a high-level action — a driving behaviour and a
//! speed control — becomes throttle, brake and steer. Speed controls map to pedals by Table A.1;
//! steering comes from a PID on the heading error toward the next navigation target point, so
//! the car always follows the route; a direction change (turn, lane change) that the route and
//! lanes do not call for here is not executed, and the trace says so.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::agent::Navigation;
use crate::vehicle::EgoState;

/// Speed control tokens (Table A.1).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SpeedControl {
    /// throttle 0.7, brake 0.
    ConstantSpeed,
    /// throttle max(0, prev − 0.2), brake 0.2.
    Deceleration,
    /// throttle max(0, prev − 0.4), brake 0.4.
    QuickDeceleration,
    /// throttle 0, brake 0.8.
    DecelerationToZero,
    /// throttle min(1, prev + 0.2), brake 0.
    Acceleration,
    /// throttle min(1, prev + 0.4), brake 0.
    QuickAcceleration,
}

impl SpeedControl {
    /// All six, in the table's order.
    pub const ALL: [SpeedControl; 6] = [
        Self::ConstantSpeed,
        Self::Deceleration,
        Self::QuickDeceleration,
        Self::DecelerationToZero,
        Self::Acceleration,
        Self::QuickAcceleration,
    ];

    /// The snake-case name.
    pub fn key(self) -> &'static str {
        match self {
            Self::ConstantSpeed => "constant_speed",
            Self::Deceleration => "deceleration",
            Self::QuickDeceleration => "quick_deceleration",
            Self::DecelerationToZero => "deceleration_to_zero",
            Self::Acceleration => "acceleration",
            Self::QuickAcceleration => "quick_acceleration",
        }
    }

    /// Whether this control slows the car.
    pub fn decelerates(self) -> bool {
        matches!(
            self,
            Self::Deceleration | Self::QuickDeceleration | Self::DecelerationToZero
        )
    }

    /// The nominal longitudinal acceleration a planner may assume for it (m/s²).
    pub fn nominal_accel_mps2(self) -> f64 {
        match self {
            Self::ConstantSpeed => 0.0,
            Self::Deceleration => -1.8,
            Self::QuickDeceleration => -3.5,
            Self::DecelerationToZero => -7.0,
            Self::Acceleration => 1.2,
            Self::QuickAcceleration => 2.2,
        }
    }
}

/// Driving behaviour tokens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DrivingBehavior {
    /// Keep to the route.
    MoveForward,
    /// Stop.
    Stop,
    /// Change lane to the left.
    ChangeLaneLeft,
    /// Change lane to the right.
    ChangeLaneRight,
    /// Turn left.
    TurnLeft,
    /// Turn right.
    TurnRight,
}

/// A high-level action: behaviour and speed control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct HighLevelAction {
    /// Driving behaviour.
    pub behavior: DrivingBehavior,
    /// Speed control.
    pub speed: SpeedControl,
}

/// Throttle and brake for `speed` given the previous step's throttle (Table A.1, exactly).
pub fn pedals(speed: SpeedControl, prev_throttle: f64) -> (f64, f64) {
    let prev = prev_throttle.clamp(0.0, 1.0);
    match speed {
        SpeedControl::ConstantSpeed => (0.7, 0.0),
        SpeedControl::Deceleration => ((prev - 0.2).max(0.0), 0.2),
        SpeedControl::QuickDeceleration => ((prev - 0.4).max(0.0), 0.4),
        SpeedControl::DecelerationToZero => (0.0, 0.8),
        SpeedControl::Acceleration => ((prev + 0.2).min(1.0), 0.0),
        SpeedControl::QuickAcceleration => ((prev + 0.4).min(1.0), 0.0),
    }
}

/// Pedals for a whole high-level action: `stop` releases the throttle and brakes with the
/// speed control's brake if it is a deceleration, else 0.8; below 0.3 m/s it holds at least 0.5.
pub fn action_pedals(action: HighLevelAction, prev_throttle: f64, speed_mps: f64) -> (f64, f64) {
    let (throttle, brake) = pedals(action.speed, prev_throttle);
    if action.behavior != DrivingBehavior::Stop {
        return (throttle, brake);
    }
    let brake = if action.speed.decelerates() {
        brake
    } else {
        0.8
    };
    let brake = if speed_mps < 0.3 {
        brake.max(0.5)
    } else {
        brake
    };
    (0.0, brake)
}

/// Where the route goes next, from its geometry 25 m ahead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RouteDirection {
    /// Straight on.
    Straight,
    /// A left turn.
    Left,
    /// A right turn.
    Right,
    /// A lateral shift to the left without a turn.
    LaneChangeLeft,
    /// A lateral shift to the right without a turn.
    LaneChangeRight,
}

/// The route's direction ahead of the ego (heading change over 25 m > 30° is a turn; a lateral
/// shift of more than 1.5 m with under 15° of heading change is a lane change).
pub fn route_direction(nav: &Navigation) -> RouteDirection {
    let s = nav.progress_m;
    let heading = |a: f64| {
        let p = nav.path.point_at(a);
        let q = nav.path.point_at(a + 2.0);
        (q[1] - p[1]).atan2(q[0] - p[0])
    };
    let h0 = heading(s);
    let h1 = heading(s + 25.0);
    let dh = wrap_angle(h1 - h0);
    if dh > 30f64.to_radians() {
        return RouteDirection::Left;
    }
    if dh < -30f64.to_radians() {
        return RouteDirection::Right;
    }
    let p0 = nav.path.point_at(s);
    let p1 = nav.path.point_at(s + 25.0);
    let (c, sn) = (h0.cos(), h0.sin());
    let lateral = -sn * (p1[0] - p0[0]) + c * (p1[1] - p0[1]);
    if dh.abs() < 15f64.to_radians() && lateral > 1.5 {
        RouteDirection::LaneChangeLeft
    } else if dh.abs() < 15f64.to_radians() && lateral < -1.5 {
        RouteDirection::LaneChangeRight
    } else {
        RouteDirection::Straight
    }
}

/// The behaviour that follows the route ahead, judged from the route geometry in a
/// navigation brief (points every 5 m in the car frame): as [`route_direction`] does.
pub fn route_behavior_of_brief(nav: &crate::rco::scene::NavigationBrief) -> DrivingBehavior {
    let p = &nav.path_ahead_car_m;
    if p.len() < 7 {
        return DrivingBehavior::MoveForward;
    }
    let heading = |i: usize| (p[i + 1][1] - p[i][1]).atan2(p[i + 1][0] - p[i][0]);
    let dh = wrap_angle(heading(5) - heading(0));
    let lateral = {
        let h0 = heading(0);
        let d = [p[5][0] - p[0][0], p[5][1] - p[0][1]];
        -h0.sin() * d[0] + h0.cos() * d[1]
    };
    if dh > 30f64.to_radians() {
        DrivingBehavior::TurnLeft
    } else if dh < -30f64.to_radians() {
        DrivingBehavior::TurnRight
    } else if dh.abs() < 15f64.to_radians() && lateral > 1.5 {
        DrivingBehavior::ChangeLaneLeft
    } else if dh.abs() < 15f64.to_radians() && lateral < -1.5 {
        DrivingBehavior::ChangeLaneRight
    } else {
        DrivingBehavior::MoveForward
    }
}

/// Whether a behaviour agrees with where the route goes: direction changes only where the route
/// makes them; moving forward and stopping always.
pub fn behavior_agrees(behavior: DrivingBehavior, direction: RouteDirection) -> bool {
    match behavior {
        DrivingBehavior::MoveForward | DrivingBehavior::Stop => true,
        DrivingBehavior::TurnLeft => direction == RouteDirection::Left,
        DrivingBehavior::TurnRight => direction == RouteDirection::Right,
        DrivingBehavior::ChangeLaneLeft => direction == RouteDirection::LaneChangeLeft,
        DrivingBehavior::ChangeLaneRight => direction == RouteDirection::LaneChangeRight,
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// A PID on the heading error toward the navigation target point (CARLA's lateral PID in
/// spirit). Output in −1..=1, positive steering right.
#[derive(Debug, Clone)]
pub struct SteeringPid {
    /// Proportional gain (steer per rad).
    pub kp: f64,
    /// Integral gain (steer per rad·s).
    pub ki: f64,
    /// Derivative gain (steer per rad/s).
    pub kd: f64,
    /// Target point distance at standstill (m).
    pub lookahead_min_m: f64,
    /// Extra target distance per m/s (s).
    pub lookahead_per_mps_s: f64,
    integral: f64,
    prev_error: Option<f64>,
}

impl Default for SteeringPid {
    fn default() -> Self {
        Self {
            kp: 1.1,
            ki: 0.05,
            kd: 0.08,
            lookahead_min_m: 4.5,
            lookahead_per_mps_s: 0.55,
            integral: 0.0,
            prev_error: None,
        }
    }
}

impl SteeringPid {
    /// The target point ahead on the route (world).
    pub fn target_point(&self, nav: &Navigation, ego: &EgoState) -> [f64; 2] {
        let ahead = self.lookahead_min_m + self.lookahead_per_mps_s * ego.speed_mps.max(0.0);
        nav.path.point_at(nav.progress_m + ahead)
    }

    /// The steer command toward the target point, `dt_s` after the last call.
    pub fn steer(&mut self, nav: &Navigation, ego: &EgoState, dt_s: f64) -> f64 {
        let target = self.target_point(nav, ego);
        let bearing = (target[1] - ego.y_m).atan2(target[0] - ego.x_m);
        let error = wrap_angle(bearing - ego.yaw_rad);
        let dt = dt_s.max(1e-3);
        self.integral = (self.integral + error * dt).clamp(-0.5, 0.5);
        let derivative = self.prev_error.map_or(0.0, |p| (error - p) / dt);
        self.prev_error = Some(error);
        // Left-positive error; CARLA's steer is right-positive.
        (-(self.kp * error + self.ki * self.integral + self.kd * derivative)).clamp(-1.0, 1.0)
    }

    /// Forgets the integral and derivative history.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_a1_golden_vectors() {
        // (control, previous throttle) → (throttle, brake), from the paper's Table A.1.
        let cases = [
            (SpeedControl::ConstantSpeed, 0.1, (0.7, 0.0)),
            (SpeedControl::ConstantSpeed, 0.9, (0.7, 0.0)),
            (SpeedControl::Deceleration, 0.5, (0.3, 0.2)),
            (SpeedControl::Deceleration, 0.1, (0.0, 0.2)),
            (SpeedControl::QuickDeceleration, 0.7, (0.3, 0.4)),
            (SpeedControl::QuickDeceleration, 0.3, (0.0, 0.4)),
            (SpeedControl::DecelerationToZero, 0.7, (0.0, 0.8)),
            (SpeedControl::Acceleration, 0.5, (0.7, 0.0)),
            (SpeedControl::Acceleration, 0.9, (1.0, 0.0)),
            (SpeedControl::QuickAcceleration, 0.5, (0.9, 0.0)),
            (SpeedControl::QuickAcceleration, 0.8, (1.0, 0.0)),
        ];
        for (control, prev, (t, b)) in cases {
            let (tt, bb) = pedals(control, prev);
            assert!(
                (tt - t).abs() < 1e-12 && (bb - b).abs() < 1e-12,
                "{control:?} prev {prev}: got ({tt}, {bb}), want ({t}, {b})"
            );
        }
    }

    #[test]
    fn stop_behaviour_brakes_and_holds() {
        let stop = |speed| HighLevelAction {
            behavior: DrivingBehavior::Stop,
            speed,
        };
        assert_eq!(
            action_pedals(stop(SpeedControl::ConstantSpeed), 0.7, 5.0),
            (0.0, 0.8)
        );
        assert_eq!(
            action_pedals(stop(SpeedControl::Deceleration), 0.7, 5.0),
            (0.0, 0.2)
        );
        assert_eq!(
            action_pedals(stop(SpeedControl::Deceleration), 0.7, 0.1),
            (0.0, 0.5)
        );
        let go = HighLevelAction {
            behavior: DrivingBehavior::TurnLeft,
            speed: SpeedControl::Acceleration,
        };
        assert_eq!(action_pedals(go, 0.5, 5.0), (0.7, 0.0));
    }

    #[test]
    fn direction_changes_need_the_route() {
        use DrivingBehavior as B;
        use RouteDirection as D;
        assert!(behavior_agrees(B::TurnLeft, D::Left));
        assert!(!behavior_agrees(B::TurnLeft, D::Straight));
        assert!(!behavior_agrees(B::TurnRight, D::Left));
        assert!(behavior_agrees(B::ChangeLaneRight, D::LaneChangeRight));
        assert!(!behavior_agrees(B::ChangeLaneLeft, D::LaneChangeRight));
        assert!(behavior_agrees(B::MoveForward, D::Right));
        assert!(behavior_agrees(B::Stop, D::Left));
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for a in [-10.0, -3.2, 0.0, 3.2, 7.0, 100.0] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI);
            assert!(((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9);
        }
    }
}

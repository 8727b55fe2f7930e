//! What a scenario asks of an NPC driver beyond the traffic rules: to run the signals and signs
//! (`red_light_runner`), to pull out from the kerb into its lane (`parking_cut_in`), and to brake
//! as hard as it can and stand for a while (`hard_braking_lead`). Background drivers carry the
//! default: no orders.

/// A scenario's orders to one driver.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ScenarioOrders {
    /// Drives through red lights and stop signs and into junctions without a reservation. Such
    /// a driver expects no one across its path, so it reacts to an ego cutting across it only
    /// after [`super::driver::REACTION_S`], as to an ego that broke the rules itself.
    pub runs_controls: bool,
    /// Starts off its lane's centre and steers onto it (a car leaving a parking place).
    pub pull_out: Option<PullOut>,
    /// An emergency stop, ordered or in progress.
    pub emergency_stop: Option<EmergencyStop>,
}

/// A driver leaving a kerbside place: its lateral offset from the lane's centre shrinks to
/// nothing, smoothly, over `over_m` of travel from `from_s_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PullOut {
    /// The offset at the start (m, right of the lane's centre; negative: left).
    pub offset_m: f64,
    /// Arc length on the driver's current lane where it starts (m).
    pub from_s_m: f64,
    /// Distance over which it reaches the centre (m).
    pub over_m: f64,
}

impl PullOut {
    /// The offset (m, right of the centre) at arc length `s_m`, and its slope d(offset)/ds.
    pub fn offset_at(&self, s_m: f64) -> (f64, f64) {
        let over = self.over_m.max(0.1);
        let u = ((s_m - self.from_s_m) / over).clamp(0.0, 1.0);
        // Smoothstep from 1 to 0: no kink where the pull-out starts or ends.
        let left = 1.0 - u * u * (3.0 - 2.0 * u);
        let slope = if (0.0..1.0).contains(&u) {
            -6.0 * u * (1.0 - u) / over
        } else {
            0.0
        };
        (self.offset_m * left, self.offset_m * slope)
    }

    /// Whether the driver has reached its lane's centre at `s_m`.
    pub fn done(&self, s_m: f64) -> bool {
        s_m >= self.from_s_m + self.over_m
    }
}

/// Braking as hard as the driver can to a standstill, then standing for `hold_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmergencyStop {
    /// How long it stands once stopped (s).
    pub hold_s: f64,
    /// Since when it has stood (s), once it has.
    pub stood_since_s: Option<f64>,
}

impl EmergencyStop {
    /// An emergency stop that stands for `hold_s` once the car is still.
    pub fn new(hold_s: f64) -> Self {
        Self {
            hold_s,
            stood_since_s: None,
        }
    }
}

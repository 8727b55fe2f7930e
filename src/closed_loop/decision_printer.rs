//! The closed loop's decision printer (`rco run --trace-decisions`, or `RCO_TRACE=1` at the
//! command line): one line per control tick on stderr with time, route distance, speed,
//! pedals, steering, the car's lateral offset from the route (left positive) and the driver's
//! account of its decision. A debugging aid, not part of the results.

use super::sink::{EpisodeSink, TickEvent};

/// Prints every decision to stderr.
#[derive(Debug, Clone, Copy, Default)]
pub struct DecisionPrinter;

impl EpisodeSink for DecisionPrinter {
    fn tick(&mut self, e: &TickEvent<'_>) {
        let obs = e.observation;
        let lateral = obs
            .navigation
            .lateral_offset_m(&obs.ego)
            .unwrap_or(f64::NAN);
        eprintln!(
            "t={:6.2} s={:7.1} v={:5.2} thr={:.2} brk={:.2} str={:+.2} lat={:+.2} {}",
            obs.time_s,
            obs.navigation.progress_m,
            obs.ego.speed_mps,
            e.action.throttle,
            e.action.brake,
            e.action.steer,
            lateral,
            e.reason
        );
    }
}

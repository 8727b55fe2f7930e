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
            .path
            .project_between(
                [obs.ego.x_m, obs.ego.y_m],
                obs.navigation.progress_m - 5.0,
                obs.navigation.progress_m + 5.0,
            )
            .map_or(f64::NAN, |p| p.lateral_m);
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

//! The decision trace and the counts of an episode: per overriding tick why a plan was made,
//! which condition failed, which constraint fired and what went to the actuators; and the
//! totals that the `rco` object of `rco run --json` reports (the paper's speed-control analysis
//! reads `speed_controls`).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::rco::action_mapping::{HighLevelAction, SpeedControl};
use crate::rco::safety_constraint_module::Constraint;

/// What happened on one tick while overriding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TickTrace {
    /// Time (s).
    pub time_s: f64,
    /// A plan was made this tick, and why.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planned: Option<String>,
    /// A condition failed this tick, and how.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub denied: Option<String>,
    /// The step executed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step: Option<HighLevelAction>,
    /// Constraints that fired.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub constraints: Vec<Constraint>,
    /// A direction change not executed because the route does not call for it.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub direction_ignored: bool,
    /// A reasoner failure and the fallback taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    /// Throttle, brake, steer sent.
    pub action: [f64; 3],
}

/// Counts of an episode, for `rco run --json`'s `rco` object.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RcoStats {
    /// The reasoner.
    pub reasoner: String,
    /// Ticks under LLM-RCO control.
    pub override_ticks: u64,
    /// Hand-overs from the base agent to LLM-RCO.
    pub handovers: u64,
    /// Plans made (first plans and replans).
    pub plans: u64,
    /// Plans made because the verifier denied a condition.
    pub replans: u64,
    /// Verifier denials, by reason.
    pub verifier_denials: BTreeMap<&'static str, u64>,
    /// Ticks on which each constraint fired.
    pub constraint_triggers: BTreeMap<&'static str, u64>,
    /// Steps executed with each speed control.
    pub speed_controls: BTreeMap<&'static str, u64>,
    /// Plans by strategy.
    pub strategies: BTreeMap<&'static str, u64>,
    /// Ticks spent waiting under stop-observe-move.
    pub wait_ticks: u64,
    /// Safety-constraint generations.
    pub constraint_generations: u64,
    /// Reasoner calls that failed.
    pub reasoner_errors: u64,
    /// Ticks braking on a fallback.
    pub fallback_ticks: u64,
    /// Steps cut by the step limit.
    pub truncated_steps: u64,
    /// Direction changes not executed.
    pub directions_ignored: u64,
}

impl RcoStats {
    /// Stats with every key present at zero, so the JSON always has the same shape.
    pub fn new(reasoner: String) -> Self {
        let mut s = Self {
            reasoner,
            ..Default::default()
        };
        for c in SpeedControl::ALL {
            s.speed_controls.insert(c.key(), 0);
        }
        for c in Constraint::ALL {
            s.constraint_triggers.insert(c.key(), 0);
        }
        for k in ["inconsistent_deficit", "hazard_mismatch"] {
            s.verifier_denials.insert(k, 0);
        }
        for k in ["move", "stop-observe-move"] {
            s.strategies.insert(k, 0);
        }
        s
    }

    /// Share of each speed control among executed steps (percent).
    pub fn speed_control_shares(&self) -> BTreeMap<&'static str, f64> {
        let total: u64 = self.speed_controls.values().sum();
        self.speed_controls
            .iter()
            .map(|(k, &n)| (*k, 100.0 * n as f64 / (total.max(1)) as f64))
            .collect()
    }
}

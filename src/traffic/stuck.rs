//! Taking NPC drivers that are stuck out of the world, as CARLA's Traffic Manager does (its
//! agent lifecycle stage, `VehicleRemoval` constants): a background driver that has gone no
//! faster than [`STOPPED_SPEED_MPS`] for [`STUCK_AFTER_S`], and is not waiting at a signal
//! that is not green, is removed; at most one every [`BETWEEN_REMOVALS_S`], the one idle
//! longest. Without it, two parties that each wait for the other (an NPC turning across the
//! ego's lane that stops for the ego's body, the ego waiting for that NPC) stand until the
//! route ends; with it the wait costs 90 s, inside the leaderboard's 180 s agent-blocked rule.
//!
//! Scenario drivers ([`super::Traffic::activate`]) are given longer, [`SCENARIO_STUCK_AFTER_S`]:
//! no scenario's act stands that long (the longest designed hold is a hard-braking lead's 5 s),
//! so one standing longer has finished its act and blocks the route like any other (a lead
//! vehicle that waits for ever to turn left across three lanes of oncoming traffic). It is
//! still removed before the leaderboard's 180 s agent-blocked rule would end the ego's route.
//! Removed drivers are not replaced, as in CARLA's leaderboard 1.0; every removal is reported
//! with its time.

use serde::Serialize;

use super::{Motion, Traffic};
use crate::town::network::{EndControl, LightState};

/// Below this speed a driver counts as standing (m/s), CARLA's `STOPPED_VELOCITY_THRESHOLD`.
pub const STOPPED_SPEED_MPS: f64 = 0.8;
/// A driver standing this long is stuck (s), CARLA's `BLOCKED_TIME_THRESHOLD`.
pub const STUCK_AFTER_S: f64 = 90.0;
/// A scenario's driver standing this long is stuck (s).
pub const SCENARIO_STUCK_AFTER_S: f64 = 120.0;
/// The least time between two removals (s), CARLA's `DELTA_TIME_BETWEEN_DESTRUCTIONS`.
pub const BETWEEN_REMOVALS_S: f64 = 10.0;

/// A driver taken out of the world because it was stuck.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StuckRemoval {
    /// Simulation time of the removal (s).
    pub t_s: f64,
    /// The actor's body name.
    pub actor: String,
    /// How long it had stood (s).
    pub idle_s: f64,
}

/// What the watch knows of one driver at a decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DriverIdle {
    /// Actor index.
    pub actor: usize,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Whether its lane ends at a signal that is not green now.
    pub at_non_green_signal: bool,
}

/// Idle clocks of the drivers and the removals made.
#[derive(Debug, Clone, Default)]
pub(super) struct StuckWatch {
    /// Per actor: since when it has stood (s), while it is a watched driver.
    idle_since_s: Vec<Option<f64>>,
    /// Per actor: scenario actors, stuck only after [`SCENARIO_STUCK_AFTER_S`].
    patient: Vec<bool>,
    last_removal_s: Option<f64>,
    removed: Vec<StuckRemoval>,
}

impl StuckWatch {
    /// Gives `actor` (a scenario's) [`SCENARIO_STUCK_AFTER_S`] before it counts as stuck.
    pub fn be_patient_with(&mut self, actor: usize) {
        if self.patient.len() <= actor {
            self.patient.resize(actor + 1, false);
        }
        self.patient[actor] = true;
    }

    /// The removals so far.
    pub fn removed(&self) -> &[StuckRemoval] {
        &self.removed
    }

    /// Updates the idle clocks from the drivers seen at `t_s` and returns the actor to remove,
    /// if one is stuck and the last removal is far enough back. Actors not in `drivers` lose
    /// their clock.
    pub fn update(&mut self, t_s: f64, drivers: &[DriverIdle]) -> Option<usize> {
        let mut seen = vec![false; self.idle_since_s.len()];
        // The driver idle longest among those past their threshold.
        let mut oldest: Option<(usize, f64)> = None;
        for d in drivers {
            if self.idle_since_s.len() <= d.actor {
                self.idle_since_s.resize(d.actor + 1, None);
                seen.resize(d.actor + 1, false);
            }
            seen[d.actor] = true;
            let since = self.idle_since_s[d.actor].get_or_insert(t_s);
            if d.speed_mps > STOPPED_SPEED_MPS || d.at_non_green_signal {
                *since = t_s;
            }
            let patient = self.patient.get(d.actor).copied().unwrap_or(false);
            let after = if patient {
                SCENARIO_STUCK_AFTER_S
            } else {
                STUCK_AFTER_S
            };
            if t_s - *since >= after && oldest.is_none_or(|(_, s)| *since < s) {
                oldest = Some((d.actor, *since));
            }
        }
        for (clock, seen) in self.idle_since_s.iter_mut().zip(seen) {
            if !seen {
                *clock = None;
            }
        }
        let (actor, _) = oldest?;
        let spaced = self
            .last_removal_s
            .is_none_or(|last| t_s - last >= BETWEEN_REMOVALS_S);
        spaced.then_some(actor)
    }

    /// Records that `actor` (named `name`) was removed at `t_s`.
    pub fn record(&mut self, actor: usize, name: &str, t_s: f64) {
        let since = self
            .idle_since_s
            .get_mut(actor)
            .and_then(Option::take)
            .unwrap_or(t_s);
        self.last_removal_s = Some(t_s);
        self.removed.push(StuckRemoval {
            t_s,
            actor: name.to_owned(),
            idle_s: t_s - since,
        });
    }
}

impl Traffic {
    /// Removes the driver stuck longest, if one is (see the module doc). Called once per
    /// decision round.
    pub(super) fn remove_stuck(&mut self, t_s: f64) {
        let net = &self.town.network;
        let drivers: Vec<DriverIdle> = self
            .actors
            .iter()
            .enumerate()
            .filter_map(|(i, a)| match &a.motion {
                Motion::Drive(d) => Some(DriverIdle {
                    actor: i,
                    speed_mps: d.speed_mps,
                    at_non_green_signal: match net.lanes[d.lane()].end_control {
                        EndControl::Signal { signal, approach } => self
                            .light_states
                            .get(signal)
                            .and_then(|a| a.get(approach))
                            .is_some_and(|s| *s != LightState::Green),
                        _ => false,
                    },
                }),
                _ => None,
            })
            .collect();
        if let Some(i) = self.stuck.update(t_s, &drivers) {
            self.actors[i].motion = Motion::Inactive;
            let name = self.actors[i].name.clone();
            self.stuck.record(i, &name, t_s);
        }
    }

    /// The drivers taken out of the world because they were stuck, in order.
    pub fn stuck_removals(&self) -> &[StuckRemoval] {
        self.stuck.removed()
    }
}

#[cfg(test)]
#[path = "stuck_tests.rs"]
mod tests;

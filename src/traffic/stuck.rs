//! Taking NPC drivers that are stuck out of the world, as CARLA's Traffic Manager does (its
//! agent lifecycle stage, `VehicleRemoval` constants): a background driver that has gone no
//! faster than [`STOPPED_SPEED_MPS`] for [`STUCK_AFTER_S`], and is not waiting at a signal
//! that is not green, is removed; at most one every [`BETWEEN_REMOVALS_S`], the one idle
//! longest.
//!
//! Waiting at a light that is not green restarts the clock, as in CARLA, but only until the
//! driver has stood through a whole green: once a green has begun and ended while it stood
//! (it did not move on it), the light no longer explains its wait, neither that red nor the
//! reds before (it would not have gone on them either), and its clock counts from when it
//! came to a stand. So a queue's head that does not go on green is removed 90 s after it
//! stopped, or at the end of the first green it stood through if that is later. Without
//! that, a queue whose head cannot go on green (a left turn across three lanes of oncoming
//! traffic that never leave a gap) is never removed: every red restarted the whole queue's
//! clocks.
//!
//! Without the removal, two parties that each wait for the other (an NPC turning across the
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
    /// How long it had counted as idle (s).
    pub idle_s: f64,
    /// Where it stood (world x, y in m).
    pub position_m: [f64; 2],
    /// Whether its lane ends at a signal (a queue at a light, a left turn that found no gap).
    pub at_signal: bool,
}

/// What the watch knows of one driver at a decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DriverIdle {
    /// Actor index.
    pub actor: usize,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// The light at the end of its lane, if that lane ends at a signal.
    pub light: Option<LightState>,
}

/// How far a standing driver's wait at its light has gone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum GreenWait {
    /// No light that is not green seen since it came to a stand.
    #[default]
    None,
    /// Its light is, or was, not green while it stood: the wait is the light's.
    AtRed,
    /// A green began while it stood.
    GreenBegan,
    /// It stood through a whole green: the light no longer explains the wait.
    StoodThrough,
}

/// One driver's idle clock.
#[derive(Debug, Clone, Copy, PartialEq)]
struct IdleClock {
    /// Since when it has stood (s).
    stood_since_s: f64,
    /// The last time its light excused the wait (s), while it stood.
    excused_s: f64,
    green: GreenWait,
}

impl IdleClock {
    fn new(t_s: f64) -> Self {
        Self {
            stood_since_s: t_s,
            excused_s: t_s,
            green: GreenWait::None,
        }
    }

    /// Since when it counts as idle (s): from when it came to a stand once it has stood
    /// through a whole green, else from the last moment its light excused the wait.
    fn idle_since_s(&self) -> f64 {
        match self.green {
            GreenWait::StoodThrough => self.stood_since_s,
            _ => self.excused_s,
        }
    }

    /// Advances the clock by one observation of the driver.
    fn observe(&mut self, t_s: f64, d: &DriverIdle) {
        if d.speed_mps > STOPPED_SPEED_MPS {
            *self = Self::new(t_s);
            return;
        }
        let Some(light) = d.light else {
            return;
        };
        let green = light == LightState::Green;
        self.green = match (self.green, green) {
            (GreenWait::None | GreenWait::AtRed, false) => {
                self.excused_s = t_s;
                GreenWait::AtRed
            }
            (GreenWait::AtRed, true) => GreenWait::GreenBegan,
            (GreenWait::GreenBegan, false) => GreenWait::StoodThrough,
            (wait, _) => wait,
        };
    }
}

/// Idle clocks of the drivers and the removals made.
#[derive(Debug, Clone, Default)]
pub(super) struct StuckWatch {
    /// Per actor: its idle clock, while it is a watched driver.
    clocks: Vec<Option<IdleClock>>,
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
        let mut seen = vec![false; self.clocks.len()];
        // The driver idle longest among those past their threshold.
        let mut oldest: Option<(usize, f64)> = None;
        for d in drivers {
            if self.clocks.len() <= d.actor {
                self.clocks.resize(d.actor + 1, None);
                seen.resize(d.actor + 1, false);
            }
            seen[d.actor] = true;
            let clock = self.clocks[d.actor].get_or_insert(IdleClock::new(t_s));
            clock.observe(t_s, d);
            let since = clock.idle_since_s();
            let patient = self.patient.get(d.actor).copied().unwrap_or(false);
            let after = if patient {
                SCENARIO_STUCK_AFTER_S
            } else {
                STUCK_AFTER_S
            };
            if t_s - since >= after && oldest.is_none_or(|(_, s)| since < s) {
                oldest = Some((d.actor, since));
            }
        }
        for (clock, seen) in self.clocks.iter_mut().zip(seen) {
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

    /// Records that `actor` (named `name`) was removed at `t_s`, standing at `position_m`,
    /// on a lane that ends at a signal or not.
    pub fn record(
        &mut self,
        actor: usize,
        name: &str,
        t_s: f64,
        position_m: [f64; 2],
        at_signal: bool,
    ) {
        let since = self
            .clocks
            .get_mut(actor)
            .and_then(Option::take)
            .map_or(t_s, |c| c.idle_since_s());
        self.last_removal_s = Some(t_s);
        self.removed.push(StuckRemoval {
            t_s,
            actor: name.to_owned(),
            idle_s: t_s - since,
            position_m,
            at_signal,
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
                    light: match net.lanes[d.lane()].end_control {
                        EndControl::Signal { signal, approach } => self
                            .light_states
                            .get(signal)
                            .and_then(|a| a.get(approach))
                            .copied(),
                        _ => None,
                    },
                }),
                _ => None,
            })
            .collect();
        if let Some(i) = self.stuck.update(t_s, &drivers) {
            let position_m = match &self.actors[i].motion {
                Motion::Drive(d) => d.pose(net).0,
                _ => [0.0; 2],
            };
            let at_signal = drivers.iter().any(|d| d.actor == i && d.light.is_some());
            self.actors[i].motion = Motion::Inactive;
            let name = self.actors[i].name.clone();
            self.stuck.record(i, &name, t_s, position_m, at_signal);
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

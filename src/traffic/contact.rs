//! What an actor does when its body touches the ego car. Actors are MuJoCo mocap bodies,
//! which have no give: one that keeps moving into the car shoves it aside however hard the
//! car brakes (`arterial_02`'s scenario cyclist pushed a standing car 15 m sideways into
//! another lane). Real road users stop at a collision:
//!
//! - a scripted scenario actor ([`Motion::Scripted`]) stops at its first contact with the ego
//!   and waits until the car is [`CLEAR_M`] clear of it, then goes on. Once it has waited
//!   [`GIVE_UP_AFTER_S`] it leaves the world, as CARLA's scenario clean-up removes a scenario's
//!   actors: a car that keeps pressing on an actor it cannot see (a masked pedestrian) is not
//!   held against it for ever. Every such removal is reported.
//! - an NPC driver ([`Motion::Drive`]) that runs into the ego (touching it, with the car ahead
//!   of its own centre) stops dead; its IDM drives it on once the way is free. A driver the
//!   ego runs into from behind drives on.

use serde::Serialize;

use super::{Motion, Traffic, stepping};
use crate::sim::Simulation;
use crate::vehicle::EgoState;

/// How far the car must be from a held actor's footprint for it to go on (m).
pub const CLEAR_M: f64 = 0.5;
/// How long a scripted actor waits against the car before it leaves the world (s).
pub const GIVE_UP_AFTER_S: f64 = 5.0;

/// A scripted actor taken out of the world after it had waited against the car.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactRemoval {
    /// Simulation time of the removal (s).
    pub t_s: f64,
    /// The actor's body name.
    pub actor: String,
    /// How long it had been held by the car (s).
    pub held_s: f64,
}

/// What a scripted actor does in one physics step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ScriptedMove {
    /// Moves on along its path.
    Advance,
    /// Stands against the car.
    Hold,
    /// Leaves the world: it has waited [`GIVE_UP_AFTER_S`].
    Leave,
}

/// Decides a scripted actor's step from whether its body touches the ego now, its position and
/// half size (m), and since when it has been held (`None`: not held), which it updates.
pub(super) fn scripted_move(
    held_since_s: &mut Option<f64>,
    touching: bool,
    at: [f64; 2],
    half_m: f64,
    ego: &EgoState,
    t_s: f64,
) -> ScriptedMove {
    if touching {
        held_since_s.get_or_insert(t_s);
    } else if held_since_s.is_some() {
        let near = stepping::in_box(
            at,
            ego.box_centre(),
            ego.yaw_rad,
            stepping::EGO_SIZE_M,
            half_m + CLEAR_M,
        );
        if !near {
            *held_since_s = None;
        }
    }
    match *held_since_s {
        None => ScriptedMove::Advance,
        Some(since) if t_s - since >= GIVE_UP_AFTER_S => ScriptedMove::Leave,
        Some(_) => ScriptedMove::Hold,
    }
}

/// Whether a driver at `at` heading `heading_rad` that touches the ego ran into it: the car's
/// shell centre lies ahead of the driver's centre.
pub(super) fn driver_ran_into_ego(at: [f64; 2], heading_rad: f64, ego: &EgoState) -> bool {
    let c = ego.box_centre();
    let (s, co) = heading_rad.sin_cos();
    (c[0] - at[0]) * co + (c[1] - at[1]) * s > 0.0
}

impl Traffic {
    /// Applies the contact rules of the module doc to every actor touching the ego after the
    /// last physics step; called before the actors move.
    pub(super) fn react_to_ego_contact(&mut self, sim: &Simulation, ego: &EgoState, t_s: f64) {
        let touching = sim.bodies_touching_ego();
        for i in 0..self.actors.len() {
            let touches = touching.contains(&self.actors[i].body);
            let half_m = self.actors[i].size_m[0].max(self.actors[i].size_m[1]) / 2.0;
            let pose = self.actor_pose(i);
            let leave = match &mut self.actors[i].motion {
                Motion::Drive(d) => {
                    if touches && pose.is_some_and(|(p, h, _)| driver_ran_into_ego(p, h, ego)) {
                        d.speed_mps = 0.0;
                    }
                    None
                }
                Motion::Scripted {
                    path,
                    s_m,
                    held_since_s,
                    ..
                } => {
                    let at = path.point_at(*s_m);
                    let since = *held_since_s;
                    match scripted_move(held_since_s, touches, at, half_m, ego, t_s) {
                        ScriptedMove::Leave => since,
                        ScriptedMove::Advance | ScriptedMove::Hold => None,
                    }
                }
                _ => None,
            };
            if let Some(since) = leave {
                self.actors[i].motion = Motion::Inactive;
                self.contact_removals.push(ContactRemoval {
                    t_s,
                    actor: self.actors[i].name.clone(),
                    held_s: t_s - since,
                });
            }
        }
    }

    /// The scripted actors taken out of the world after waiting against the car, in order.
    pub fn contact_removals(&self) -> &[ContactRemoval] {
        &self.contact_removals
    }
}

#[cfg(test)]
#[path = "contact_tests.rs"]
mod tests;

//! The actors of a town: NPC vehicles, bicycles and pedestrians as MuJoCo mocap bodies with
//! collision geometry, moved kinematically each physics step; traffic lights running their
//! phase plans; density presets and a seed (same seed, same traffic). Decisions (routes,
//! IDM, lights, stop signs, junction reservations, crossings) run at 20 Hz, motion at the
//! physics rate.

mod contact;
pub mod driver;
mod ego_conduct;
pub mod lane_change;
pub mod lights;
pub mod orders;
mod population;
mod ring;
pub mod sidewalks;
pub mod soak;
mod stepping;
mod stuck;
#[cfg(test)]
mod test_rig;
pub mod walker;

use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use contact::ContactRemoval;
use driver::Driver;
use lights::LampBindings;
pub use orders::{EmergencyStop, PullOut, ScenarioOrders};
use sidewalks::SidewalkGraph;
pub use stuck::StuckRemoval;
use walker::Walker;

use crate::kinds::ObjectClass;
use crate::town::Town;
use crate::town::compile::ActorPool;
use crate::town::network::LightState;

/// Traffic density presets.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    clap::ValueEnum,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Density {
    /// No traffic at all (scripted scenario actors only).
    None,
    /// Light traffic.
    Low,
    /// Ordinary traffic.
    #[default]
    Medium,
    /// Dense traffic, like Longest6.
    High,
}

impl Density {
    /// Vehicles, pedestrians and bicycles per kilometre of road lane.
    fn per_km(self) -> (f64, f64, f64) {
        match self {
            Self::None => (0.0, 0.0, 0.0),
            Self::Low => (2.0, 2.0, 0.4),
            Self::Medium => (4.5, 4.5, 0.8),
            Self::High => (8.0, 7.0, 1.4),
        }
    }

    /// The actor pool for a town at this density.
    pub fn pool(self, town: &Town) -> ActorPool {
        let km = town.network.lane_length_m() / 1000.0;
        let (v, p, b) = self.per_km();
        ActorPool {
            vehicles: (v * km).round() as usize,
            pedestrians: (p * km).round() as usize,
            bicycles: (b * km).round() as usize,
        }
    }
}

/// How an actor moves.
// A driver is the largest variant by some 300 bytes; with a few hundred actors, kept inline
// in one vector and read every step, that costs less than a box per driver.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Motion {
    /// Waiting underground, not in the world.
    Inactive,
    /// Driving the lane graph.
    Drive(Driver),
    /// Walking the sidewalks.
    Walk(Walker),
    /// Following a scripted polyline at a fixed speed (scenarios).
    Scripted {
        /// The path (built once: poses are read every physics step).
        path: crate::control::LanePath,
        /// Distance travelled along it (m).
        s_m: f64,
        /// Speed (m/s).
        speed_mps: f64,
        /// Since when it has stood against the ego after running into it (s); `None` while
        /// it moves (`traffic/contact.rs`).
        held_since_s: Option<f64>,
        /// Whether it leaves the world once it reaches the path's end (a cyclist whose
        /// crossing ends on a road, where it would stand in the way of whoever comes next).
        leaves_at_end: bool,
    },
    /// Standing at a pose (scenario occluders).
    Parked {
        /// Position.
        at: [f64; 2],
        /// Heading.
        yaw_rad: f64,
    },
}

/// One actor.
#[derive(Debug, Clone)]
pub struct Actor {
    /// Body name in the model.
    pub name: String,
    /// Class.
    pub class: ObjectClass,
    /// Mocap index.
    pub mocap: usize,
    /// Body id.
    pub body: usize,
    /// Length and width (m).
    pub size_m: [f64; 2],
    /// Motion.
    pub motion: Motion,
}

/// An actor as the privileged world-state API reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActorState {
    /// Body name.
    pub name: String,
    /// Class.
    pub class: ObjectClass,
    /// Position x, y (m).
    pub position_m: [f64; 2],
    /// Heading (rad).
    pub yaw_rad: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Length and width (m).
    pub size_m: [f64; 2],
}

/// Errors binding the traffic to a model.
#[derive(Debug, thiserror::Error)]
pub enum TrafficError {
    /// A pool body is missing.
    #[error("the model has no mocap body {0:?}: compile the town with the same actor pool")]
    MissingActor(String),
    /// A lamp is missing.
    #[error(transparent)]
    Lamp(#[from] lights::LampError),
}

/// A scripted change of a signal (scenarios): the approach shows `state` from `from_s` for
/// `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalOverride {
    /// Signal plan.
    pub signal: usize,
    /// Approach.
    pub approach: usize,
    /// State shown.
    pub state: LightState,
    /// Start time (s).
    pub from_s: f64,
    /// Duration (s).
    pub duration_s: f64,
}

/// All actors and lights of a town.
pub struct Traffic {
    town: Arc<Town>,
    sidewalks: SidewalkGraph,
    /// The actors.
    pub actors: Vec<Actor>,
    lamps: LampBindings,
    light_states: Vec<Vec<LightState>>,
    shown: Vec<Vec<Option<LightState>>>,
    overrides: Vec<SignalOverride>,
    rng: ChaCha8Rng,
    steps: u64,
    decide_every: u64,
    /// Pose and speed of every actor after the last step (None: inactive).
    poses: Vec<Option<([f64; 2], f64, f64)>>,
    /// Whether the ego entered its junction against the signal or sign, as the drivers see it.
    ego_conduct: ego_conduct::EgoConduct,
    /// Idle clocks of the drivers, and the stuck ones removed.
    stuck: stuck::StuckWatch,
    /// Scripted actors that left the world after waiting against the car.
    contact_removals: Vec<ContactRemoval>,
    /// Lane changes made to overtake slow traffic or to move back right after it.
    overtaking_lane_changes: usize,
}

impl std::fmt::Debug for Traffic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Traffic")
            .field("actors", &self.actors.len())
            .finish_non_exhaustive()
    }
}

impl Traffic {
    /// The town.
    pub fn town(&self) -> &Town {
        &self.town
    }

    /// The pedestrian network.
    pub fn sidewalks(&self) -> &SidewalkGraph {
        &self.sidewalks
    }

    /// Adds a scripted signal change.
    pub fn override_signal(&mut self, o: SignalOverride) {
        self.overrides.push(o);
    }

    /// The state a signal approach shows at `t_s`.
    pub fn light_at(&self, signal: usize, approach: usize, t_s: f64) -> LightState {
        for o in &self.overrides {
            if o.signal == signal
                && o.approach == approach
                && t_s >= o.from_s
                && t_s < o.from_s + o.duration_s
            {
                return o.state;
            }
        }
        self.town.network.signals[signal].state(approach, t_s)
    }

    /// Current light states, per signal and approach.
    pub fn light_states(&self) -> &[Vec<LightState>] {
        &self.light_states
    }

    /// Lane changes the drivers made so far to overtake slow traffic, or to move back right
    /// after it (`lane_change::overtake_slow`).
    pub fn overtaking_lane_changes(&self) -> usize {
        self.overtaking_lane_changes
    }

    /// Pose and speed of an actor after the last step, if active.
    pub fn actor_pose(&self, i: usize) -> Option<([f64; 2], f64, f64)> {
        self.poses.get(i).copied().flatten()
    }

    /// Every active actor, for the privileged world-state API (metrics, the expert).
    pub fn snapshot(&self) -> Vec<ActorState> {
        (0..self.actors.len())
            .filter_map(|i| {
                let (p, h, v) = self.actor_pose(i)?;
                let a = &self.actors[i];
                Some(ActorState {
                    name: a.name.clone(),
                    class: a.class,
                    position_m: p,
                    yaw_rad: h,
                    speed_mps: v,
                    size_m: a.size_m,
                })
            })
            .collect()
    }
}

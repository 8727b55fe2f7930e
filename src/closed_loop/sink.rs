//! What the closed loop tells its observers, as it happens: a perception frame rendered, a tick
//! decided, control handed over, an LLM exchange, an infraction, a scenario event. The recorder,
//! the video writer and the decision printer are sinks; every method has a no-op default, and
//! [`NoSink`] is the sink that does nothing. Sinks observe; nothing they do changes the episode.

use crate::agent::Observation;
use crate::deficit::PixelBox;
use crate::metrics::Infraction;
use crate::perception::{CameraView, Detection};
use crate::rco::{Handover, ReasonerExchange, TickTrace};
use crate::render::ObjectTable;
use crate::stage::scenario::ScenarioEvent;
use crate::stage::town_world::TownWorld;
use crate::vehicle::{Action, EgoState};

/// A perception frame, rendered, painted and perceived.
#[derive(Debug)]
pub struct FrameEvent<'a> {
    /// Simulation time (s).
    pub time_s: f64,
    /// Physics step.
    pub step: u64,
    /// Perception frame number.
    pub frame: u64,
    /// The cameras' frames.
    pub views: &'a [CameraView],
    /// Detections of all cameras.
    pub detections: &'a [Detection],
    /// The deficit regions to show, per camera: LLM-RCO's, found in the pixels, when it runs,
    /// else the painter's.
    pub deficits: &'a [Vec<PixelBox>],
    /// `deficit` (LLM-RCO's) or `painted` (the painter's).
    pub deficit_label: &'static str,
    /// The geom → object → class table of the frames' segmentation.
    pub objects: &'a ObjectTable,
    /// The world (for observers that show what the agent cannot see: actors, lights).
    pub world: &'a TownWorld,
    /// The ego now.
    pub ego: EgoState,
    /// The action in force.
    pub action: Action,
    /// Whether LLM-RCO drives.
    pub overriding: bool,
}

/// A control tick, decided.
#[derive(Debug)]
pub struct TickEvent<'a> {
    /// Physics step.
    pub step: u64,
    /// What the agent observed.
    pub observation: &'a Observation<'a>,
    /// The action sent to the actuators.
    pub action: Action,
    /// Route completion (%).
    pub completion_pct: f64,
    /// Whether LLM-RCO drives.
    pub overriding: bool,
    /// What LLM-RCO did this tick, when it drove.
    pub rco: Option<&'a TickTrace>,
    /// The driver's one-line account of the decision.
    pub reason: &'a str,
}

/// An observer of the closed loop.
pub trait EpisodeSink {
    /// Whether this sink wants the LLM's exchanges (prompts and replies).
    fn wants_exchanges(&self) -> bool {
        false
    }
    /// A perception frame.
    fn frame(&mut self, _event: &FrameEvent<'_>) {}
    /// A control tick.
    fn tick(&mut self, _event: &TickEvent<'_>) {}
    /// Control changed hands.
    fn handover(&mut self, _time_s: f64, _step: u64, _handover: &Handover) {}
    /// One call to a language model.
    fn exchange(&mut self, _exchange: &ReasonerExchange) {}
    /// An infraction, as the monitor found it.
    fn infraction(&mut self, _time_s: f64, _step: u64, _infraction: &Infraction) {}
    /// A scenario did something.
    fn scenario(&mut self, _time_s: f64, _step: u64, _event: &ScenarioEvent) {}
}

/// The sink that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSink;

impl EpisodeSink for NoSink {}

/// A sink from outside the closed loop (`RunConfig::observer`), shared with whoever made it:
/// the Gym server's running score reads the infractions through it. Each call locks it; a
/// poisoned lock is skipped (an observer cannot change the episode).
#[derive(Clone)]
pub struct SharedSink(pub std::sync::Arc<std::sync::Mutex<dyn EpisodeSink + Send>>);

impl std::fmt::Debug for SharedSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SharedSink")
    }
}

impl SharedSink {
    fn with(&self, f: impl FnOnce(&mut dyn EpisodeSink)) {
        if let Ok(mut s) = self.0.lock() {
            f(&mut *s);
        }
    }
}

impl EpisodeSink for SharedSink {
    fn wants_exchanges(&self) -> bool {
        self.0.lock().is_ok_and(|s| s.wants_exchanges())
    }
    fn frame(&mut self, event: &FrameEvent<'_>) {
        self.with(|s| s.frame(event));
    }
    fn tick(&mut self, event: &TickEvent<'_>) {
        self.with(|s| s.tick(event));
    }
    fn handover(&mut self, time_s: f64, step: u64, handover: &Handover) {
        self.with(|s| s.handover(time_s, step, handover));
    }
    fn exchange(&mut self, exchange: &ReasonerExchange) {
        self.with(|s| s.exchange(exchange));
    }
    fn infraction(&mut self, time_s: f64, step: u64, infraction: &Infraction) {
        self.with(|s| s.infraction(time_s, step, infraction));
    }
    fn scenario(&mut self, time_s: f64, step: u64, event: &ScenarioEvent) {
        self.with(|s| s.scenario(time_s, step, event));
    }
}

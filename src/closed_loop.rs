//! The closed loop: a route's world, the three cameras rendered at the perception rate with the
//! deficit painted in, perception from those frames, an agent acting at the control rate, the
//! infraction monitor, and the leaderboard scores at the end. `rco run` is this.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use crate::agent::{self, AgentKind, Navigation, Observation};
use crate::deficit::{DeficitConfig, DeficitPainter};
use crate::metrics::monitor::{EndReason, InfractionMonitor};
use crate::metrics::results::RouteRecord;
use crate::metrics::{Infraction, ScoringRules, route_completion, score_route};
use crate::perception::{CameraPose, Detection, Perception, PerceptionNoise};
use crate::rco::scene::CameraCalibration;
use crate::rco::{CameraInput, Rco, RcoConfig, RcoStats, TickTrace};
use crate::render::{CameraRenderer, Passes, RenderConfig, image_files};
use crate::route::Route;
use crate::scenario::ScenarioEvent;
use crate::traffic::Density;
use crate::vehicle::{Action, CAMERA_LABELS};
use crate::world::town_world::TownWorld;

/// The default route of `rco run`: short, finishes in well under two minutes here.
pub const DEFAULT_ROUTE: &str = "downtown_05";

/// Errors that stop an episode before it starts (during an episode, faults end the route).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The route did not load.
    #[error(transparent)]
    Route(#[from] crate::route::LoadRouteError),
    /// The world did not build.
    #[error(transparent)]
    World(#[from] crate::world::town_world::WorldError),
    /// Rendering could not start.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// The reasoner could not be set up.
    #[error("LLM-RCO reasoner: {0}")]
    Reasoner(String),
    /// The output directory could not be written.
    #[error("writing {path}: {message}")]
    Output {
        /// The path.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Route id or file.
    pub route: String,
    /// Agent.
    pub agent: AgentKind,
    /// Deficit.
    pub deficit: DeficitConfig,
    /// Traffic seed.
    pub seed: u64,
    /// Density override (the route's own by default).
    pub density: Option<Density>,
    /// Cameras.
    pub render: RenderConfig,
    /// Perception rate (Hz).
    pub perception_hz: f64,
    /// Control rate (Hz).
    pub control_hz: f64,
    /// Perception noise.
    pub noise: PerceptionNoise,
    /// Wall-clock limit (s): the system-time setting ends the route when reached.
    pub wall_limit_s: Option<f64>,
    /// Where to write the final camera images.
    pub out_dir: Option<PathBuf>,
    /// Stop after this much game time (s) even if the route goes on (benchmarks).
    pub max_game_s: Option<f64>,
    /// LLM-RCO, if on: overrides the base agent while a deficit is seen in the frames.
    pub rco: Option<RcoConfig>,
}

impl RunConfig {
    /// The agent's name.
    pub fn agent_label(&self) -> &'static str {
        match self.agent {
            AgentKind::Aggressive => "aggressive",
            AgentKind::Cautious => "cautious",
            AgentKind::Expert => "expert",
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            route: DEFAULT_ROUTE.into(),
            agent: AgentKind::Aggressive,
            deficit: DeficitConfig::default(),
            seed: 0,
            density: None,
            render: RenderConfig::default(),
            perception_hz: 10.0,
            control_hz: 20.0,
            noise: PerceptionNoise::default(),
            wall_limit_s: None,
            out_dir: None,
            max_game_s: None,
            rco: None,
        }
    }
}

/// One infraction as `rco run --json` lists it.
#[derive(Debug, Clone, Serialize)]
pub struct InfractionLine {
    /// Kind (leaderboard key).
    pub kind: &'static str,
    /// Time (s).
    pub time: f64,
    /// The other party.
    pub actor: Option<String>,
    /// Percentage (outside route lanes).
    pub value: f64,
}

/// What an episode produced.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Route id.
    pub route_id: String,
    /// Agent.
    pub agent: AgentKind,
    /// Deficit configuration.
    pub deficit: DeficitConfig,
    /// Seed.
    pub seed: u64,
    /// RC (0..100).
    pub route_completion: f64,
    /// IS (0..1).
    pub infraction_score: f64,
    /// DS (0..100).
    pub driving_score: f64,
    /// Longest6 variant (stop signs carry no penalty).
    pub driving_score_longest6: f64,
    /// IS with red lights and stop signs excluded (the paper's deficit runs).
    pub infraction_score_deficit_excluded: f64,
    /// DS with red lights and stop signs excluded.
    pub driving_score_deficit_excluded: f64,
    /// AS = route length / game time (m/s).
    pub average_speed_mps: f64,
    /// Leaderboard status.
    pub status: String,
    /// Infractions.
    pub infractions: Vec<InfractionLine>,
    /// Game (simulation) time (s).
    pub game_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Route length (m).
    pub route_length_m: f64,
    /// Distance driven along the route (m).
    pub progress_m: f64,
    /// SHA-256 of the final state.
    pub digest: String,
    /// Perception frames (three cameras each).
    pub perception_frames: u64,
    /// Closest approach to a pedestrian or bicycle (m, surface to surface, roughly); none if
    /// none was near.
    pub closest_vru_m: Option<f64>,
    /// What the scenarios did.
    pub scenario_events: Vec<ScenarioEvent>,
    /// Images written.
    pub images: Vec<String>,
    /// The agent's account of its last decision.
    pub last_decision: String,
    /// Where the wall-clock time went.
    pub timing: LoopTiming,
    /// Longest time the ego stood still (s, below 0.1 m/s).
    pub longest_standstill_s: f64,
    /// LLM-RCO's counts and trace; none when it was off.
    pub rco: Option<RcoReport>,
    /// The LLM ledger; none without an LLM reasoner.
    pub llm: Option<crate::llm::LlmStats>,
    /// Which clock limited the route: `game` (inference excluded) or `system` (a wall-clock
    /// limit that counts inference).
    pub clock: &'static str,
    /// The leaderboard record.
    #[serde(skip)]
    pub record: Option<RouteRecord>,
}

/// What LLM-RCO did in an episode (`rco` in `rco run --json`).
#[derive(Debug, Clone, Serialize)]
pub struct RcoReport {
    /// The counts.
    #[serde(flatten)]
    pub stats: RcoStats,
    /// Share of each speed control among executed steps (%).
    pub speed_control_shares: std::collections::BTreeMap<&'static str, f64>,
    /// The per-tick decision trace while overriding.
    pub trace: Vec<TickTrace>,
}

/// Wall-clock time spent in each part of the loop (s).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LoopTiming {
    /// Rendering the cameras, painting deficits, perception.
    pub cameras_s: f64,
    /// The agent's decisions.
    pub agent_s: f64,
    /// Scenarios, traffic, lights and MuJoCo.
    pub world_s: f64,
    /// The infraction monitor.
    pub monitor_s: f64,
    /// LLM-RCO's frame work: deficit regions from the pixels, consistency, range (inside
    /// `cameras_s`).
    pub rco_frames_s: f64,
    /// LLM-RCO's tick work: verifier, constraints, planning (inside `agent_s`).
    pub rco_act_s: f64,
    /// Physics steps.
    pub steps: u64,
}

/// Runs one episode.
///
/// # Errors
/// [`RunError`] when the episode cannot start; faults during it end the route with a status.
pub fn run(
    config: &RunConfig,
    mut progress: impl FnMut(f64, f64, f64),
) -> Result<RunResult, RunError> {
    let wall = Instant::now();
    // The reasoner first: a missing API key should not wait for the world to build.
    let reasoner = match config.rco.as_ref() {
        Some(c) => Some(c.build_reasoner().map_err(RunError::Reasoner)?),
        None => None,
    };
    let (route, town) = Route::load(&config.route)?;
    let route_id = route.spec.id.clone();
    let mut world = TownWorld::new(route, Arc::new(town), config.density, config.seed)?;
    let needs_cameras = config.agent != AgentKind::Expert || config.out_dir.is_some();
    let mut renderer = if needs_cameras {
        Some(CameraRenderer::new(world.sim.model(), config.render)?)
    } else {
        None
    };
    let painter = DeficitPainter::new(config.deficit);
    let perception = Perception::new(config.noise);
    let mut agent = agent::build(config.agent, world.sim.sedan());
    let mut rco = match (config.rco.as_ref(), reasoner) {
        (Some(c), Some(r)) => Some(Rco::new(
            c.clone(),
            r,
            world.route.spec.weather,
            world.route.spec.daylight,
        )),
        _ => None,
    };
    let mut standstill_since: Option<f64> = None;
    let mut longest_standstill_s: f64 = 0.0;
    let mut camera_frames = Vec::with_capacity(3);
    let mut monitor = InfractionMonitor::new(&world);
    let dt = world.sim.timestep_s();
    let per_control = (1.0 / config.control_hz / dt).round().max(1.0) as u64;
    let per_frame = (1.0 / config.perception_hz / dt).round().max(1.0) as u64;
    let mut detections: Vec<Detection> = Vec::new();
    let mut action = Action::FULL_BRAKE;
    let mut frames = 0u64;
    let mut next_report = 0.0;
    let mut timing = LoopTiming::default();
    // RCO_TRACE=1 prints every decision (a debugging aid, not part of the results).
    let trace = std::env::var_os("RCO_TRACE").is_some();
    let end = loop {
        let step = world.sim.steps();
        let t_cameras = Instant::now();
        if config.agent != AgentKind::Expert
            && step.is_multiple_of(per_frame)
            && let Some(r) = renderer.as_mut()
        {
            detections.clear();
            camera_frames.clear();
            let ego = world.sim.ego_state();
            let cams = world.sim.ego().cameras;
            for (ci, cam) in cams.iter().enumerate() {
                let pose = CameraPose::of(world.sim.data(), *cam, config.render.height);
                let Ok(mut frame) = r.render(world.sim.data_mut(), *cam, Passes::PERCEPTION) else {
                    break;
                };
                let calibration = CameraCalibration::relative_to(
                    &pose,
                    &ego,
                    config.render.width,
                    config.render.height,
                );
                let painted = painter.paint(&mut frame, r.objects(), ci, frames);
                detections.extend(perception.detect(
                    &frame,
                    &painted.mask,
                    r.objects(),
                    &pose,
                    &ego,
                    ci,
                    frames,
                ));
                camera_frames.push((calibration, frame));
            }
            if let Some(rco) = rco.as_mut() {
                let t_rco = Instant::now();
                let inputs: Vec<CameraInput<'_>> = camera_frames
                    .iter()
                    .map(|(calibration, frame)| CameraInput {
                        calibration: *calibration,
                        frame,
                    })
                    .collect();
                rco.observe(world.sim.time_s(), &ego, &inputs, &detections);
                timing.rco_frames_s += t_rco.elapsed().as_secs_f64();
            }
            frames += 1;
        }
        timing.cameras_s += t_cameras.elapsed().as_secs_f64();
        let t_agent = Instant::now();
        if step.is_multiple_of(per_control) {
            let nav = Navigation::new(
                &world.route.plan,
                &world.town.network,
                world.route_progress_m(),
            );
            let privileged = (config.agent == AgentKind::Expert).then(|| world.world_state());
            let obs = Observation {
                time_s: world.sim.time_s(),
                dt_s: per_control as f64 * dt,
                ego: world.sim.ego_state(),
                detections: &detections,
                navigation: &nav,
                privileged: privileged.as_ref(),
            };
            action = agent.act(&obs);
            if let Some(rco) = rco.as_mut() {
                let t_rco = Instant::now();
                action = rco.act(&obs, action);
                timing.rco_act_s += t_rco.elapsed().as_secs_f64();
            }
            let v = obs.ego.speed_mps.abs();
            if v < 0.1 {
                let since = *standstill_since.get_or_insert(obs.time_s);
                longest_standstill_s = longest_standstill_s.max(obs.time_s - since);
            } else {
                standstill_since = None;
            }
            if trace {
                eprintln!(
                    "t={:6.2} s={:7.1} v={:5.2} thr={:.2} brk={:.2} {}",
                    obs.time_s,
                    nav.progress_m,
                    obs.ego.speed_mps,
                    action.throttle,
                    action.brake,
                    match rco.as_ref() {
                        Some(r) if r.overriding() => r.last_reason(),
                        _ => agent.last_reason(),
                    }
                );
            }
        }
        timing.agent_s += t_agent.elapsed().as_secs_f64();
        let t_world = Instant::now();
        if world.step(action).is_err() {
            break EndReason::SimulationError;
        }
        timing.world_s += t_world.elapsed().as_secs_f64();
        timing.steps += 1;
        let t_monitor = Instant::now();
        monitor.check_contacts(&world);
        let checks = world.sim.steps().is_multiple_of(per_control);
        let ended = if checks { monitor.update(&world) } else { None };
        timing.monitor_s += t_monitor.elapsed().as_secs_f64();
        if checks {
            if let Some(end) = ended {
                break end;
            }
            if config.max_game_s.is_some_and(|l| world.sim.time_s() >= l) {
                break EndReason::Timeout;
            }
            if config
                .wall_limit_s
                .is_some_and(|l| wall.elapsed().as_secs_f64() > l)
            {
                break EndReason::SystemTimeout;
            }
            if world.sim.time_s() >= next_report {
                progress(
                    world.sim.time_s(),
                    world.route_progress_m(),
                    world.sim.ego_state().speed_mps,
                );
                next_report += 10.0;
            }
        }
    };
    let mut images = Vec::new();
    if let (Some(dir), Some(r)) = (&config.out_dir, renderer.as_mut()) {
        std::fs::create_dir_all(dir).map_err(|e| RunError::Output {
            path: dir.clone(),
            message: e.to_string(),
        })?;
        let cams = world.sim.ego().cameras;
        for (ci, (label, cam)) in CAMERA_LABELS.iter().zip(cams).enumerate() {
            let mut frame = r.render(world.sim.data_mut(), cam, Passes::ALL)?;
            painter.paint(&mut frame, r.objects(), ci, frames);
            let path = dir.join(format!("{label}_rgb.png"));
            image_files::write_rgb(&path, &frame)?;
            images.push(path.display().to_string());
        }
    }
    let game_time_s = world.sim.time_s();
    let ego = world.sim.ego_state();
    let infractions: Vec<Infraction> = monitor.finish(game_time_s, [ego.x_m, ego.y_m]);
    let length = world.route.plan.length_m();
    let progress_m = world.route_progress_m();
    let rc = if end == EndReason::Completed {
        route_completion(length, length, 0.0)
    } else {
        route_completion(progress_m, length, length - progress_m)
    };
    let plain = score_route(&infractions, rc, ScoringRules::default());
    let l6 = score_route(
        &infractions,
        rc,
        ScoringRules {
            longest6: true,
            exclude_lights_and_stops: false,
        },
    );
    let excluded = score_route(
        &infractions,
        rc,
        ScoringRules {
            longest6: false,
            exclude_lights_and_stops: true,
        },
    );
    let wall_time_s = wall.elapsed().as_secs_f64();
    let record = RouteRecord {
        route_id: route_id.clone(),
        status: end.status().to_owned(),
        scores: plain,
        scores_longest6: l6,
        scores_deficit_excluded: excluded,
        infractions: infractions.clone(),
        route_length_m: length,
        game_time_s,
        wall_time_s,
    };
    Ok(RunResult {
        route_id,
        agent: config.agent,
        deficit: config.deficit,
        seed: config.seed,
        route_completion: plain.route_completion,
        infraction_score: plain.infraction_score,
        driving_score: plain.driving_score,
        driving_score_longest6: l6.driving_score,
        infraction_score_deficit_excluded: excluded.infraction_score,
        driving_score_deficit_excluded: excluded.driving_score,
        average_speed_mps: length / game_time_s.max(1e-9),
        status: end.status().to_owned(),
        infractions: infractions
            .iter()
            .map(|i| InfractionLine {
                kind: i.kind.key(),
                time: i.time_s,
                actor: i.actor.clone(),
                value: i.value,
            })
            .collect(),
        game_time_s,
        wall_time_s,
        route_length_m: length,
        progress_m,
        digest: world.sim.state_digest(),
        perception_frames: frames,
        closest_vru_m: monitor
            .closest_vru_m
            .is_finite()
            .then_some(monitor.closest_vru_m),
        scenario_events: world.scenario_events().to_vec(),
        images,
        last_decision: match rco.as_ref() {
            Some(r) if r.overriding() => format!("LLM-RCO: {}", r.last_reason()),
            _ => agent.last_reason().to_owned(),
        },
        timing,
        longest_standstill_s,
        llm: rco.as_ref().and_then(Rco::llm_stats),
        clock: if config.wall_limit_s.is_some() {
            "system"
        } else {
            "game"
        },
        rco: rco.map(|r| RcoReport {
            stats: r.stats().clone(),
            speed_control_shares: r.stats().speed_control_shares(),
            trace: r.trace().to_vec(),
        }),
        record: Some(record),
    })
}

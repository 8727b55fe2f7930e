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
    /// Video could not start.
    #[error(transparent)]
    Video(#[from] crate::video::VideoError),
    /// Recording could not start.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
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
    /// Rerun recording.
    pub record: crate::record::RecordConfig,
    /// Write an MP4 of the three-view mosaic here.
    pub video: Option<PathBuf>,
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
            record: crate::record::RecordConfig::default(),
            video: None,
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
    /// The video written, if any.
    pub video: Option<VideoReport>,
    /// Which clock limited the route: `game` (inference excluded) or `system` (a wall-clock
    /// limit that counts inference).
    pub clock: &'static str,
    /// The leaderboard record.
    #[serde(skip)]
    pub record: Option<RouteRecord>,
}

/// The video of an episode.
#[derive(Debug, Clone, Serialize)]
pub struct VideoReport {
    /// Where.
    pub path: String,
    /// Frames written (one per perception frame).
    pub frames: u64,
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
    /// Recording to Rerun (frames inside `cameras_s`, series inside `agent_s`, events after
    /// the monitor).
    pub record_s: f64,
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
    let recorder = if config.record.enabled() {
        let name = format!(
            "{route_id} {} {} seed {}",
            config.agent_label(),
            config.deficit.class.label(),
            config.seed
        );
        let r = crate::record::Recorder::new(&config.record, &name)?;
        record_map(&r, &world);
        Some(r)
    } else {
        None
    };
    let mut recorded = RecordState::default();
    let mut video = match &config.video {
        Some(path) => Some(crate::video::VideoWriter::new(path, config.perception_hz)?),
        None => None,
    };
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
    if let Some(rco) = rco.as_mut() {
        rco.keep_exchanges(recorder.is_some());
    }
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
                let clean =
                    (recorder.is_some() && config.record.clean_frames).then(|| frame.rgb.clone());
                let calibration = CameraCalibration::relative_to(
                    &pose,
                    &ego,
                    config.render.width,
                    config.render.height,
                );
                let painted = painter.paint(&mut frame, r.objects(), ci, frames);
                let painted_regions = painted.regions.clone();
                detections.extend(perception.detect(
                    &frame,
                    &painted.mask,
                    r.objects(),
                    &pose,
                    &ego,
                    ci,
                    frames,
                ));
                camera_frames.push((calibration, frame, pose, clean, painted_regions));
            }
            if let Some(rco) = rco.as_mut() {
                let t_rco = Instant::now();
                let inputs: Vec<CameraInput<'_>> = camera_frames
                    .iter()
                    .map(|(calibration, frame, ..)| CameraInput {
                        calibration: *calibration,
                        frame,
                    })
                    .collect();
                rco.observe(world.sim.time_s(), &ego, &inputs, &detections);
                timing.rco_frames_s += t_rco.elapsed().as_secs_f64();
            }
            if let Some(v) = video.as_mut() {
                let t_rec = Instant::now();
                let mosaic = video_frame(
                    &camera_frames,
                    &detections,
                    rco.as_ref(),
                    &world.sim.ego_state(),
                    action,
                );
                if let Err(e) = v.push(&mosaic) {
                    log::warn!("video: {e}; no more frames are written");
                    video = None;
                }
                timing.record_s += t_rec.elapsed().as_secs_f64();
            }
            if let Some(rec) = &recorder {
                let t_rec = Instant::now();
                rec.set_time(world.sim.time_s(), step as i64);
                record_frame(rec, &camera_frames, &detections, rco.as_ref(), r.objects());
                record_world(rec, &world, &mut recorded);
                timing.record_s += t_rec.elapsed().as_secs_f64();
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
            if let Some(rec) = &recorder {
                let t_rec = Instant::now();
                rec.set_time(obs.time_s, step as i64);
                if let Some(rco) = rco.as_mut() {
                    record_exchanges(rec, &rco.take_exchanges());
                }
                record_tick(
                    rec,
                    &obs,
                    action,
                    100.0 * nav.progress_m / world.route.plan.length_m().max(1e-9),
                    rco.as_ref(),
                    &mut recorded,
                );
                timing.record_s += t_rec.elapsed().as_secs_f64();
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
        if let Some(rec) = &recorder
            && checks
        {
            let t_rec = Instant::now();
            record_events(
                rec,
                &monitor.infractions,
                world.scenario_events(),
                &mut recorded,
                config.record.flush_every_ticks,
            );
            timing.record_s += t_rec.elapsed().as_secs_f64();
        }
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
    let video_report = match (video, &config.video) {
        (Some(v), Some(path)) => match v.finish() {
            Ok(frames) => Some(VideoReport {
                path: path.display().to_string(),
                frames,
            }),
            Err(e) => {
                log::warn!("video: {e}");
                None
            }
        },
        _ => None,
    };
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
        video: video_report,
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

/// What the recorder has already logged.
#[derive(Debug, Default)]
struct RecordState {
    infractions: usize,
    scenario_events: usize,
    overriding: bool,
    trace_len: usize,
    trail: Vec<[f64; 2]>,
    ticks: u64,
}

/// Logs the static map: lane centre lines, buildings (from the model's geoms), the route.
fn record_map(rec: &crate::record::Recorder, world: &TownWorld) {
    let lanes: Vec<Vec<[f64; 2]>> = world
        .town
        .network
        .lanes
        .iter()
        .map(|l| l.path.points().to_vec())
        .collect();
    let model = world.sim.model();
    let objects = crate::render::ObjectTable::new(model);
    let data = world.sim.data();
    let mut buildings = Vec::new();
    for g in 0..model.ngeom() as usize {
        let Some(o) = objects.object_of_geom(g).and_then(|i| objects.object(i)) else {
            continue;
        };
        if o.class != crate::world::ObjectClass::Building {
            continue;
        }
        let (p, m, size) = (
            data.geom_xpos()[g],
            data.geom_xmat()[g],
            model.geom_size()[g],
        );
        buildings.push(crate::record::WorldBox {
            centre: p,
            half: size,
            yaw_rad: m[3].atan2(m[0]),
            rgb: crate::world::ObjectClass::Building.color(),
            label: String::new(),
        });
    }
    rec.map(&lanes, &buildings, world.route.plan.path.points());
}

type RecordedFrame = (
    CameraCalibration,
    crate::render::CameraFrame,
    CameraPose,
    Option<Vec<u8>>,
    Vec<crate::deficit::PixelBox>,
);

/// The deficit regions to show per camera, with their label: LLM-RCO's, found in the pixels,
/// when it runs (`deficit`), else the painter's (`painted`).
fn camera_deficits(
    frames: &[RecordedFrame],
    rco: Option<&Rco>,
) -> Vec<(Vec<crate::deficit::PixelBox>, &'static str)> {
    (0..frames.len())
        .map(|c| match rco.and_then(Rco::latest_frame) {
            Some(view) => (view.regions_of(c).map(|r| r.bbox).collect(), "deficit"),
            None => (frames[c].4.clone(), "painted"),
        })
        .collect()
}

/// Logs one perception frame: images, poses, detections, deficit regions (LLM-RCO's from the
/// pixels when it runs, else the painter's).
fn record_frame(
    rec: &crate::record::Recorder,
    frames: &[RecordedFrame],
    detections: &[Detection],
    rco: Option<&Rco>,
    objects: &crate::render::ObjectTable,
) {
    let cams: Vec<crate::record::CameraLog<'_>> = frames
        .iter()
        .zip(CAMERA_LABELS)
        .map(
            |((_, frame, pose, clean, _), label)| crate::record::CameraLog {
                label,
                pos: pose.pos,
                mat: pose.mat,
                focal_px: pose.focal_px,
                frame,
                clean_rgb: clean.as_deref(),
            },
        )
        .collect();
    let dets: Vec<Vec<crate::record::LabelledBox>> = (0..frames.len())
        .map(|c| {
            detections
                .iter()
                .filter(|d| d.camera == c)
                .map(|d| crate::record::LabelledBox {
                    bbox: d.bbox,
                    label: match d.light {
                        Some(l) => format!("{} {l:?}", d.class.label()),
                        None => d.class.label().to_owned(),
                    },
                })
                .collect()
        })
        .collect();
    let deficits: Vec<Vec<crate::record::LabelledBox>> = camera_deficits(frames, rco)
        .into_iter()
        .map(|(boxes, label)| {
            boxes
                .into_iter()
                .map(|bbox| crate::record::LabelledBox {
                    bbox,
                    label: label.into(),
                })
                .collect()
        })
        .collect();
    rec.cameras(&cams, &dets, &deficits, objects);
}

/// Logs the ego, its trail, the actors and the lights (the observer's privileged view).
fn record_world(rec: &crate::record::Recorder, world: &TownWorld, state: &mut RecordState) {
    let ws = world.world_state();
    let ego = crate::record::WorldBox {
        centre: [ws.ego.x_m, ws.ego.y_m, 0.72],
        half: [2.3, 0.925, 0.72],
        yaw_rad: ws.ego.yaw_rad,
        rgb: [255, 120, 0],
        label: "ego".into(),
    };
    if state
        .trail
        .last()
        .is_none_or(|p| (p[0] - ws.ego.x_m).hypot(p[1] - ws.ego.y_m) > 1.0)
    {
        state.trail.push([ws.ego.x_m, ws.ego.y_m]);
        if state.trail.len() > 4000 {
            state.trail.remove(0);
        }
    }
    let actors: Vec<crate::record::WorldBox> = ws
        .actors
        .iter()
        .map(|a| {
            let height = match a.class {
                crate::world::ObjectClass::Pedestrian => 1.75,
                crate::world::ObjectClass::Bicycle => 1.7,
                _ => 1.5,
            };
            crate::record::WorldBox {
                centre: [a.position_m[0], a.position_m[1], height / 2.0],
                half: [a.size_m[0] / 2.0, a.size_m[1] / 2.0, height / 2.0],
                yaw_rad: a.yaw_rad,
                rgb: a.class.color(),
                label: a.name.clone(),
            }
        })
        .collect();
    let lights: Vec<([f64; 3], [u8; 3], String)> = ws
        .lights
        .iter()
        .map(|l| {
            let rgb = match l.state {
                crate::town::LightState::Red => [255, 30, 30],
                crate::town::LightState::Yellow => [255, 200, 0],
                crate::town::LightState::Green => [30, 220, 60],
            };
            (
                [l.centre[0], l.centre[1], 5.0],
                rgb,
                format!("{} {:?}", l.junction, l.state),
            )
        })
        .collect();
    rec.world(&ego, Some(&state.trail), &actors, &lights);
}

/// Logs each LLM exchange of this tick under `events/llm`, its images as references to the
/// camera frames already in the recording.
fn record_exchanges(rec: &crate::record::Recorder, exchanges: &[crate::rco::ReasonerExchange]) {
    for e in exchanges {
        rec.event("events/llm", &exchange_text(e), e.outcome != "ok");
    }
}

/// An LLM exchange as readable text.
pub fn exchange_text(e: &crate::rco::ReasonerExchange) -> String {
    use std::fmt::Write as _;
    let mut out = format!("{} · {} · {}\n", e.call, e.model, e.outcome);
    if !e.images.is_empty() {
        out.push_str("images:");
        for i in &e.images {
            let _ = write!(
                out,
                " {} @ {:.2} s (frame {});",
                i.entity_path(),
                i.time_s,
                i.frame
            );
        }
        out.push('\n');
    }
    let _ = write!(
        out,
        "--- system ---\n{}\n--- user ---\n{}\n",
        e.system, e.user
    );
    for (n, r) in e.replies.iter().enumerate() {
        let _ = write!(out, "--- reply {} ---\n{r}\n", n + 1);
    }
    out
}

/// Logs the car's series, the constraints that fired and LLM-RCO's events of this tick.
fn record_tick(
    rec: &crate::record::Recorder,
    obs: &Observation<'_>,
    action: Action,
    completion_pct: f64,
    rco: Option<&Rco>,
    state: &mut RecordState,
) {
    rec.series(
        &crate::record::TickSeries {
            speed_mps: obs.ego.speed_mps,
            throttle: action.throttle,
            brake: action.brake,
            steer: action.steer,
            accel_x_mps2: obs.ego.accel_x_mps2,
            yaw_rate_rps: obs.ego.yaw_rate_rps,
            route_completion: completion_pct,
        },
        &[],
    );
    let Some(rco) = rco else {
        return;
    };
    if rco.overriding() != state.overriding {
        state.overriding = rco.overriding();
        let text = if state.overriding {
            "LLM-RCO takes over: a deficit is seen".to_owned()
        } else {
            format!("control back to the base agent: {}", rco.last_reason())
        };
        rec.event("events/rco", &text, false);
    }
    let trace = rco.trace();
    let fired: Vec<(&str, bool)> = crate::rco::safety_constraint_module::Constraint::ALL
        .iter()
        .map(|c| {
            let on = trace.len() > state.trace_len
                && trace.last().is_some_and(|t| {
                    t.constraints.contains(c) && (t.time_s - obs.time_s).abs() < 1e-9
                });
            (c.key(), on)
        })
        .collect();
    if rco.overriding() {
        rec.series_constraints(&fired);
    }
    for t in &trace[state.trace_len.min(trace.len())..] {
        if let Some(p) = &t.planned {
            let text = match &t.plan_detail {
                Some(d) => format!("plan: {p}\n{d}"),
                None => format!("plan: {p}"),
            };
            rec.event("events/rco", &text, false);
        }
        if let Some(d) = &t.denied {
            rec.event("events/rco", &format!("verifier denied: {d}"), true);
        }
        if let Some(f) = &t.fallback {
            rec.event("events/rco", &format!("fallback: {f}"), true);
        }
    }
    state.trace_len = trace.len();
}

/// Logs new infractions and scenario events; flushes every `flush_every` ticks and at every
/// infraction.
fn record_events(
    rec: &crate::record::Recorder,
    infractions: &[Infraction],
    scenario_events: &[ScenarioEvent],
    state: &mut RecordState,
    flush_every: u64,
) {
    state.ticks += 1;
    let mut flush = state
        .ticks
        .is_multiple_of(if flush_every == 0 { 100 } else { flush_every });
    for i in &infractions[state.infractions.min(infractions.len())..] {
        rec.event(
            "events/infractions",
            &format!(
                "{} at {:.1} s {}",
                i.kind.key(),
                i.time_s,
                i.actor.as_deref().unwrap_or("")
            ),
            true,
        );
        flush = true;
    }
    state.infractions = infractions.len();
    for e in &scenario_events[state.scenario_events.min(scenario_events.len())..] {
        rec.event("events/scenarios", &e.what, false);
    }
    state.scenario_events = scenario_events.len();
    if flush {
        rec.flush();
    }
}

/// The video mosaic of one perception frame.
fn video_frame(
    frames: &[RecordedFrame],
    detections: &[Detection],
    rco: Option<&Rco>,
    ego: &crate::vehicle::EgoState,
    action: Action,
) -> crate::video::mosaic::Canvas {
    let dets: Vec<Vec<crate::deficit::PixelBox>> = (0..frames.len())
        .map(|c| {
            detections
                .iter()
                .filter(|d| d.camera == c)
                .map(|d| d.bbox)
                .collect()
        })
        .collect();
    let deficits: Vec<Vec<crate::deficit::PixelBox>> = camera_deficits(frames, rco)
        .into_iter()
        .map(|(boxes, _)| boxes)
        .collect();
    let views: Vec<crate::video::mosaic::View<'_>> = frames
        .iter()
        .enumerate()
        .map(|(i, (_, f, ..))| crate::video::mosaic::View {
            width: f.width,
            height: f.height,
            rgb: &f.rgb,
            detections: &dets[i],
            deficits: &deficits[i],
        })
        .collect();
    crate::video::mosaic::compose(
        &views,
        &crate::video::mosaic::Status {
            speed_mps: ego.speed_mps,
            throttle: action.throttle,
            brake: action.brake,
            steer: action.steer,
            overriding: rco.is_some_and(Rco::overriding),
        },
    )
}

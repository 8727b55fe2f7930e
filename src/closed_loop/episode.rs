//! One episode of the closed loop, set up and run. Per physics step (200 Hz) the route's world
//! advances; at the perception rate (10 Hz) the three cameras are rendered, the deficit painted
//! into the RGB and perception run on the frames, and LLM-RCO looks at them; at the control
//! rate (20 Hz) the agent acts, LLM-RCO overrides it while a deficit is seen, and the
//! infraction monitor checks the state; contacts are checked every step. Observers (the
//! [`EpisodeSink`]s) are told of each frame, tick, hand-over, exchange, infraction and scenario
//! event as it happens.

use std::sync::Arc;
use std::time::Instant;

use super::decision_printer::DecisionPrinter;
use super::record_sink::RecordSink;
use super::result::{Finished, LoopTiming};
use super::sink::{EpisodeSink, FrameEvent, SharedSink, TickEvent};
use super::video_sink::{VideoReport, VideoSink};
use super::{CameraRig, RunConfig, RunError};
use crate::agent::python::plan::global_plan;
use crate::agent::python::sensors::RigCamera;
use crate::agent::python::{PythonAgent, PythonAgentSpec};
use crate::agent::{self, Agent, AgentKind, MapPriors, Navigation, Observation};
use crate::deficit::{DeficitPainter, PixelBox};
use crate::metrics::monitor::{EndReason, InfractionMonitor};
use crate::perception::{CameraView, Detection, Perception, StopLineFinder};
use crate::rco::Rco;
use crate::render::{ParallelRenderer, Passes, Pinhole, image_files};
use crate::route::Route;
use crate::stage::town_world::TownWorld;
use crate::vehicle::{Action, CAMERA_LABELS};

/// The observers of an episode.
#[derive(Debug, Default)]
struct Sinks {
    video: Option<VideoSink>,
    record: Option<RecordSink>,
    decisions: Option<DecisionPrinter>,
    observer: Option<SharedSink>,
}

impl Sinks {
    /// Every sink there is, in the order they are told.
    fn each(&mut self) -> impl Iterator<Item = &mut dyn EpisodeSink> {
        let video = self.video.as_mut().map(|s| s as &mut dyn EpisodeSink);
        let record = self.record.as_mut().map(|s| s as &mut dyn EpisodeSink);
        let decisions = self.decisions.as_mut().map(|s| s as &mut dyn EpisodeSink);
        let observer = self.observer.as_mut().map(|s| s as &mut dyn EpisodeSink);
        video
            .into_iter()
            .chain(record)
            .chain(decisions)
            .chain(observer)
    }

    fn wants_exchanges(&mut self) -> bool {
        self.each().any(|s| s.wants_exchanges())
    }
}

/// How long the ego has stood still.
#[derive(Debug, Default)]
struct Standstill {
    since_s: Option<f64>,
    longest_s: f64,
}

impl Standstill {
    fn update(&mut self, t: f64, speed_mps: f64) {
        if speed_mps.abs() < 0.1 {
            let since = *self.since_s.get_or_insert(t);
            self.longest_s = self.longest_s.max(t - since);
        } else {
            self.since_s = None;
        }
    }
}

/// An episode: the world, the cameras, perception, the agent, LLM-RCO, the monitor and the
/// observers.
pub(super) struct Episode {
    route_id: String,
    world: TownWorld,
    renderer: Option<ParallelRenderer>,
    painter: DeficitPainter,
    perception: Perception,
    agent: Box<dyn Agent>,
    agent_label: String,
    rco: Option<Rco>,
    monitor: InfractionMonitor,
    sinks: Sinks,
    expert: bool,
    map_priors: MapPriors,
    stop_lines: StopLineFinder,
    clean_frames: bool,
    /// Which cameras are rendered.
    cameras: CameraRig,
    dt_s: f64,
    per_control: u64,
    per_frame: u64,
    views: Vec<CameraView>,
    detections: Vec<Detection>,
    stop_line_m: Option<f64>,
    action: Action,
    frames: u64,
    timing: LoopTiming,
    standstill: Standstill,
}

impl std::fmt::Debug for Episode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Episode")
            .field("route_id", &self.route_id)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl Episode {
    /// Sets up the episode `config` describes.
    ///
    /// # Errors
    /// [`RunError`] when something cannot start.
    pub(super) fn new(
        config: &RunConfig,
        driver: Option<(Box<dyn Agent>, String)>,
    ) -> Result<Self, RunError> {
        // The reasoner first: a missing API key should not wait for the world to build.
        let reasoner = match config.rco.as_ref() {
            Some(c) => Some(c.build_reasoner().map_err(RunError::Reasoner)?),
            None => None,
        };
        let agent_label = driver
            .as_ref()
            .map_or_else(|| config.agent_label(), |(_, label)| label.clone());
        let (route, town) = Route::load(&config.route)?;
        let route_id = route.spec.id.clone();
        let world = TownWorld::new(route, Arc::new(town), config.density, config.seed)?;
        let expert =
            driver.is_none() && config.python_agent.is_none() && config.agent == AgentKind::Expert;
        let renderer = if !expert || config.out_dir.is_some() {
            Some(ParallelRenderer::new(
                world.sim.model(),
                config.render,
                config.render_lanes(),
            )?)
        } else {
            None
        };
        let painter = DeficitPainter::new(config.deficit);
        let mut sinks = Sinks::default();
        if config.record.enabled() {
            let name = format!(
                "{route_id} {} {} seed {}",
                agent_label,
                config.deficit.class.label(),
                config.seed
            );
            sinks.record = Some(RecordSink::new(&config.record, &name, &world)?);
        }
        if let Some(path) = &config.video {
            sinks.video = Some(VideoSink::new(path, config.perception_hz)?);
        }
        if config.trace_decisions {
            sinks.decisions = Some(DecisionPrinter);
        }
        sinks.observer.clone_from(&config.observer);
        let perception = Perception::new(config.noise);
        let mut agent: Box<dyn Agent> = match (driver, &config.python_agent) {
            (Some((a, _)), _) => a,
            (None, Some(spec)) => Box::new(start_python_agent(spec, &world, config.render)?),
            (None, None) => agent::build(config.agent, world.sim.sedan()),
        };
        agent.set_global_plan(&global_plan(&world.route.plan));
        let mut rco = match (config.rco.as_ref(), reasoner) {
            (Some(c), Some(r)) => Some(Rco::new(
                c.config.clone(),
                r,
                world.route.spec.weather,
                world.route.spec.daylight,
            )),
            _ => None,
        };
        if let Some(rco) = rco.as_mut() {
            rco.keep_exchanges(sinks.wants_exchanges());
        }
        let monitor = InfractionMonitor::new(&world, config.route_timeout);
        let dt_s = world.sim.timestep_s();
        Ok(Self {
            route_id,
            renderer,
            painter,
            perception,
            agent,
            agent_label,
            rco,
            monitor,
            sinks,
            expert,
            // The expert is privileged: it knows the map's control.
            map_priors: if expert {
                MapPriors::JunctionControl
            } else {
                config.map_priors
            },
            stop_lines: StopLineFinder::default(),
            clean_frames: config.record.enabled() && config.record.clean_frames,
            cameras: config.cameras,
            dt_s,
            per_control: (1.0 / config.control_hz / dt_s).round().max(1.0) as u64,
            per_frame: (1.0 / config.perception_hz / dt_s).round().max(1.0) as u64,
            views: Vec::with_capacity(3),
            detections: Vec::new(),
            stop_line_m: None,
            action: Action::FULL_BRAKE,
            frames: 0,
            timing: LoopTiming::default(),
            standstill: Standstill::default(),
            world,
        })
    }

    /// Runs until the route ends, a limit is reached or the physics fails; `progress` is told
    /// (time, route distance, speed) every 10 s of game time.
    pub(super) fn run(
        &mut self,
        config: &RunConfig,
        wall: Instant,
        mut progress: impl FnMut(f64, f64, f64),
    ) -> EndReason {
        let mut next_report = 0.0;
        loop {
            let step = self.world.sim.steps();
            let t_cameras = Instant::now();
            if !self.expert && step.is_multiple_of(self.per_frame) && self.renderer.is_some() {
                self.perceive(step);
            }
            self.timing.cameras_s += t_cameras.elapsed().as_secs_f64();
            let t_agent = Instant::now();
            if step.is_multiple_of(self.per_control) {
                self.decide(step);
                if self.agent.failure().is_some() {
                    return EndReason::AgentCrashed;
                }
            }
            self.timing.agent_s += t_agent.elapsed().as_secs_f64();
            if let Some(end) = self.step_world() {
                return end;
            }
            if !self.world.sim.steps().is_multiple_of(self.per_control) {
                continue;
            }
            if let Some(end) = self.check_limits(config, wall) {
                return end;
            }
            if self.world.sim.time_s() >= next_report {
                progress(
                    self.world.sim.time_s(),
                    self.world.route_progress_m(),
                    self.world.sim.ego_state().speed_mps,
                );
                next_report += 10.0;
            }
        }
    }

    /// One perception frame: the cameras rendered, the deficit painted, perception, LLM-RCO's
    /// look at the frames, and the frame sinks.
    fn perceive(&mut self, step: u64) {
        let Some(r) = self.renderer.as_mut() else {
            return;
        };
        self.detections.clear();
        self.views.clear();
        let world = &mut self.world;
        let ego = world.sim.ego_state();
        let cams = world.sim.ego().cameras;
        let config = r.config();
        // The route ahead (road geometry the navigation gives), for the stop-line cue.
        let path_ahead = Navigation::new(
            &world.route.plan,
            &world.town.network,
            world.route_progress_m(),
            MapPriors::None,
        )
        .path_ahead_car(&ego, 5.0, 7);
        self.stop_line_m = None;
        let rendered: Vec<(usize, usize)> = cams
            .iter()
            .enumerate()
            .filter(|&(ci, _)| self.cameras.renders(ci))
            .map(|(ci, &cam)| (ci, cam))
            .collect();
        let ids: Vec<usize> = rendered.iter().map(|&(_, cam)| cam).collect();
        let t_draw = Instant::now();
        let frames = r.render(world.sim.data_mut(), &ids, Passes::PERCEPTION);
        self.timing.camera_draw_s += t_draw.elapsed().as_secs_f64();
        self.timing.triangles.add(&r.last_triangles());
        self.timing.camera_draws += ids.len() as u64;
        for (&(ci, cam), frame) in rendered.iter().zip(frames) {
            let world_from_camera =
                Pinhole::world_from_camera(world.sim.data(), cam, config.width, config.height);
            let mut frame = match frame {
                Ok(f) => f,
                Err(e) => {
                    // This frame goes on without the camera; the agent sees what was drawn.
                    log::warn!("camera {ci} not drawn at {:.2} s: {e}", world.sim.time_s());
                    continue;
                }
            };
            let clean_rgb = self.clean_frames.then(|| frame.rgb.clone());
            let car_from_camera =
                world_from_camera.relative_to_car([ego.x_m, ego.y_m], ego.yaw_rad);
            let painted = self.painter.paint(&mut frame, r.objects(), ci, self.frames);
            if ci == 1 {
                self.stop_line_m =
                    self.stop_lines
                        .find(&frame, &painted.mask, &car_from_camera, &path_ahead);
            }
            self.detections.extend(self.perception.detect(
                &frame,
                &painted.mask,
                r.objects(),
                &world_from_camera,
                &ego,
                ci,
                self.frames,
            ));
            self.views.push(CameraView {
                camera: ci,
                world_from_camera,
                car_from_camera,
                frame,
                painted_regions: painted.regions,
                clean_rgb,
            });
        }
        let t = self.world.sim.time_s();
        if let Some(rco) = self.rco.as_mut() {
            let t_rco = Instant::now();
            let handover = rco.observe(t, &ego, &self.views, &self.detections, self.stop_line_m);
            self.timing.rco_frames_s += t_rco.elapsed().as_secs_f64();
            if let Some(h) = handover {
                self.sinks.each().for_each(|s| s.handover(t, step, &h));
            }
        }
        let t_sinks = Instant::now();
        let (deficits, deficit_label) = shown_deficits(&self.views, self.rco.as_ref());
        let event = FrameEvent {
            time_s: t,
            step,
            frame: self.frames,
            views: &self.views,
            detections: &self.detections,
            deficits: &deficits,
            deficit_label,
            objects: r.objects(),
            world: &self.world,
            ego: self.world.sim.ego_state(),
            action: self.action,
            overriding: self.rco.as_ref().is_some_and(Rco::overriding),
        };
        self.sinks.each().for_each(|s| s.frame(&event));
        self.timing.record_s += t_sinks.elapsed().as_secs_f64();
        self.frames += 1;
    }

    /// One control tick: the agent acts, LLM-RCO overrides it while a deficit is seen, and
    /// the tick sinks.
    fn decide(&mut self, step: u64) {
        let world = &self.world;
        let nav = Navigation::new(
            &world.route.plan,
            &world.town.network,
            world.route_progress_m(),
            self.map_priors,
        );
        let privileged = self.expert.then(|| world.world_state());
        let obs = Observation {
            time_s: world.sim.time_s(),
            dt_s: self.per_control as f64 * self.dt_s,
            ego: world.sim.ego_state(),
            detections: &self.detections,
            perception_frame: self.frames,
            views: &self.views,
            stop_line_m: self.stop_line_m,
            navigation: &nav,
            privileged: privileged.as_ref(),
        };
        let mut action = self.agent.act(&obs);
        if let Some(rco) = self.rco.as_mut() {
            let t_rco = Instant::now();
            action = rco.act(&obs, action);
            self.timing.rco_act_s += t_rco.elapsed().as_secs_f64();
        }
        self.action = action;
        let t_sinks = Instant::now();
        if let Some(rco) = self.rco.as_mut() {
            for e in rco.take_exchanges() {
                self.sinks.each().for_each(|s| s.exchange(&e));
            }
        }
        let overriding = self.rco.as_ref().is_some_and(Rco::overriding);
        let reason = match self.rco.as_ref() {
            Some(r) if r.overriding() => r.last_reason(),
            _ => self.agent.last_reason(),
        };
        let event = TickEvent {
            step,
            observation: &obs,
            action,
            completion_pct: 100.0 * nav.progress_m / world.route.plan.length_m().max(1e-9),
            overriding,
            rco: self.rco.as_ref().and_then(Rco::this_tick),
            reason,
        };
        self.sinks.each().for_each(|s| s.tick(&event));
        self.timing.record_s += t_sinks.elapsed().as_secs_f64();
        self.standstill.update(obs.time_s, obs.ego.speed_mps);
    }

    /// One physics step and the monitor after it; the end of the episode, if it came.
    fn step_world(&mut self) -> Option<EndReason> {
        let t_world = Instant::now();
        let Ok(events) = self.world.step(self.action) else {
            return Some(EndReason::SimulationError);
        };
        self.timing.world_s += t_world.elapsed().as_secs_f64();
        self.timing.steps += 1;
        let t_monitor = Instant::now();
        self.monitor.check_contacts(&self.world);
        let checks = self.world.sim.steps().is_multiple_of(self.per_control);
        let ended = if checks {
            self.monitor.update(&self.world)
        } else {
            None
        };
        self.timing.monitor_s += t_monitor.elapsed().as_secs_f64();
        let t_sinks = Instant::now();
        let (t, step) = (self.world.sim.time_s(), self.world.sim.steps());
        for e in &events {
            self.sinks.each().for_each(|s| s.scenario(t, step, e));
        }
        for i in self.monitor.new_infractions() {
            self.sinks.each().for_each(|s| s.infraction(t, step, i));
        }
        self.timing.record_s += t_sinks.elapsed().as_secs_f64();
        ended
    }

    /// A stop asked for from outside, the game-time and the wall-clock limits.
    fn check_limits(&self, config: &RunConfig, wall: Instant) -> Option<EndReason> {
        if config.interrupted() {
            return Some(EndReason::Interrupted);
        }
        if config
            .max_game_s
            .is_some_and(|l| self.world.sim.time_s() >= l)
        {
            return Some(EndReason::Timeout);
        }
        if config
            .wall_limit_s
            .is_some_and(|l| wall.elapsed().as_secs_f64() > l)
        {
            return Some(EndReason::SystemTimeout);
        }
        None
    }

    /// The final camera images (deficit painted) into `dir`.
    ///
    /// # Errors
    /// [`RunError`] when the directory or a file cannot be written.
    pub(super) fn write_images(&mut self, dir: &std::path::Path) -> Result<Vec<String>, RunError> {
        let Some(r) = self.renderer.as_mut() else {
            return Ok(Vec::new());
        };
        crate::files::check_output_dir(dir).map_err(|error| RunError::OutputPath {
            flag: "--out",
            path: dir.to_owned(),
            error,
        })?;
        let mut images = Vec::new();
        let cams = self.world.sim.ego().cameras;
        let frames = r.render(self.world.sim.data_mut(), &cams, Passes::ALL);
        for (ci, (label, frame)) in CAMERA_LABELS.iter().zip(frames).enumerate() {
            let mut frame = frame?;
            self.painter.paint(&mut frame, r.objects(), ci, self.frames);
            let path = dir.join(format!("{label}_rgb.png"));
            image_files::write_rgb(&path, &frame)?;
            images.push(path.display().to_string());
        }
        Ok(images)
    }

    /// Finishes the observers and hands over what the scoring needs.
    pub(super) fn finish(mut self) -> Finished {
        self.sinks.record = None;
        let video: Option<VideoReport> = self.sinks.video.take().and_then(VideoSink::finish);
        Finished {
            route_id: self.route_id,
            world: self.world,
            monitor: self.monitor,
            rco: self.rco,
            agent_label: self.agent_label,
            agent_reason: self.agent.last_reason().to_owned(),
            agent_error: self.agent.failure().map(str::to_owned),
            frames: self.frames,
            timing: self.timing,
            longest_standstill_s: self.standstill.longest_s,
            video,
        }
    }
}

/// The deficit regions to show per camera, with their label: LLM-RCO's, found in the pixels,
/// when it runs (`deficit`), else the painter's (`painted`).
fn shown_deficits(views: &[CameraView], rco: Option<&Rco>) -> (Vec<Vec<PixelBox>>, &'static str) {
    match rco.and_then(Rco::latest_frame) {
        Some(view) => (
            views
                .iter()
                .map(|v| view.regions_of(v.camera).map(|r| r.bbox).collect())
                .collect(),
            "deficit",
        ),
        None => (
            views.iter().map(|v| v.painted_regions.clone()).collect(),
            "painted",
        ),
    }
}

/// Starts a user's Python agent on this world's rig and route: the rig read from the model
/// (each camera's yaw and field of view in the car frame).
fn start_python_agent(
    spec: &PythonAgentSpec,
    world: &TownWorld,
    render: crate::render::RenderConfig,
) -> Result<PythonAgent, RunError> {
    let ego = world.sim.ego_state();
    let rig: Vec<RigCamera> = world
        .sim
        .ego()
        .cameras
        .iter()
        .enumerate()
        .map(|(i, &cam)| {
            let car =
                Pinhole::world_from_camera(world.sim.data(), cam, render.width, render.height)
                    .relative_to_car([ego.x_m, ego.y_m], ego.yaw_rad);
            RigCamera::of(i, &car)
        })
        .collect();
    PythonAgent::start(spec, &rig).map_err(RunError::PythonAgent)
}

//! The expert's drive of one episode, with the cameras rendered while it drives: the route's
//! world with the episode's weather, daylight, density and traffic seed, the privileged
//! expert acting at 20 Hz, and once a second the three cameras (RGB, depth, segmentation)
//! kept with the privileged state, the expert's brake reason, the navigation brief and the
//! odometry of that moment in a buffer of the last five frames. The closed loop renders only
//! for the perception-driven agents; this loop is the dataset's own.

use std::collections::VecDeque;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::super::DatasetError;
use crate::agent::expert::{BrakeReason, Expert};
use crate::agent::{Agent, MapPriors, Navigation, Observation};
use crate::kinds::atmosphere::{Daylight, Weather};
use crate::rco::action_mapping::SteeringPid;
use crate::rco::scene::NavigationBrief;
use crate::render::{CameraFrame, CameraRenderer, ObjectTable, Passes, Pinhole, RenderConfig};
use crate::route::Route;
use crate::stage::town_world::{TownWorld, WorldState};
use crate::traffic::Density;
use crate::vehicle::{Action, EgoState};

/// What one episode drives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodePlan {
    /// Episode index.
    pub episode: u64,
    /// Route id or file.
    pub route: String,
    /// Weather (overrides the route's).
    pub weather: Weather,
    /// Daylight (overrides the route's).
    pub daylight: Daylight,
    /// Traffic density.
    pub density: Density,
    /// Traffic seed.
    pub seed: u64,
}

/// One camera of a kept frame.
#[derive(Debug, Clone)]
pub struct CamFrame {
    /// The rendered images (clean).
    pub frame: CameraFrame,
    /// The camera in the world.
    pub world_from_camera: Pinhole,
    /// The camera in the car frame.
    pub car_from_camera: Pinhole,
}

/// One kept frame (one a second).
#[derive(Debug, Clone)]
pub struct Frame {
    /// Frame number in the episode.
    pub index: u64,
    /// Game time (s).
    pub time_s: f64,
    /// Odometry.
    pub ego: EgoState,
    /// How long the car has stood still (s).
    pub standstill_s: f64,
    /// Privileged state (labels only).
    pub world: WorldState,
    /// Why the expert holds its speed down (labels only).
    pub reason: Option<BrakeReason>,
    /// Navigation as LLM-RCO would be told of it (no map priors).
    pub nav: NavigationBrief,
    /// The route ahead in the car frame, for the stop-line cue.
    pub path_ahead: Vec<[f64; 2]>,
    /// Left, front, right.
    pub cams: Vec<CamFrame>,
}

/// Frames a clip spans.
pub const CLIP_FRAMES: usize = 5;

fn episode_err(plan: &EpisodePlan, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::Config(format!("episode {} ({}): {e}", plan.episode, plan.route))
}

/// Drives `plan` for at most `max_s` of game time, calling `on_frame` with the buffer of the
/// last five frames (oldest first) and the renderer's object table after each new frame.
/// Returns the game time driven.
///
/// # Errors
/// The world or the renderer could not start; `on_frame` failed.
pub fn drive(
    plan: &EpisodePlan,
    render: RenderConfig,
    max_s: f64,
    mut on_frame: impl FnMut(&VecDeque<Frame>, &ObjectTable) -> Result<(), DatasetError>,
) -> Result<f64, DatasetError> {
    let (mut route, town) = Route::load(&plan.route)?;
    route.spec.weather = plan.weather;
    route.spec.daylight = plan.daylight;
    let mut world = TownWorld::new(route, Arc::new(town), Some(plan.density), plan.seed)
        .map_err(|e| episode_err(plan, e))?;
    let mut renderer =
        CameraRenderer::new(world.sim.model(), render).map_err(|e| episode_err(plan, e))?;
    let mut expert = Expert::new(world.sim.sedan());
    let pid = SteeringPid::default();
    let dt = world.sim.timestep_s();
    let per_control = (0.05 / dt).round().max(1.0) as u64;
    let per_frame = (1.0 / dt).round().max(1.0) as u64;
    let length = world.route.plan.length_m();
    let mut buffer: VecDeque<Frame> = VecDeque::with_capacity(CLIP_FRAMES + 1);
    let mut action = Action::FULL_BRAKE;
    let mut standstill_since: Option<f64> = None;
    let mut frames = 0u64;
    loop {
        let step = world.sim.steps();
        let t = world.sim.time_s();
        if t >= max_s || world.route_progress_m() >= length - 2.0 {
            return Ok(t);
        }
        let ego = world.sim.ego_state();
        if ego.speed_mps.abs() < 0.1 {
            let since = *standstill_since.get_or_insert(t);
            if t - since > 90.0 {
                return Ok(t);
            }
        } else {
            standstill_since = None;
        }
        if step.is_multiple_of(per_control) {
            let nav = Navigation::new(
                &world.route.plan,
                &world.town.network,
                world.route_progress_m(),
                MapPriors::JunctionControl,
            );
            let privileged = world.world_state();
            let obs = Observation {
                time_s: t,
                dt_s: per_control as f64 * dt,
                ego,
                detections: &[],
                perception_frame: 0,
                views: &[],
                stop_line_m: None,
                navigation: &nav,
                privileged: Some(&privileged),
            };
            action = expert.act(&obs);
        }
        if step.is_multiple_of(per_frame) {
            let seen = Navigation::new(
                &world.route.plan,
                &world.town.network,
                world.route_progress_m(),
                MapPriors::None,
            );
            let mut cams = Vec::with_capacity(3);
            let cam_ids = world.sim.ego().cameras;
            for cam in cam_ids {
                let world_from_camera =
                    Pinhole::world_from_camera(world.sim.data(), cam, render.width, render.height);
                let frame = renderer
                    .render(world.sim.data_mut(), cam, Passes::PERCEPTION)
                    .map_err(|e| episode_err(plan, e))?;
                cams.push(CamFrame {
                    car_from_camera: world_from_camera
                        .relative_to_car([ego.x_m, ego.y_m], ego.yaw_rad),
                    world_from_camera,
                    frame,
                });
            }
            buffer.push_back(Frame {
                index: frames,
                time_s: t,
                ego,
                standstill_s: standstill_since.map_or(0.0, |s| t - s),
                world: world.world_state(),
                reason: expert.brake_reason().cloned(),
                nav: NavigationBrief::new(&seen, &ego, pid.target_point(&seen, &ego)),
                path_ahead: seen.path_ahead_car(&ego, 5.0, 7),
                cams,
            });
            frames += 1;
            while buffer.len() > CLIP_FRAMES {
                buffer.pop_front();
            }
            on_frame(&buffer, renderer.objects())?;
        }
        if world.step(action).is_err() {
            return Ok(world.sim.time_s());
        }
    }
}

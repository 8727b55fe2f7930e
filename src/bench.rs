//! `rco bench-sim`: physics steps per second, camera frames per second per preset and
//! resolution, and the ratios to real time, all measured side by side in one run on the
//! test track. Benchmarks, not tests: the numbers depend on the machine.

use std::time::Instant;

use serde::Serialize;

use crate::control::PathFollower;
use crate::render::{CameraRenderer, Passes, RenderConfig, RenderPreset};
use crate::sim::Simulation;
use crate::stage::test_track;
use crate::vehicle::Action;

/// One rendering measurement.
#[derive(Debug, Clone, Serialize)]
pub struct RenderBench {
    /// Preset.
    pub preset: RenderPreset,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Three-camera RGB + segmentation frame sets per second.
    pub three_camera_frames_per_s: f64,
    /// At a 10 Hz perception rate: simulated seconds per wall second, rendering only.
    pub real_time_ratio_at_10hz: f64,
}

/// The whole benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Physics steps per second.
    pub physics_steps_per_s: f64,
    /// Physics time step (s).
    pub timestep_s: f64,
    /// Simulated seconds per wall second, physics only.
    pub physics_real_time_ratio: f64,
    /// Rendering, per preset and resolution.
    pub render: Vec<RenderBench>,
    /// The EGL device rendering ran on.
    pub render_device: String,
}

/// Runs the benchmark: `physics_secs` of simulated driving, `frames` frame sets per case.
///
/// # Errors
/// Any load, physics or rendering error, as text.
pub fn run(
    physics_secs: f64,
    frames: u32,
    resolutions: &[(u32, u32)],
) -> anyhow::Result<BenchReport> {
    let track = test_track::build(test_track::DRY_MU);
    let mut sim = Simulation::new(track.source.load()?, track.road_mu)?;
    let start = track.lane.point_at(0.0);
    sim.place_ego(start[0], start[1], 0.0);
    // Lane following at 50 km/h, the controller at 20 Hz: the physics of a real episode.
    let mut follower = PathFollower::for_sedan(sim.sedan());
    let steps_per_control = (0.05 / sim.timestep_s()).round().max(1.0) as u64;
    let steps = (physics_secs / sim.timestep_s()).round() as u64;
    let mut action = Action::default();
    let t0 = Instant::now();
    for i in 0..steps {
        if i % steps_per_control == 0 {
            action = follower.action(&track.lane, &sim.ego_state(), 50.0 / 3.6, 0.05);
        }
        sim.step(action)?;
    }
    let physics_wall = t0.elapsed().as_secs_f64().max(1e-9);
    let physics_steps_per_s = steps as f64 / physics_wall;

    let mut render = Vec::new();
    let mut device = String::new();
    for preset in [RenderPreset::Fast, RenderPreset::Quality] {
        for &(width, height) in resolutions {
            let mut renderer = CameraRenderer::new(
                sim.model(),
                RenderConfig {
                    width,
                    height,
                    preset,
                    lod: None,
                    renderer: Default::default(),
                },
            )?;
            device = renderer.device().to_owned();
            let cams = sim.ego().cameras;
            // Warm up once (shader compilation, texture upload).
            for cam in cams {
                renderer.render(sim.data_mut(), cam, Passes::RGB)?;
            }
            let t0 = Instant::now();
            for _ in 0..frames {
                sim.step(action)?;
                action = follower.action(&track.lane, &sim.ego_state(), 50.0 / 3.6, 0.05);
                for cam in cams {
                    renderer.render(
                        sim.data_mut(),
                        cam,
                        Passes {
                            rgb: true,
                            depth: false,
                            segmentation: true,
                        },
                    )?;
                }
            }
            let fps = frames as f64 / t0.elapsed().as_secs_f64().max(1e-9);
            render.push(RenderBench {
                preset,
                width,
                height,
                three_camera_frames_per_s: fps,
                real_time_ratio_at_10hz: fps / 10.0,
            });
        }
    }
    Ok(BenchReport {
        physics_steps_per_s,
        timestep_s: sim.timestep_s(),
        physics_real_time_ratio: physics_steps_per_s * sim.timestep_s(),
        render,
        render_device: device,
    })
}

//! The closed loop: a route's world, the three cameras rendered at the perception rate with the
//! deficit painted in, perception from those frames, an agent acting at the control rate with
//! LLM-RCO overriding it while a deficit is seen, the infraction monitor, and the leaderboard
//! scores at the end. `rco run` is this.
//!
//! | file | owns |
//! |---|---|
//! | `episode` | one episode set up and run: perceive, decide, step the world, check |
//! | `rco_setup` | LLM-RCO's setup: the core's settings, the reasoner, its endpoints; the `--rco-config` file |
//! | `sink` | what observers are told as it happens, and the no-op observer |
//! | `record_sink` | the recording observer (Rerun) |
//! | `video_sink` | the video observer (the three views with overlays, MP4) |
//! | `decision_printer` | the decision printer (stderr) |
//! | `result` | the result, the scoring tail, LLM-RCO's report, timing, the bench report |

mod decision_printer;
mod episode;
mod rco_setup;
mod record_sink;
pub mod remote_agent;
mod result;
mod sink;
mod video_sink;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::agent::{AgentKind, MapPriors};
use crate::deficit::DeficitConfig;
use crate::metrics::monitor::RouteTimeout;
use crate::perception::PerceptionNoise;
use crate::render::RenderConfig;
use crate::traffic::Density;

pub use decision_printer::DecisionPrinter;
pub use rco_setup::{RcoSetup, RcoSetupError, ReasonerKind};
pub use record_sink::{RecordSink, exchange_text};
pub use result::{InfractionLine, LoopTiming, RcoReport, RunResult, bench_report};
pub use sink::{EpisodeSink, FrameEvent, NoSink, SharedSink, TickEvent};
pub use video_sink::{VideoReport, VideoSink};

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
    World(#[from] crate::stage::town_world::WorldError),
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
    /// A user's Python agent did not start or failed its set-up.
    #[error(transparent)]
    PythonAgent(#[from] crate::agent::python::PythonAgentError),
    /// An output path will not take its file (checked before the episode starts).
    #[error("{flag} {}: {error}", path.display())]
    OutputPath {
        /// The setting that names the path (`--out`, `--record`, `--video`).
        flag: &'static str,
        /// The path given.
        path: PathBuf,
        /// Why.
        error: crate::files::FileError,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Route id or file.
    pub route: String,
    /// Agent.
    pub agent: AgentKind,
    /// A user's Python agent (the leaderboard's agent API) driving instead of `agent`.
    pub python_agent: Option<crate::agent::python::PythonAgentSpec>,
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
    pub rco: Option<RcoSetup>,
    /// Rerun recording.
    pub record: crate::record::RecordConfig,
    /// Write an MP4 of the three-view mosaic here.
    pub video: Option<PathBuf>,
    /// Print every decision to stderr (a debugging aid).
    pub trace_decisions: bool,
    /// What the map may tell the base agents and LLM-RCO about junctions (the paper's setting:
    /// nothing beyond their geometry).
    pub map_priors: MapPriors,
    /// Whether game time ends the route: `none` (the paper's unlimited setting) or the
    /// leaderboard's timeout.
    pub route_timeout: RouteTimeout,
    /// Set from outside (the command line's SIGINT/SIGTERM handler) to stop the episode after
    /// the current control tick; it is then scored as interrupted.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// An observer from outside, told of everything the built-in sinks are (the Gym server's
    /// running score).
    pub observer: Option<SharedSink>,
    /// Which cameras are rendered (all three but for cost measurements).
    pub cameras: CameraRig,
    /// How many cameras are drawn at once, each by a GL context on a thread of its own; 0
    /// (the default) draws every rendered camera at once, 1 one after another. The images
    /// are the same either way ([`crate::render::parallel`]).
    pub render_threads: usize,
}

impl RunConfig {
    /// How many cameras are drawn at once: `render_threads`, or every rendered camera for 0;
    /// never more than the cameras rendered (a GL context more would draw nothing).
    pub fn render_lanes(&self) -> usize {
        let cameras = self.cameras.count();
        match self.render_threads {
            0 => cameras,
            n => n.min(cameras),
        }
    }

    /// The agent's name.
    pub fn agent_label(&self) -> String {
        if let Some(p) = &self.python_agent {
            return p.label();
        }
        self.agent.key().to_owned()
    }

    /// Checks every output path before anything is built: `--out` takes files (it is made if
    /// missing), the recording's and the video's directories take a new file.
    ///
    /// # Errors
    /// [`RunError::OutputPath`] naming the setting and the path.
    pub fn check_outputs(&self) -> Result<(), RunError> {
        let bad = |flag, path: &std::path::Path| {
            let path = path.to_owned();
            move |error| RunError::OutputPath { flag, path, error }
        };
        if let Some(dir) = &self.out_dir {
            crate::files::check_output_dir(dir).map_err(bad("--out", dir))?;
        }
        if let Some(path) = &self.record.path {
            crate::files::check_output_file(path).map_err(bad("--record", path))?;
        }
        if let Some(path) = &self.video {
            // The video writer makes its directory, as it always has.
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                crate::files::check_output_dir(dir).map_err(bad("--video", path))?;
            }
            crate::files::check_output_file(path).map_err(bad("--video", path))?;
        }
        Ok(())
    }

    /// Whether the episode was asked to stop.
    pub fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// Which of the car's cameras an episode renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraRig {
    /// Left, front and right: what the agents and LLM-RCO are built for.
    #[default]
    All,
    /// The front camera alone: for measuring what the cameras cost (`rco bench-loop
    /// --cameras 1`); the agents see nothing to the sides.
    FrontOnly,
}

impl CameraRig {
    /// Whether camera `index` (of [`crate::vehicle::CAMERA_NAMES`]) is rendered.
    pub fn renders(self, index: usize) -> bool {
        match self {
            Self::All => true,
            Self::FrontOnly => crate::vehicle::CAMERA_NAMES.get(index) == Some(&"ego_cam_front"),
        }
    }

    /// How many cameras are rendered.
    pub fn count(self) -> usize {
        (0..crate::vehicle::CAMERA_NAMES.len())
            .filter(|&i| self.renders(i))
            .count()
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            route: DEFAULT_ROUTE.into(),
            agent: AgentKind::Aggressive,
            python_agent: None,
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
            trace_decisions: false,
            map_priors: MapPriors::None,
            route_timeout: RouteTimeout::None,
            interrupt: None,
            observer: None,
            cameras: CameraRig::All,
            render_threads: 0,
        }
    }
}

/// Runs one episode; `progress` is told (time, route distance, speed) every 10 s of game time.
///
/// # Errors
/// [`RunError`] when the episode cannot start (a bad output path is found before anything is
/// built); faults during it end the route with a status.
pub fn run(config: &RunConfig, progress: impl FnMut(f64, f64, f64)) -> Result<RunResult, RunError> {
    run_episode(config, None, progress)
}

/// Runs one episode with `agent` driving (named `label` in the result) instead of the one
/// `config` names: the Gym server's remote agent.
///
/// # Errors
/// As [`run`].
pub fn run_with_agent(
    config: &RunConfig,
    agent: Box<dyn crate::agent::Agent>,
    label: &str,
    progress: impl FnMut(f64, f64, f64),
) -> Result<RunResult, RunError> {
    run_episode(config, Some((agent, label.to_owned())), progress)
}

fn run_episode(
    config: &RunConfig,
    driver: Option<(Box<dyn crate::agent::Agent>, String)>,
    progress: impl FnMut(f64, f64, f64),
) -> Result<RunResult, RunError> {
    config.check_outputs()?;
    let wall = Instant::now();
    let mut episode = episode::Episode::new(config, driver)?;
    let end = episode.run(config, wall, progress);
    let images = match &config.out_dir {
        Some(dir) => episode.write_images(dir)?,
        None => Vec::new(),
    };
    Ok(result::score(episode.finish(), config, end, images, wall))
}

#[cfg(test)]
mod tests {
    use super::{CameraRig, RunConfig};

    #[test]
    fn cameras_drawn_at_once_are_at_most_those_rendered() {
        let lanes = |render_threads, cameras| {
            RunConfig {
                render_threads,
                cameras,
                ..RunConfig::default()
            }
            .render_lanes()
        };
        assert_eq!(lanes(0, CameraRig::All), 3);
        assert_eq!(lanes(0, CameraRig::FrontOnly), 1);
        assert_eq!(lanes(1, CameraRig::All), 1);
        assert_eq!(lanes(2, CameraRig::All), 2);
        assert_eq!(lanes(8, CameraRig::All), 3);
        assert_eq!(lanes(8, CameraRig::FrontOnly), 1);
    }

    #[test]
    fn the_front_rig_renders_the_front_camera_alone() {
        assert_eq!(CameraRig::All.count(), 3);
        assert_eq!(CameraRig::FrontOnly.count(), 1);
        let front: Vec<usize> = (0..3)
            .filter(|&i| CameraRig::FrontOnly.renders(i))
            .collect();
        assert_eq!(front, vec![1], "left, front, right");
    }
}

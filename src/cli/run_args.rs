//! `rco run`'s flags: the episode they describe ([`RunArgs::config`]). `rco gym-serve` and the
//! Python extension take the same flags.

use std::path::PathBuf;

use anyhow::Context as _;

use super::{RcoArgs, RenderArgs, RenderThreadsArgs, trace_from_env};
use crate::closed_loop::RunConfig;
use crate::deficit::{DeficitClass, DeficitConfig, DeficitFill, DeficitPattern};

/// The paper's two settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Clock {
    /// Game time: the simulation waits for the reasoner.
    Game,
    /// System time: a wall-clock limit that counts inference.
    System,
}

/// `rco run`'s flags.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Route id (see `rco routes`) or a route .toml.
    #[arg(long, default_value = crate::closed_loop::DEFAULT_ROUTE)]
    pub route: String,
    /// Agent: `aggressive`, `cautious`, `expert`, or a Python agent written for the CARLA
    /// leaderboard's agent API, `python:PATH/agent.py:ClassName` (the class may be left out
    /// when the module defines `get_entry_point()`).
    #[arg(
        long,
        default_value = "aggressive",
        value_name = "aggressive|cautious|expert|python:FILE:Class"
    )]
    pub agent: crate::agent::AgentChoice,
    /// The file handed to a Python agent's `setup(path_to_conf_file)`.
    #[arg(long, value_name = "FILE")]
    pub agent_config: Option<PathBuf>,
    /// The Python that runs a Python agent (default: RCO_AGENT_PYTHON, else `python3`).
    #[arg(long, value_name = "PYTHON")]
    pub agent_python: Option<PathBuf>,
    /// Longest wait for one reply of a Python agent (s); past it the episode ends as
    /// `Failed - Agent crashed`.
    #[arg(long, default_value_t = crate::agent::python::DEFAULT_TIMEOUT_S)]
    pub agent_timeout_s: f64,
    /// Class masked out of the frames.
    #[arg(long, value_enum, default_value_t = DeficitClass::None)]
    pub deficit: DeficitClass,
    /// Deficit pattern.
    #[arg(long, value_enum, default_value_t = DeficitPattern::Consistent)]
    pub deficit_pattern: DeficitPattern,
    /// Deficit fill.
    #[arg(long, value_enum, default_value_t = DeficitFill::Black)]
    pub deficit_fill: DeficitFill,
    /// A deficit configuration file (TOML: class, pattern, fill, margin_px, seed); flags that
    /// differ from their defaults win.
    #[arg(long)]
    pub deficit_config: Option<PathBuf>,
    /// Seed of the traffic and the deficit.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Traffic density (default: the route's).
    #[arg(long, value_enum)]
    pub density: Option<crate::traffic::Density>,
    /// Perception noise: probability that a detection is missed in a frame (seeded by
    /// --seed).
    #[arg(long, default_value_t = 0.0)]
    pub miss_probability: f64,
    /// Perception noise: box jitter (px, uniform ±; seeded by --seed).
    #[arg(long, default_value_t = 0)]
    pub box_jitter_px: u32,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Write the leaderboard-shaped results file here.
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// Directory for the final camera images.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// System-time limit (wall-clock seconds) that ends the route.
    #[arg(long)]
    pub wall_limit_s: Option<f64>,
    /// Which clock limits the route: `game` (the simulation waits for the reasoner;
    /// inference excluded; no time limit unless --route-timeout says so: the paper's unlimited
    /// setting) or `system` (a wall-clock limit counting inference, 30 minutes unless
    /// --wall-limit-s says otherwise, as in the paper).
    #[arg(long, value_enum, default_value = "game")]
    pub clock: Clock,
    /// Whether game time ends the route: `none` (unlimited; agent-blocked and route deviation
    /// still end it) or `leaderboard` (int(0.8 s/m × length + 5 s)).
    #[arg(long, value_enum, default_value = "none")]
    pub route_timeout: crate::metrics::monitor::RouteTimeout,
    /// Save the episode as a Rerun recording (`.rrd`).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Stream the episode to a running Rerun viewer (gRPC; default
    /// rerun+http://127.0.0.1:9876/proxy). May be combined with --record.
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    pub connect: Option<String>,
    /// Also record the clean frames, segmentation and depth.
    #[arg(long)]
    pub record_clean: bool,
    /// The viewer layout sent with the recording: `builtin` (viz/blueprint.toml), `none`
    /// (the viewer's own), or a layout file like viz/blueprint.toml.
    #[arg(long, default_value = "builtin", value_name = "builtin|none|FILE")]
    pub blueprint: String,
    /// Write an H.264 MP4 of the three cameras with overlays (one frame per perception frame).
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// LLM-RCO's flags.
    #[command(flatten)]
    pub rco: RcoArgs,
    /// The cameras' flags.
    #[command(flatten)]
    pub render: RenderArgs,
    /// How the cameras are drawn.
    #[command(flatten)]
    pub render_threads: RenderThreadsArgs,
}

impl RunArgs {
    /// The deficit: the file's, with the flags that differ from their defaults over it.
    pub fn deficit(&self) -> anyhow::Result<DeficitConfig> {
        let mut d = match &self.deficit_config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str::<DeficitConfig>(&text)
                    .with_context(|| format!("parsing {}", path.display()))?
            }
            None => DeficitConfig {
                seed: self.seed,
                ..Default::default()
            },
        };
        if self.deficit != DeficitClass::None {
            d.class = self.deficit;
        }
        if self.deficit_pattern != DeficitPattern::Consistent {
            d.pattern = self.deficit_pattern;
        }
        if self.deficit_fill != DeficitFill::Black {
            d.fill = self.deficit_fill;
        }
        Ok(d)
    }

    /// The episode these flags describe.
    pub fn config(self) -> anyhow::Result<RunConfig> {
        let wall_limit_s = match self.clock {
            Clock::System => Some(self.wall_limit_s.unwrap_or(1800.0)),
            Clock::Game => self.wall_limit_s,
        };
        let deficit = self.deficit()?;
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.miss_probability),
            "--miss-probability must be in 0..=1, not {}",
            self.miss_probability
        );
        let (agent, python_agent) = match self.agent {
            crate::agent::AgentChoice::Builtin(kind) => {
                anyhow::ensure!(
                    self.agent_config.is_none() && self.agent_python.is_none(),
                    "--agent-config and --agent-python are for a Python agent (--agent python:FILE:Class)"
                );
                (kind, None)
            }
            crate::agent::AgentChoice::Python { script, class } => {
                let mut spec = crate::agent::python::PythonAgentSpec::new(script, class);
                spec.config = self.agent_config;
                if let Some(p) = self.agent_python {
                    spec.python = p;
                }
                anyhow::ensure!(
                    self.agent_timeout_s > 0.0 && self.agent_timeout_s.is_finite(),
                    "--agent-timeout-s must be a positive number of seconds"
                );
                spec.timeout_s = self.agent_timeout_s;
                (crate::agent::AgentKind::Aggressive, Some(spec))
            }
        };
        Ok(RunConfig {
            route: self.route,
            agent,
            python_agent,
            deficit,
            seed: self.seed,
            density: self.density,
            noise: crate::perception::PerceptionNoise {
                miss_probability: self.miss_probability,
                box_jitter_px: self.box_jitter_px,
                seed: self.seed,
            },
            render: self.render.config(),
            render_threads: self.render_threads.render_threads,
            wall_limit_s,
            out_dir: self.out,
            rco: self.rco.setup()?,
            record: crate::record::RecordConfig {
                path: self.record,
                connect: self.connect,
                clean_frames: self.record_clean,
                flush_every_ticks: 0,
                layout: crate::record::LayoutChoice::parse(&self.blueprint),
            },
            video: self.video,
            trace_decisions: trace_from_env(),
            map_priors: self.rco.map_priors,
            route_timeout: self.route_timeout,
            ..Default::default()
        })
    }
}

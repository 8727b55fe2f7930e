//! `rco run`: the closed loop on a route, scored like the CARLA Leaderboard 1.0; a summary or one
//! JSON object on stdout, the leaderboard-shaped results file on request.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;

use rco::closed_loop::{RunConfig, RunResult};
use rco::deficit::{DeficitClass, DeficitConfig, DeficitFill, DeficitPattern};

use crate::args::{RcoArgs, RenderArgs, trace_from_env};
use crate::interrupt::Interrupts;

/// The paper's two settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Clock {
    Game,
    System,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Route id (see `rco routes`) or a route .toml.
    #[arg(long, default_value = rco::closed_loop::DEFAULT_ROUTE)]
    route: String,
    /// Agent: `aggressive`, `cautious`, `expert`, or a Python agent written for the CARLA
    /// leaderboard's agent API, `python:PATH/agent.py:ClassName` (the class may be left out
    /// when the module defines `get_entry_point()`).
    #[arg(
        long,
        default_value = "aggressive",
        value_name = "aggressive|cautious|expert|python:FILE:Class"
    )]
    agent: rco::agent::AgentChoice,
    /// The file handed to a Python agent's `setup(path_to_conf_file)`.
    #[arg(long, value_name = "FILE")]
    agent_config: Option<PathBuf>,
    /// The Python that runs a Python agent (default: RCO_AGENT_PYTHON, else `python3`).
    #[arg(long, value_name = "PYTHON")]
    agent_python: Option<PathBuf>,
    /// Longest wait for one reply of a Python agent (s); past it the episode ends as
    /// `Failed - Agent crashed`.
    #[arg(long, default_value_t = rco::agent::python::DEFAULT_TIMEOUT_S)]
    agent_timeout_s: f64,
    /// Class masked out of the frames.
    #[arg(long, value_enum, default_value_t = DeficitClass::None)]
    deficit: DeficitClass,
    /// Deficit pattern.
    #[arg(long, value_enum, default_value_t = DeficitPattern::Consistent)]
    deficit_pattern: DeficitPattern,
    /// Deficit fill.
    #[arg(long, value_enum, default_value_t = DeficitFill::Black)]
    deficit_fill: DeficitFill,
    /// A deficit configuration file (TOML: class, pattern, fill, margin_px, seed); flags that
    /// differ from their defaults win.
    #[arg(long)]
    deficit_config: Option<PathBuf>,
    /// Seed of the traffic and the deficit.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Traffic density (default: the route's).
    #[arg(long, value_enum)]
    density: Option<rco::traffic::Density>,
    /// Perception noise: probability that a detection is missed in a frame (seeded by
    /// --seed).
    #[arg(long, default_value_t = 0.0)]
    miss_probability: f64,
    /// Perception noise: box jitter (px, uniform ±; seeded by --seed).
    #[arg(long, default_value_t = 0)]
    box_jitter_px: u32,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
    /// Write the leaderboard-shaped results file here.
    #[arg(long)]
    results: Option<PathBuf>,
    /// Directory for the final camera images.
    #[arg(long)]
    out: Option<PathBuf>,
    /// System-time limit (wall-clock seconds) that ends the route.
    #[arg(long)]
    wall_limit_s: Option<f64>,
    /// Which clock limits the route: `game` (the simulation waits for the reasoner;
    /// inference excluded; no time limit unless --route-timeout says so: the paper's unlimited
    /// setting) or `system` (a wall-clock limit counting inference, 30 minutes unless
    /// --wall-limit-s says otherwise, as in the paper).
    #[arg(long, value_enum, default_value = "game")]
    clock: Clock,
    /// Whether game time ends the route: `none` (unlimited; agent-blocked and route deviation
    /// still end it) or `leaderboard` (int(0.8 s/m × length + 5 s)).
    #[arg(long, value_enum, default_value = "none")]
    route_timeout: rco::metrics::monitor::RouteTimeout,
    /// Save the episode as a Rerun recording (`.rrd`).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Stream the episode to a running Rerun viewer (gRPC; default
    /// rerun+http://127.0.0.1:9876/proxy). May be combined with --record.
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    connect: Option<String>,
    /// Also record the clean frames, segmentation and depth.
    #[arg(long)]
    record_clean: bool,
    /// The viewer layout sent with the recording: `builtin` (viz/blueprint.toml), `none`
    /// (the viewer's own), or a layout file like viz/blueprint.toml.
    #[arg(long, default_value = "builtin", value_name = "builtin|none|FILE")]
    blueprint: String,
    /// Write an H.264 MP4 of the three cameras with overlays (one frame per perception frame).
    #[arg(long)]
    video: Option<PathBuf>,
    #[command(flatten)]
    rco: RcoArgs,
    #[command(flatten)]
    render: RenderArgs,
}

impl RunArgs {
    /// The deficit: the file's, with the flags that differ from their defaults over it.
    fn deficit(&self) -> anyhow::Result<DeficitConfig> {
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
            rco::agent::AgentChoice::Builtin(kind) => {
                anyhow::ensure!(
                    self.agent_config.is_none() && self.agent_python.is_none(),
                    "--agent-config and --agent-python are for a Python agent (--agent python:FILE:Class)"
                );
                (kind, None)
            }
            rco::agent::AgentChoice::Python { script, class } => {
                let mut spec = rco::agent::python::PythonAgentSpec::new(script, class);
                spec.config = self.agent_config;
                if let Some(p) = self.agent_python {
                    spec.python = p;
                }
                anyhow::ensure!(
                    self.agent_timeout_s > 0.0 && self.agent_timeout_s.is_finite(),
                    "--agent-timeout-s must be a positive number of seconds"
                );
                spec.timeout_s = self.agent_timeout_s;
                (rco::agent::AgentKind::Aggressive, Some(spec))
            }
        };
        Ok(RunConfig {
            route: self.route,
            agent,
            python_agent,
            deficit,
            seed: self.seed,
            density: self.density,
            noise: rco::perception::PerceptionNoise {
                miss_probability: self.miss_probability,
                box_jitter_px: self.box_jitter_px,
                seed: self.seed,
            },
            render: self.render.config(),
            wall_limit_s,
            out_dir: self.out,
            rco: self.rco.setup()?,
            record: rco::record::RecordConfig {
                path: self.record,
                connect: self.connect,
                clean_frames: self.record_clean,
                flush_every_ticks: 0,
                layout: rco::record::LayoutChoice::parse(&self.blueprint),
            },
            video: self.video,
            trace_decisions: trace_from_env(),
            map_priors: self.rco.map_priors,
            route_timeout: self.route_timeout,
            ..Default::default()
        })
    }
}

/// Runs the episode and reports it: every output path is checked before the episode starts,
/// the result is printed before any file is written (a file that fails does not take the
/// result with it), and an episode stopped by SIGINT or SIGTERM is scored, printed and written
/// like any other before the process exits with the signal's code.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let (json, results) = (args.json, args.results.clone());
    if let Some(path) = &results {
        rco::files::check_output_file(path)
            .with_context(|| format!("--results {}", path.display()))?;
    }
    let mut config = args.config()?;
    let interrupts = Interrupts::install()?;
    config.interrupt = Some(interrupts.flag());
    log::info!(
        "SIGINT or SIGTERM stops the episode after the current tick; a second one ends rco at once"
    );
    let result = rco::closed_loop::run(&config, |t, s, v| {
        if !json {
            eprintln!(
                "  t = {t:6.1} s  route {s:7.1} m  speed {:5.1} km/h",
                v * 3.6
            );
        }
    })
    .with_context(|| format!("running route {}", config.route))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print_summary(&config, &result);
    }
    std::io::stdout().flush().context("writing stdout")?;
    if let (Some(path), Some(record)) = (&results, &result.record) {
        let extra = serde_json::to_value(&result)?;
        let file = rco::metrics::results::results_file(std::slice::from_ref(record), extra);
        let text = rco::metrics::results::results_text(&file);
        rco::files::write_atomic(path, text.as_bytes())
            .with_context(|| format!("--results {}", path.display()))?;
    }
    if let Some(code) = interrupts.exit_code() {
        eprintln!(
            "rco run: interrupted (signal {}); the episode was scored and its files written",
            code - 128
        );
        std::process::exit(code);
    }
    Ok(())
}

fn print_summary(config: &RunConfig, result: &RunResult) {
    println!(
        "route {} with the {} agent, deficit {} ({:?}):",
        result.route_id,
        config.agent_label(),
        config.deficit.class.label(),
        config.deficit.pattern
    );
    println!(
        "  status           {} ({:?})",
        result.status, result.end_reason
    );
    println!("  route completion {:6.2}", result.route_completion);
    println!(
        "  infraction score {:6.3}  (deficit-excluded {:.3})",
        result.infraction_score, result.infraction_score_deficit_excluded
    );
    println!(
        "  driving score    {:6.2}  (longest6 {:.2})",
        result.driving_score, result.driving_score_longest6
    );
    println!("  average speed    {:6.2} m/s", result.average_speed_mps);
    println!(
        "  game time        {:6.1} s, wall time {:.1} s",
        result.game_time_s, result.wall_time_s
    );
    for i in &result.infractions {
        println!(
            "  infraction       {} at {:.1} s {}",
            i.kind,
            i.time,
            i.actor.as_deref().unwrap_or("")
        );
    }
    if let Some(r) = &result.rco {
        let s = &r.stats;
        println!(
            "  LLM-RCO ({})    {} override ticks, {} hand-overs, {} plans ({} replans), {} fallbacks",
            s.reasoner, s.override_ticks, s.handovers, s.plans, s.replans, s.reasoner_errors
        );
    }
    println!("  longest stop     {:6.1} s", result.longest_standstill_s);
    println!("  digest           {}", result.digest);
}

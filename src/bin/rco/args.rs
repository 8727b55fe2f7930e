//! The command line's shape: the subcommands (each with its arguments in its own handler file)
//! and the argument groups several of them share — LLM-RCO's flags and the cameras' size and
//! preset.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Parser, Subcommand};

use rco::closed_loop::{RcoSetup, ReasonerKind};
use rco::render::{RenderConfig, RenderPreset};

use crate::{
    bench_loop, bench_sim, bench_traffic, dataset, dynamics, eval_vlm, export_mjcf, gym_serve,
    render, routes, run, schemas, suite, towns, track,
};

#[derive(Parser, Debug)]
#[command(name = "rco", version, about = "LLM-RCO driving testbed in MuJoCo")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The closed loop: an agent drives a route from its cameras, with an optional perception
    /// deficit, scored like the CARLA Leaderboard 1.0.
    Run(Box<run::RunArgs>),
    /// The foundation's drive: the sedan laps the test track with privileged lane following.
    Track(track::TrackArgs),
    /// Characterise the sedan by driving it in MuJoCo (0-100, braking, turning, top speed).
    Dynamics(dynamics::DynamicsArgs),
    /// Render the three cameras: RGB, segmentation, depth and the visible objects.
    Render(render::RenderCommandArgs),
    /// Physics and rendering throughput, with ratios to real time.
    BenchSim(bench_sim::BenchSimArgs),
    /// Run a town's traffic with the ego parked away; count actor collisions and time the updates.
    BenchTraffic(bench_traffic::BenchTrafficArgs),
    /// Closed-loop throughput: an agent drives a route for a while with its cameras; ticks per
    /// second, the ratio to real time and where the time goes (JSON).
    BenchLoop(bench_loop::BenchLoopArgs),
    /// Print the JSON schemas of the reasoner requests and replies.
    Schemas,
    /// List the built-in towns with their size and contents.
    Towns(towns::TownsArgs),
    /// List the routes (all built in, validated against their towns).
    Routes(routes::RoutesArgs),
    /// Write a world's MJCF (with the files it includes beside it) for stock MuJoCo tools.
    ExportMjcf(export_mjcf::ExportMjcfArgs),
    /// DriveLM-Deficit-style datasets: build by driving the expert, convert DriveLM-CARLA.
    Dataset(dataset::DatasetArgs),
    /// Ask a vision-language model (or the rules reasoner) the three questions of every clip
    /// of a dataset; accuracy per class and strategy, confusion matrices, cost.
    EvalVlm(eval_vlm::EvalVlmArgs),
    /// Suites of episodes (routes × agents × deficits × configurations × seeds): run them
    /// resumably, sharded or on Slurm, and make the paper's tables.
    Suite(suite::SuiteArgs),
    /// One episode driven over stdin/stdout by the Python package's Gymnasium environment
    /// (`rco.Env`); takes `rco run`'s flags.
    GymServe(Box<gym_serve::GymServeArgs>),
}

impl Command {
    /// Runs the subcommand.
    pub fn dispatch(self) -> anyhow::Result<()> {
        match self {
            Self::Run(a) => run::run(*a),
            Self::Track(a) => track::track(a),
            Self::Dynamics(a) => dynamics::dynamics(&a),
            Self::Render(a) => render::render(a),
            Self::BenchSim(a) => bench_sim::bench_sim(&a),
            Self::BenchTraffic(a) => bench_traffic::bench_traffic(&a),
            Self::BenchLoop(a) => bench_loop::bench_loop(a),
            Self::Schemas => schemas::schemas(),
            Self::Towns(a) => towns::towns(&a),
            Self::Routes(a) => routes::routes(&a),
            Self::ExportMjcf(a) => export_mjcf::export_mjcf(&a),
            Self::Dataset(a) => dataset::dataset(a),
            Self::EvalVlm(a) => eval_vlm::eval_vlm(a),
            Self::Suite(a) => suite::suite(a),
            Self::GymServe(a) => gym_serve::gym_serve(*a),
        }
    }
}

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

/// LLM-RCO flags of `rco run` and `rco bench-loop`.
#[derive(clap::Args, Debug, Clone)]
pub struct RcoArgs {
    /// LLM-RCO: take over from the base agent while a deficit is seen in the frames.
    #[arg(long = "rco", value_enum, default_value = "on")]
    pub rco: Switch,
    /// The reasoner answering LLM-RCO's hazard, planning and constraint calls.
    #[arg(long, value_enum)]
    pub reasoner: Option<ReasonerKind>,
    /// Modules to switch off (the paper's ablation): any of hi, st, av, sc, comma separated.
    #[arg(long, default_value = "")]
    pub rco_ablate: String,
    /// Most condition-action pairs in one plan.
    #[arg(long)]
    pub rco_step_limit: Option<usize>,
    /// LLM-RCO settings file (TOML, the fields of `RcoConfig`); flags given win.
    #[arg(long)]
    pub rco_config: Option<PathBuf>,
    /// LLM server family (with `--reasoner llm`): openai, gemini, ollama, vllm.
    #[arg(long, value_enum)]
    pub llm_preset: Option<rco::llm::Preset>,
    /// LLM base URL (default: the preset's).
    #[arg(long)]
    pub llm_base_url: Option<String>,
    /// LLM model (default: the preset's; a vLLM LoRA adapter by its name).
    #[arg(long)]
    pub llm_model: Option<String>,
    /// Environment variable holding the API key (default: the preset's, e.g. OPENAI_API_KEY).
    #[arg(long)]
    pub llm_api_key_env: Option<String>,
    /// Structured-output mode (default: the preset's).
    #[arg(long, value_enum)]
    pub llm_schema_mode: Option<rco::llm::SchemaMode>,
    /// Per-request timeout (s).
    #[arg(long)]
    pub llm_timeout_s: Option<f64>,
    /// Record LLM replies in this directory (and answer from it when already there).
    #[arg(long)]
    pub llm_cache: Option<PathBuf>,
    /// Replay offline from `--llm-cache`: no network; a missing reply is a fault.
    #[arg(long)]
    pub llm_replay: bool,
    /// What the map tells the base agents and LLM-RCO about junctions: `none` (the paper's
    /// setting: a signal or stop sign must be seen) or `junction_control` (the map's control on
    /// the route's approach; a labelled variant).
    #[arg(long, value_enum, default_value = "none")]
    pub map_priors: rco::agent::MapPriors,
}

impl RcoArgs {
    /// LLM-RCO's setup from the settings file and the flags, checked by the one validation
    /// both go through; none with `--rco off` (the file and the flags are still checked: a
    /// broken file is an error, not silently ignored).
    pub fn setup(&self) -> anyhow::Result<Option<RcoSetup>> {
        let mut s = match &self.rco_config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                RcoSetup::from_toml(&text).with_context(|| format!("parsing {}", path.display()))?
            }
            None => RcoSetup::default(),
        };
        if let Some(r) = self.reasoner {
            s.reasoner = r;
        }
        let c = &mut s.config;
        c.modules = c
            .modules
            .without(&self.rco_ablate)
            .map_err(anyhow::Error::msg)?;
        if let Some(n) = self.rco_step_limit {
            c.step_limit = n;
        }
        self.apply_llm_flags(&mut s.llm);
        s.validate().map_err(|e| {
            anyhow::anyhow!("LLM-RCO settings (--rco-config and the --rco-*/--llm-* flags): {e}")
        })?;
        if self.rco == Switch::Off {
            return Ok(None);
        }
        Ok(Some(s))
    }

    /// The `--llm-*` flags apply to the shared endpoint and to every per-module one.
    fn apply_llm_flags(&self, llm: &mut rco::llm::LlmConfig) {
        let mut endpoints = vec![&mut llm.endpoint];
        endpoints.extend(llm.hazard_inference.as_mut());
        endpoints.extend(llm.motion_planning.as_mut());
        endpoints.extend(llm.safety_constraints.as_mut());
        for e in endpoints {
            if let Some(p) = self.llm_preset {
                e.preset = p;
            }
            if let Some(u) = &self.llm_base_url {
                e.base_url = Some(u.clone());
            }
            if let Some(m) = &self.llm_model {
                e.model = Some(m.clone());
            }
            if let Some(v) = &self.llm_api_key_env {
                e.api_key_env = Some(v.clone());
            }
            if let Some(m) = self.llm_schema_mode {
                e.schema_mode = Some(m);
            }
            if let Some(t) = self.llm_timeout_s {
                e.timeout_s = t;
            }
        }
        if let Some(dir) = &self.llm_cache {
            llm.cache_dir = Some(dir.clone());
        }
        if self.llm_replay {
            llm.replay = true;
        }
    }
}

/// The cameras' image size and render preset.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// Image width (px).
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Image height (px).
    #[arg(long, default_value_t = 240)]
    pub height: u32,
    /// Render preset.
    #[arg(long, value_enum, default_value_t = RenderPreset::Fast)]
    pub preset: RenderPreset,
}

impl RenderArgs {
    /// The render configuration.
    pub fn config(&self) -> RenderConfig {
        RenderConfig {
            width: self.width,
            height: self.height,
            preset: self.preset,
        }
    }
}

/// Whether `RCO_TRACE` asks for every decision on stderr.
pub fn trace_from_env() -> bool {
    std::env::var_os("RCO_TRACE").is_some()
}

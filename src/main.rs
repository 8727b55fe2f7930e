//! The `rco` command line: the binary edge, where errors become messages (anyhow).

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Parser, Subcommand};

use rco::render::{RenderConfig, RenderPreset};
use rco::sim::Simulation;
use rco::world::test_track;

#[derive(Parser, Debug)]
#[command(name = "rco", version, about = "LLM-RCO driving testbed in MuJoCo")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The paper's two settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Clock {
    Game,
    System,
}

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Switch {
    On,
    Off,
}

/// LLM-RCO flags of `rco run` and `rco bench-loop`.
#[derive(clap::Args, Debug, Clone)]
struct RcoArgs {
    /// LLM-RCO: take over from the base agent while a deficit is seen in the frames.
    #[arg(long = "rco", value_enum, default_value = "on")]
    rco: Switch,
    /// The reasoner answering LLM-RCO's hazard, planning and constraint calls.
    #[arg(long, value_enum)]
    reasoner: Option<rco::rco::ReasonerKind>,
    /// Modules to switch off (the paper's ablation): any of hi, st, av, sc, comma separated.
    #[arg(long, default_value = "")]
    rco_ablate: String,
    /// Most condition-action pairs in one plan.
    #[arg(long)]
    rco_step_limit: Option<usize>,
    /// LLM-RCO settings file (TOML, the fields of `RcoConfig`); flags given win.
    #[arg(long)]
    rco_config: Option<PathBuf>,
    /// LLM server family (with `--reasoner llm`): openai, gemini, ollama, vllm.
    #[arg(long, value_enum)]
    llm_preset: Option<rco::llm::Preset>,
    /// LLM base URL (default: the preset's).
    #[arg(long)]
    llm_base_url: Option<String>,
    /// LLM model (default: the preset's; a vLLM LoRA adapter by its name).
    #[arg(long)]
    llm_model: Option<String>,
    /// Environment variable holding the API key (default: the preset's, e.g. OPENAI_API_KEY).
    #[arg(long)]
    llm_api_key_env: Option<String>,
    /// Structured-output mode (default: the preset's).
    #[arg(long, value_enum)]
    llm_schema_mode: Option<rco::llm::SchemaMode>,
    /// Per-request timeout (s).
    #[arg(long)]
    llm_timeout_s: Option<f64>,
    /// Record LLM replies in this directory (and answer from it when already there).
    #[arg(long)]
    llm_cache: Option<PathBuf>,
    /// Replay offline from `--llm-cache`: no network; a missing reply is a fault.
    #[arg(long)]
    llm_replay: bool,
}

impl RcoArgs {
    fn config(&self) -> anyhow::Result<Option<rco::rco::RcoConfig>> {
        if self.rco == Switch::Off {
            return Ok(None);
        }
        let mut c = match &self.rco_config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str::<rco::rco::RcoConfig>(&text)
                    .with_context(|| format!("parsing {}", path.display()))?
            }
            None => rco::rco::RcoConfig::default(),
        };
        if let Some(r) = self.reasoner {
            c.reasoner = r;
        }
        c.modules = c
            .modules
            .without(&self.rco_ablate)
            .map_err(anyhow::Error::msg)?;
        if let Some(n) = self.rco_step_limit {
            anyhow::ensure!(n >= 1, "--rco-step-limit must be at least 1");
            c.step_limit = n;
        }
        // LLM flags apply to the shared endpoint and to every per-module one.
        let mut endpoints = vec![&mut c.llm.endpoint];
        endpoints.extend(c.llm.hazard_inference.as_mut());
        endpoints.extend(c.llm.motion_planning.as_mut());
        endpoints.extend(c.llm.safety_constraints.as_mut());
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
            c.llm.cache_dir = Some(dir.clone());
        }
        if self.llm_replay {
            c.llm.replay = true;
        }
        Ok(Some(c))
    }
}

#[derive(clap::Args, Debug, Clone)]
struct RenderArgs {
    /// Image width (px).
    #[arg(long, default_value_t = 320)]
    width: u32,
    /// Image height (px).
    #[arg(long, default_value_t = 240)]
    height: u32,
    /// Render preset.
    #[arg(long, value_enum, default_value_t = RenderPreset::Fast)]
    preset: RenderPreset,
}

impl RenderArgs {
    fn config(&self) -> RenderConfig {
        RenderConfig {
            width: self.width,
            height: self.height,
            preset: self.preset,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The closed loop: an agent drives a route from its cameras, with an optional perception
    /// deficit, scored like the CARLA Leaderboard 1.0.
    Run {
        /// Route id (see `rco routes`) or a route .toml.
        #[arg(long, default_value = rco::closed_loop::DEFAULT_ROUTE)]
        route: String,
        /// Agent.
        #[arg(long, value_enum, default_value_t = rco::agent::AgentKind::Aggressive)]
        agent: rco::agent::AgentKind,
        /// Class masked out of the frames.
        #[arg(long, value_enum, default_value_t = rco::deficit::DeficitClass::None)]
        deficit: rco::deficit::DeficitClass,
        /// Deficit pattern.
        #[arg(long, value_enum, default_value_t = rco::deficit::DeficitPattern::Consistent)]
        deficit_pattern: rco::deficit::DeficitPattern,
        /// Deficit fill.
        #[arg(long, value_enum, default_value_t = rco::deficit::DeficitFill::Black)]
        deficit_fill: rco::deficit::DeficitFill,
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
        /// inference excluded) or `system` (a wall-clock limit counting inference, 30 minutes
        /// unless --wall-limit-s says otherwise, as in the paper).
        #[arg(long, value_enum, default_value = "game")]
        clock: Clock,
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
    },
    /// The foundation's drive: the sedan laps the test track with privileged lane following.
    Track {
        /// Simulated duration (s).
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// Target speed (km/h).
        #[arg(long, default_value_t = 50.0)]
        speed_kmh: f64,
        /// Wet road (μ = 0.6) instead of dry (μ = 0.9).
        #[arg(long)]
        wet: bool,
        /// Directory for the three camera images.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Characterise the sedan by driving it in MuJoCo (0-100, braking, turning, top speed).
    Dynamics {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Render the three cameras: RGB, segmentation, depth and the visible objects.
    Render {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// A town to render instead of the test track.
        #[arg(long)]
        town: Option<String>,
        /// Ego pose `x,y,yaw_deg` (default: the test track's start, or the town's first lane).
        #[arg(long, value_parser = parse_pose)]
        at: Option<[f64; 3]>,
        /// Weather (towns).
        #[arg(long, value_enum, default_value_t = rco::world::atmosphere::Weather::Clear)]
        weather: rco::world::atmosphere::Weather,
        /// Daylight (towns).
        #[arg(long, value_enum, default_value_t = rco::world::atmosphere::Daylight::Noon)]
        daylight: rco::world::atmosphere::Daylight,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Physics and rendering throughput, with ratios to real time.
    BenchSim {
        /// Simulated seconds of physics to time.
        #[arg(long, default_value_t = 60.0)]
        physics_seconds: f64,
        /// Three-camera frame sets per rendering case.
        #[arg(long, default_value_t = 30)]
        frames: u32,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run a town's traffic with the ego parked away; count actor collisions and time the updates.
    BenchTraffic {
        /// Town.
        #[arg(long, default_value = "downtown")]
        town: String,
        /// Density.
        #[arg(long, value_enum, default_value_t = rco::traffic::Density::High)]
        density: rco::traffic::Density,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Simulated seconds.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
    },
    /// Closed-loop throughput: an agent drives a route for a while with its cameras; ticks per
    /// second, the ratio to real time and where the time goes (JSON).
    BenchLoop {
        /// Route.
        #[arg(long, default_value = rco::closed_loop::DEFAULT_ROUTE)]
        route: String,
        /// Agent.
        #[arg(long, value_enum, default_value_t = rco::agent::AgentKind::Aggressive)]
        agent: rco::agent::AgentKind,
        /// Simulated seconds.
        #[arg(long, default_value_t = 20.0)]
        seconds: f64,
        /// Class masked out of the frames (LLM-RCO engages only under a deficit).
        #[arg(long, value_enum, default_value_t = rco::deficit::DeficitClass::None)]
        deficit: rco::deficit::DeficitClass,
        /// Record to this `.rrd` file, to measure the recording's share of the tick.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Write this MP4, to measure the video's share of the tick.
        #[arg(long)]
        video: Option<PathBuf>,
        #[command(flatten)]
        rco: RcoArgs,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Print the JSON schemas of the reasoner requests and replies.
    Schemas,
    /// List the built-in towns with their size and contents.
    Towns {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// List the routes (all built in, validated against their towns).
    Routes {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write a world's MJCF (with the files it includes beside it) for stock MuJoCo tools.
    ExportMjcf {
        /// The world: a town (`downtown`, `suburb`, `arterial`, or a town .toml), `test_track` or `proving_ground`.
        #[arg(long, default_value = "downtown")]
        town: String,
        /// Weather of the exported town.
        #[arg(long, value_enum, default_value_t = rco::world::atmosphere::Weather::Clear)]
        weather: rco::world::atmosphere::Weather,
        /// Daylight of the exported town.
        #[arg(long, value_enum, default_value_t = rco::world::atmosphere::Daylight::Noon)]
        daylight: rco::world::atmosphere::Daylight,
        /// The main MJCF file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> anyhow::Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    rco::sim::mujoco_log::install();
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            route,
            agent,
            deficit,
            deficit_pattern,
            deficit_fill,
            deficit_config,
            seed,
            density,
            miss_probability,
            box_jitter_px,
            json,
            results,
            out,
            wall_limit_s,
            clock,
            record,
            connect,
            record_clean,
            blueprint,
            video,
            rco: rco_args,
            render,
        } => {
            let wall_limit_s = match clock {
                Clock::System => Some(wall_limit_s.unwrap_or(1800.0)),
                Clock::Game => wall_limit_s,
            };
            let mut d = match deficit_config {
                Some(path) => {
                    let text = std::fs::read_to_string(&path)
                        .with_context(|| format!("reading {}", path.display()))?;
                    toml::from_str::<rco::deficit::DeficitConfig>(&text)
                        .with_context(|| format!("parsing {}", path.display()))?
                }
                None => rco::deficit::DeficitConfig {
                    seed,
                    ..Default::default()
                },
            };
            if deficit != rco::deficit::DeficitClass::None {
                d.class = deficit;
            }
            if deficit_pattern != rco::deficit::DeficitPattern::Consistent {
                d.pattern = deficit_pattern;
            }
            if deficit_fill != rco::deficit::DeficitFill::Black {
                d.fill = deficit_fill;
            }
            anyhow::ensure!(
                (0.0..=1.0).contains(&miss_probability),
                "--miss-probability must be in 0..=1, not {miss_probability}"
            );
            let config = rco::closed_loop::RunConfig {
                route,
                agent,
                deficit: d,
                seed,
                density,
                noise: rco::perception::PerceptionNoise {
                    miss_probability,
                    box_jitter_px,
                    seed,
                },
                render: render.config(),
                wall_limit_s,
                out_dir: out,
                rco: rco_args.config()?,
                record: rco::record::RecordConfig {
                    path: record,
                    connect,
                    clean_frames: record_clean,
                    flush_every_ticks: 0,
                    layout: rco::record::LayoutChoice::parse(&blueprint),
                },
                video,
                ..Default::default()
            };
            closed_loop(&config, json, results)
        }
        Command::Track {
            seconds,
            speed_kmh,
            wet,
            out,
            json,
            render,
        } => run(seconds, speed_kmh, wet, out, json, render.config()),
        Command::Dynamics { json } => dynamics(json),
        Command::Render {
            out,
            town,
            at,
            weather,
            daylight,
            render,
        } => render_snapshot(
            out,
            town.as_deref(),
            at,
            rco::world::atmosphere::Atmosphere::new(weather, daylight),
            render.config(),
        ),
        Command::BenchSim {
            physics_seconds,
            frames,
            json,
        } => bench(physics_seconds, frames, json),
        Command::Routes { json } => routes(json),
        Command::Towns { json } => towns(json),
        Command::Schemas => {
            println!(
                "{}",
                serde_json::to_string_pretty(&rco::rco::reasoner::schemas())?
            );
            Ok(())
        }
        Command::BenchLoop {
            route,
            agent,
            seconds,
            deficit,
            record,
            video,
            rco: rco_args,
            render,
        } => {
            let config = rco::closed_loop::RunConfig {
                route,
                agent,
                deficit: rco::deficit::DeficitConfig {
                    class: deficit,
                    ..Default::default()
                },
                render: render.config(),
                max_game_s: Some(seconds),
                rco: rco_args.config()?,
                record: rco::record::RecordConfig {
                    path: record,
                    ..Default::default()
                },
                video,
                ..Default::default()
            };
            let r = rco::closed_loop::run(&config, |_, _, _| {})?;
            let t = r.timing;
            let total = t.cameras_s + t.agent_s + t.world_s + t.monitor_s;
            let report = serde_json::json!({
                "route": r.route_id,
                "agent": config.agent_label(),
                "game_time_s": r.game_time_s,
                "wall_time_s": r.wall_time_s,
                "real_time_ratio": r.game_time_s / r.wall_time_s.max(1e-9),
                "ticks_per_s": t.steps as f64 / r.wall_time_s.max(1e-9),
                "perception_frames_per_s": r.perception_frames as f64 / r.wall_time_s.max(1e-9),
                "share": {
                    "cameras_and_perception": t.cameras_s / total.max(1e-9),
                    "agent": t.agent_s / total.max(1e-9),
                    "world_physics_traffic": t.world_s / total.max(1e-9),
                    "monitor": t.monitor_s / total.max(1e-9),
                },
                "record_and_video_share_of_tick": (config.record.enabled() || config.video.is_some())
                    .then(|| t.record_s / total.max(1e-9)),
                "rco": r.rco.as_ref().map(|x| serde_json::json!({
                    "override_ticks": x.stats.override_ticks,
                    "act_share_of_tick": t.rco_act_s / total.max(1e-9),
                    "frame_share_of_tick": t.rco_frames_s / total.max(1e-9),
                    "act_us_per_override_tick":
                        1e6 * t.rco_act_s / (x.stats.override_ticks.max(1)) as f64,
                })),
            });
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Command::BenchTraffic {
            town,
            density,
            seed,
            seconds,
        } => {
            let report = rco::traffic::soak::run(&town, density, seed, seconds)?;
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Command::ExportMjcf {
            town,
            out,
            weather,
            daylight,
        } => export(
            &town,
            &out,
            rco::world::atmosphere::Atmosphere::new(weather, daylight),
        ),
    }
}

fn closed_loop(
    config: &rco::closed_loop::RunConfig,
    json: bool,
    results: Option<PathBuf>,
) -> anyhow::Result<()> {
    let result = rco::closed_loop::run(config, |t, s, v| {
        if !json {
            eprintln!(
                "  t = {t:6.1} s  route {s:7.1} m  speed {:5.1} km/h",
                v * 3.6
            );
        }
    })
    .with_context(|| format!("running route {}", config.route))?;
    if let (Some(path), Some(record)) = (&results, &result.record) {
        let extra = serde_json::to_value(&result)?;
        let file = rco::metrics::results::results_file(std::slice::from_ref(record), extra);
        std::fs::write(path, serde_json::to_string_pretty(&file)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
        return Ok(());
    }
    println!(
        "route {} with the {} agent, deficit {} ({:?}):",
        result.route_id,
        config.agent_label(),
        config.deficit.class.label(),
        config.deficit.pattern
    );
    println!("  status           {}", result.status);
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
    Ok(())
}

fn run(
    seconds: f64,
    speed_kmh: f64,
    wet: bool,
    out: PathBuf,
    json: bool,
    render: RenderConfig,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        seconds.is_finite() && seconds > 0.0,
        "--seconds must be positive"
    );
    anyhow::ensure!(
        speed_kmh.is_finite() && (0.0..=200.0).contains(&speed_kmh),
        "--speed-kmh must be in 0..=200"
    );
    let config = rco::episode::DriveConfig {
        duration_s: seconds,
        target_speed_mps: speed_kmh / 3.6,
        road_mu: if wet {
            test_track::WET_MU
        } else {
            test_track::DRY_MU
        },
        out_dir: Some(out),
        render,
        ..Default::default()
    };
    let report = rco::episode::drive(&config, |t, v| {
        if !json {
            eprintln!("  t = {t:6.1} s  speed = {:5.1} km/h", v * 3.6);
        }
    })
    .context("the test-track episode failed")?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "test track, {:.0} s at {speed_kmh:.0} km/h target:",
            report.game_time_s
        );
        println!(
            "  distance        {:8.1} m  ({:.2} laps)",
            report.distance_m, report.laps
        );
        println!(
            "  mean speed      {:8.1} km/h (max {:.1})",
            report.mean_speed_mps * 3.6,
            report.max_speed_mps * 3.6
        );
        println!(
            "  lane error      {:8.2} m max, {:.2} m rms",
            report.max_lateral_error_m, report.rms_lateral_error_m
        );
        println!(
            "  physics         {:8} steps in {:.2} s wall ({:.0}x real time)",
            report.physics_steps, report.wall_time_s, report.real_time_factor
        );
        println!("  digest          {}", report.digest);
        for f in &report.images {
            println!("  wrote {f}");
        }
    }
    Ok(())
}

fn dynamics(json: bool) -> anyhow::Result<()> {
    let report = rco::dynamics::characterise().context("characterising the sedan")?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "sedan ({:.0} kg, wheelbase {:.2} m, full lock {:.1} deg):",
            report.mass_kg, report.wheelbase_m, report.max_steer_deg
        );
        println!("  0-100 km/h           {:6.2} s", report.zero_to_100_kmh_s);
        println!(
            "  100-0 km/h dry       {:6.2} m",
            report.braking_100_to_0_dry_m
        );
        println!(
            "  100-0 km/h wet       {:6.2} m ({:.2}x dry)",
            report.braking_100_to_0_wet_m, report.braking_wet_to_dry_ratio
        );
        println!(
            "  turning radius       {:6.2} m",
            report.min_turning_radius_m
        );
        println!("  top speed            {:6.1} km/h", report.top_speed_kmh);
    }
    Ok(())
}

fn parse_pose(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("expected x,y,yaw_deg: {e}"))?;
    match parts.as_slice() {
        [x, y, yaw] if parts.iter().all(|v| v.is_finite()) => Ok([*x, *y, *yaw]),
        _ => Err("expected three finite numbers x,y,yaw_deg".into()),
    }
}

fn render_snapshot(
    out: PathBuf,
    town: Option<&str>,
    at: Option<[f64; 3]>,
    atmosphere: rco::world::atmosphere::Atmosphere,
    render: RenderConfig,
) -> anyhow::Result<()> {
    let mut sim = match town {
        None => {
            let track = test_track::build(test_track::DRY_MU);
            let model = track.source.load().context("loading the test track")?;
            let mut sim = Simulation::new(model, track.road_mu)?;
            let start = track.lane.point_at(0.0);
            let pose = at.unwrap_or([start[0], start[1], 0.0]);
            sim.place_ego(pose[0], pose[1], pose[2].to_radians());
            sim
        }
        Some(name) => {
            let town = rco::town::Town::load(name)?;
            let model = town
                .compile(&atmosphere, rco::town::ActorPool::default(), 0)
                .load()
                .context("loading the town")?;
            let mut sim = Simulation::new(model, atmosphere.road_mu)?;
            let pose = match at {
                Some(p) => p,
                None => {
                    let lane = town
                        .network
                        .lanes
                        .first()
                        .context("the town has no lanes")?;
                    let p = lane.path.point_at(5.0);
                    let q = lane.path.point_at(6.0);
                    [p[0], p[1], (q[1] - p[1]).atan2(q[0] - p[0]).to_degrees()]
                }
            };
            sim.place_ego(pose[0], pose[1], pose[2].to_radians());
            sim
        }
    };
    let images = rco::episode::write_camera_images(&mut sim, render, &out)
        .context("rendering the cameras")?;
    let objects_path = out.join("objects.json");
    let json = serde_json::to_string_pretty(&images.visible)?;
    std::fs::write(&objects_path, json)
        .with_context(|| format!("writing {}", objects_path.display()))?;
    for f in &images.files {
        println!("wrote {f}");
    }
    println!("wrote {}", objects_path.display());
    Ok(())
}

fn bench(physics_seconds: f64, frames: u32, json: bool) -> anyhow::Result<()> {
    let report = rco::bench::run(physics_seconds, frames, &[(320, 240), (640, 480)])?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "physics: {:.0} steps/s ({:.0}x real time at dt = {} s)",
        report.physics_steps_per_s, report.physics_real_time_ratio, report.timestep_s
    );
    println!("rendering on {}:", report.render_device);
    for r in &report.render {
        println!(
            "  {:7} {:4}x{:<4} {:6.1} three-camera RGB+seg frames/s  ({:.2}x real time at 10 Hz)",
            r.preset.label(),
            r.width,
            r.height,
            r.three_camera_frames_per_s,
            r.real_time_ratio_at_10hz
        );
    }
    Ok(())
}

fn towns(json: bool) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    for (name, _) in rco::town::BUILTIN_TOWNS {
        let t = rco::town::Town::load(name)?;
        let n = &t.network;
        rows.push(serde_json::json!({
            "name": name,
            "description": t.spec.description,
            "lane_km": (n.lane_length_m() / 100.0).round() / 10.0,
            "junctions": n.nodes.iter().filter(|x| x.arms.len() >= 3).count(),
            "signals": n.signals.len(),
            "stop_signs": n.stop_signs.len(),
            "crosswalks": n.crosswalks.len(),
            "bike_lanes": n.lanes.iter().any(|l| l.kind == rco::town::LaneKind::Bike),
            "buildings": t.scenery.buildings.len(),
            "trees": t.scenery.trees.len(),
            "parked_cars": t.scenery.parked_cars.len(),
        }));
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        for r in &rows {
            println!(
                "{:9} {:5} km lanes, {} junctions ({} signals, {} stop signs), {} crosswalks, {} buildings, {} trees, {} parked cars",
                r["name"].as_str().unwrap_or(""),
                r["lane_km"],
                r["junctions"],
                r["signals"],
                r["stop_signs"],
                r["crosswalks"],
                r["buildings"],
                r["trees"],
                r["parked_cars"]
            );
        }
    }
    Ok(())
}

fn routes(json: bool) -> anyhow::Result<()> {
    let routes = rco::route::builtin_routes()?;
    let summaries: Vec<rco::route::RouteSummary> =
        routes.iter().map(|(r, _)| r.summary()).collect();
    if json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
        return Ok(());
    }
    for s in &summaries {
        let kinds: Vec<&str> = s.scenarios.iter().map(|k| k.label()).collect();
        println!(
            "{:12} {:9} {:6.0} m  {:9} {:8} {:6}  {}",
            s.id,
            s.town,
            s.length_m,
            s.weather.label(),
            s.daylight.label(),
            format!("{:?}", s.density).to_lowercase(),
            kinds.join(", ")
        );
    }
    Ok(())
}

fn export(
    town: &str,
    out: &std::path::Path,
    atmosphere: rco::world::atmosphere::Atmosphere,
) -> anyhow::Result<()> {
    let source = match town {
        "test_track" => test_track::build(test_track::DRY_MU).source,
        "proving_ground" => rco::dynamics::proving_ground(),
        other => {
            let town = rco::town::Town::load(other)
                .map_err(|e| anyhow::anyhow!("unknown town {other:?}: {e}"))?;
            town.compile(&atmosphere, rco::town::ActorPool::default(), 0)
        }
    };
    source
        .write_to(out)
        .with_context(|| format!("exporting {town}"))?;
    source
        .load()
        .with_context(|| format!("re-loading the exported {town}"))?;
    println!("wrote {}", out.display());
    Ok(())
}

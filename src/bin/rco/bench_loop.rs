//! `rco bench-loop`: closed-loop throughput — an agent drives a route for a while with its
//! cameras; ticks per second, the ratio to real time and where the time goes (JSON).

use std::path::PathBuf;

use rco::closed_loop::{CameraRig, RunConfig, bench_report};

use rco::cli::{RcoArgs, RenderArgs, RenderThreadsArgs};

#[derive(clap::Args, Debug)]
pub struct BenchLoopArgs {
    /// Route.
    #[arg(long, default_value = rco::closed_loop::DEFAULT_ROUTE)]
    route: String,
    /// Agent.
    #[arg(long, value_enum, default_value_t = rco::agent::AgentKind::Aggressive)]
    agent: rco::agent::AgentKind,
    /// Simulated seconds.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Traffic density (default: the route's), for the cost of traffic.
    #[arg(long, value_enum)]
    density: Option<rco::traffic::Density>,
    /// Seed of the traffic.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Class masked out of the frames (LLM-RCO engages only under a deficit).
    #[arg(long, value_enum, default_value_t = rco::deficit::DeficitClass::None)]
    deficit: rco::deficit::DeficitClass,
    /// Cameras rendered: 3 (left, front, right; what the agents are built for) or 1 (the
    /// front alone, to measure what the cameras cost; the agent sees nothing to the sides).
    #[arg(long, default_value_t = 3)]
    cameras: u8,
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
    #[command(flatten)]
    render_threads: RenderThreadsArgs,
}

/// Drives the route for the time asked and reports the throughput.
pub fn bench_loop(args: BenchLoopArgs) -> anyhow::Result<()> {
    let cameras = match args.cameras {
        3 => CameraRig::All,
        1 => CameraRig::FrontOnly,
        n => anyhow::bail!("--cameras {n}: 3 (left, front, right) or 1 (the front alone)"),
    };
    let config = RunConfig {
        cameras,
        route: args.route,
        agent: args.agent,
        deficit: rco::deficit::DeficitConfig {
            class: args.deficit,
            ..Default::default()
        },
        render: args.render.config(),
        render_threads: args.render_threads.render_threads,
        density: args.density,
        seed: args.seed,
        max_game_s: Some(args.seconds),
        rco: args.rco.setup()?,
        record: rco::record::RecordConfig {
            path: args.record,
            ..Default::default()
        },
        video: args.video,
        map_priors: args.rco.map_priors,
        ..Default::default()
    };
    let r = rco::closed_loop::run(&config, |_, _, _| {})?;
    println!(
        "{}",
        serde_json::to_string_pretty(&bench_report(&r, &config))?
    );
    Ok(())
}

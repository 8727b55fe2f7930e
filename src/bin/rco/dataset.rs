//! `rco dataset build` and `rco dataset from-drivelm`: DriveLM-Deficit-style clips from the
//! expert's drive or from a DriveLM-CARLA tree, with statistics and the exports for Hugging
//! Face `datasets` and LLaMA-Factory. A summary on stderr, one JSON report on stdout.

use std::path::PathBuf;

use anyhow::Context as _;

use rco::dataset::build::BuildSettings;
use rco::dataset::drivelm::CarlaCamera;
use rco::dataset::{BuildConfig, DrivelmConfig};
use rco::route::BUILTIN_ROUTES;

use rco::cli::RenderArgs;

#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    #[command(subcommand)]
    command: DatasetCommand,
}

#[derive(clap::Subcommand, Debug)]
enum DatasetCommand {
    /// Drive the expert over routes, weathers, daylights and densities and cut balanced clips.
    Build(BuildArgs),
    /// Convert a DriveLM-CARLA tree (PDM-Lite data with GVQA files) into the same clips.
    FromDrivelm(FromDrivelmArgs),
    /// Rewrite the statistics, the chart and the exports of a dataset folder.
    Export(ExportArgs),
}

#[derive(clap::Args, Debug)]
struct BuildArgs {
    /// The dataset folder (created; a folder built before is resumed).
    #[arg(long)]
    out: PathBuf,
    /// Clips to make (with --shard: over all shards).
    #[arg(long)]
    clips: usize,
    /// Episodes driven at once (each renders on its own thread).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// This process's shard, `I/N`: episodes I, I+N, … and its share of the clips.
    #[arg(long, default_value = "0/1")]
    shard: String,
    /// Seed of the episodes (routes, weathers, daylights, densities, traffic) and the fills.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A route id or route file to drive (repeatable; default: every built-in route).
    #[arg(long = "route")]
    routes: Vec<String>,
    /// Longest episode (s of game time).
    #[arg(long, default_value_t = 240.0)]
    max_episode_s: f64,
    /// Most clips per class × strategy cell from one episode.
    #[arg(long, default_value_t = 2)]
    per_episode_cap: usize,
    /// Least time between the last frames of two clips of one episode (s).
    #[arg(long, default_value_t = 3.0)]
    min_gap_s: f64,
    /// Most episodes this shard looks at (default: 2 per clip + 16).
    #[arg(long)]
    max_episodes: Option<u64>,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(clap::Args, Debug)]
struct FromDrivelmArgs {
    /// The DriveLM-CARLA tree.
    src: PathBuf,
    /// The dataset folder.
    #[arg(long)]
    out: PathBuf,
    /// Source frames between two clip frames (the paper: every second frame).
    #[arg(long, default_value_t = 2)]
    frame_step: u32,
    /// Camera width (px) of the source's front images.
    #[arg(long, default_value_t = 1024)]
    camera_width: u32,
    /// Camera height (px).
    #[arg(long, default_value_t = 512)]
    camera_height: u32,
    /// Horizontal field of view (degrees).
    #[arg(long, default_value_t = 110.0)]
    camera_fov_deg: f64,
    /// Margin around each painted box (px).
    #[arg(long, default_value_t = 3)]
    margin_px: u32,
    /// Seed of the fills.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Most clips (0: all).
    #[arg(long, default_value_t = 0)]
    max_clips: usize,
}

#[derive(clap::Args, Debug)]
struct ExportArgs {
    /// The dataset folder.
    dataset: PathBuf,
}

fn parse_shard(s: &str) -> anyhow::Result<(u32, u32)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s:?}: expected I/N, e.g. 0/4"))?;
    let (i, n): (u32, u32) = (
        i.trim()
            .parse()
            .with_context(|| format!("--shard {s:?}: I is not a number"))?,
        n.trim()
            .parse()
            .with_context(|| format!("--shard {s:?}: N is not a number"))?,
    );
    anyhow::ensure!(n >= 1 && i < n, "--shard {s}: need 0 ≤ I < N");
    Ok((i, n))
}

pub fn dataset(args: DatasetArgs) -> anyhow::Result<()> {
    match args.command {
        DatasetCommand::Build(a) => build(a),
        DatasetCommand::FromDrivelm(a) => from_drivelm(&a),
        DatasetCommand::Export(a) => {
            let n = rco::dataset::refresh_outputs(&a.dataset)
                .with_context(|| format!("exporting {}", a.dataset.display()))?;
            println!("{}", serde_json::json!({ "clips": n }));
            Ok(())
        }
    }
}

fn build(a: BuildArgs) -> anyhow::Result<()> {
    let (shard, shards) = parse_shard(&a.shard)?;
    anyhow::ensure!(a.jobs >= 1, "--jobs must be at least 1");
    let routes = if a.routes.is_empty() {
        BUILTIN_ROUTES
            .iter()
            .map(|(id, _)| (*id).to_owned())
            .collect()
    } else {
        a.routes.clone()
    };
    // This shard's share of the clips.
    let share =
        a.clips / shards as usize + usize::from((shard as usize) < a.clips % shards as usize);
    let config = BuildConfig {
        out: a.out.clone(),
        clips: share,
        jobs: a.jobs,
        shard: (shard, shards),
        max_episodes: a.max_episodes.unwrap_or(share as u64 * 2 + 16),
        settings: BuildSettings {
            seed: a.seed,
            routes,
            render: a.render.config(),
            max_episode_s: a.max_episode_s,
            per_episode_cap: a.per_episode_cap,
            min_gap_s: a.min_gap_s,
            shards,
        },
    };
    let report = rco::dataset::build(&config, &|line| eprintln!("rco dataset: {line}"))
        .with_context(|| format!("building the dataset in {}", a.out.display()))?;
    eprintln!(
        "rco dataset: {} clips in {} ({} episodes, {} driven now, {:.0} s game time in {:.0} s){}",
        report.clips,
        a.out.display(),
        report.episodes,
        report.episodes_driven,
        report.game_time_s,
        report.wall_s,
        if report.complete {
            ""
        } else {
            "; some cells are short of their quota"
        }
    );
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

fn from_drivelm(a: &FromDrivelmArgs) -> anyhow::Result<()> {
    let config = DrivelmConfig {
        src: a.src.clone(),
        out: a.out.clone(),
        frame_step: a.frame_step,
        camera: CarlaCamera {
            width: a.camera_width,
            height: a.camera_height,
            fov_deg: a.camera_fov_deg,
            ..CarlaCamera::default()
        },
        margin_px: a.margin_px,
        seed: a.seed,
        max_clips: a.max_clips,
    };
    let report = rco::dataset::from_drivelm(&config, &|line| eprintln!("rco dataset: {line}"))
        .with_context(|| format!("converting {} into {}", a.src.display(), a.out.display()))?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

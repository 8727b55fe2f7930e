//! `rco suite`: the paper's experiments as suites of episodes — `schema`, `list`, `episodes`,
//! `run` (resumable, sharded, N workers), `report` (the tables), `slurm` (an sbatch array
//! script) and `merge` (shard folders into one). The work is `rco::suite`'s; this is the
//! command line's edge.

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Subcommand;

use rco::suite::{self, ResultsDir, RunOptions, Shard, Suite};

use crate::interrupt::Interrupts;

#[derive(clap::Args, Debug)]
pub struct SuiteArgs {
    #[command(subcommand)]
    command: SuiteCommand,
}

#[derive(Subcommand, Debug)]
enum SuiteCommand {
    /// Print the JSON schema of suite files.
    Schema,
    /// List the built-in suites with their episode counts.
    List,
    /// Print a suite's episodes (JSON lines: index, id, hash, expected cost), or one shard's.
    Episodes {
        /// A built-in suite or a suite .toml file.
        suite: String,
        /// Only this shard's episodes, `I/N`.
        #[arg(long)]
        shard: Option<String>,
    },
    /// Run a suite's episodes (or one shard's) into DIR; finished episodes are skipped.
    Run(RunArgs),
    /// Write DIR's tables (report.md, report.html, report.csv, report.json), charts and the
    /// leaderboard-shaped results.json, and print one.
    Report {
        /// The results folder of `rco suite run`.
        dir: PathBuf,
        /// What to print.
        #[arg(long, value_enum, default_value = "md")]
        format: Format,
    },
    /// Write an sbatch array script: one task per shard, then a report job after the array.
    Slurm(SlurmArgs),
    /// Write a Kubernetes Indexed Job manifest (JSON): one pod per shard, the shard from
    /// JOB_COMPLETION_INDEX, the results folder on a persistent volume claim.
    K8s(K8sArgs),
    /// Merge results folders of the same suite (shards run apart) into one; list what is
    /// missing.
    Merge {
        /// The folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The folder to merge into (default: the first).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Format {
    Md,
    Csv,
    Json,
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// A built-in suite (`rco suite list`) or a suite .toml file.
    suite: String,
    /// The results folder (shards may share one).
    #[arg(long)]
    out: PathBuf,
    /// This process's shard, `I/N` (default: SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT, or
    /// JOB_COMPLETION_INDEX with --shard-count, else the whole suite).
    #[arg(long)]
    shard: Option<String>,
    /// The number of shards when the index comes from JOB_COMPLETION_INDEX (Kubernetes).
    #[arg(long)]
    shard_count: Option<u32>,
    /// Episodes at once, each on its own thread with its own GL context; with more than one,
    /// each episode draws its cameras one after another (LP_NUM_THREADS is no longer set).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Run episodes whose record says they failed again.
    #[arg(long)]
    retry_failed: bool,
    /// Keep a Rerun recording per episode in DIR/recordings/<hash>.rrd: of every episode
    /// (all), of failed ones and ones with infractions (failures), or none; the report links
    /// them.
    #[arg(long, value_enum, default_value = "none")]
    record: Record,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Record {
    None,
    Failures,
    All,
}

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    /// A built-in suite or a suite .toml file.
    suite: String,
    /// The shared results folder.
    #[arg(long)]
    out: PathBuf,
    /// Array tasks (shards).
    #[arg(long)]
    shards: u32,
    /// Write the script here (default: stdout).
    #[arg(long)]
    emit: Option<PathBuf>,
    /// Episode workers per task.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// CPUs per task (default: 2 per worker).
    #[arg(long)]
    cpus_per_task: Option<u32>,
    /// Time limit of each task.
    #[arg(long, default_value = "24:00:00")]
    time: String,
    /// Slurm partition.
    #[arg(long)]
    partition: Option<String>,
    /// The rco binary on the nodes (default: this one).
    #[arg(long)]
    rco_bin: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct K8sArgs {
    /// A built-in suite, or a suite .toml file as the pods see it.
    suite: String,
    /// The results folder inside the pods (the claim is mounted there).
    #[arg(long)]
    out: String,
    /// Completions (shards).
    #[arg(long)]
    shards: u32,
    /// Pods at once (default: all).
    #[arg(long)]
    parallelism: Option<u32>,
    /// The container image with rco on its PATH.
    #[arg(long)]
    image: String,
    /// The persistent volume claim holding the results folder.
    #[arg(long, default_value = "rco-results")]
    claim: String,
    /// Episode workers per pod.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Write the manifest here (default: stdout).
    #[arg(long)]
    emit: Option<PathBuf>,
}

fn k8s(args: K8sArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.shards >= 1, "--shards must be at least 1");
    let (s, _) = load(&args.suite)?;
    let job = suite::k8s_job(&suite::K8sOptions {
        name: format!("rco-suite-{}", s.file.name),
        suite: args.suite.clone(),
        out: args.out.clone(),
        shards: args.shards,
        parallelism: args.parallelism.unwrap_or(args.shards),
        image: args.image.clone(),
        claim: args.claim.clone(),
        jobs: args.jobs.max(1),
        cpus: 2 * args.jobs.max(1) as u32,
    });
    let text = serde_json::to_string_pretty(&job)? + "\n";
    match &args.emit {
        Some(path) => rco::files::write_atomic(path, text.as_bytes())
            .with_context(|| format!("--emit {}", path.display()))?,
        None => print!("{text}"),
    }
    Ok(())
}

pub fn suite(args: SuiteArgs) -> anyhow::Result<()> {
    match args.command {
        SuiteCommand::Schema => {
            println!("{}", serde_json::to_string_pretty(&suite::schema())?);
            Ok(())
        }
        SuiteCommand::List => list(),
        SuiteCommand::Episodes { suite, shard } => episodes(&suite, shard.as_deref()),
        SuiteCommand::Run(a) => run(a),
        SuiteCommand::Report { dir, format } => report(&dir, format),
        SuiteCommand::Slurm(a) => slurm(a),
        SuiteCommand::K8s(a) => k8s(a),
        SuiteCommand::Merge { dirs, out } => {
            let into = out.unwrap_or_else(|| dirs[0].clone());
            let summary = suite::merge(&dirs, &into)?;
            println!("{}", serde_json::to_string_pretty(&summary)?);
            if !summary.missing.is_empty() {
                eprintln!(
                    "rco suite merge: {} of {} episodes have no record (the first: {})",
                    summary.missing.len(),
                    summary.episodes,
                    summary.missing[0]
                );
            }
            Ok(())
        }
    }
}

fn load(name: &str) -> anyhow::Result<(Suite, Vec<suite::Episode>)> {
    let s = Suite::load(name)?;
    let episodes = suite::expand(&s).with_context(|| format!("expanding suite {name}"))?;
    Ok((s, episodes))
}

fn list() -> anyhow::Result<()> {
    for (name, _) in suite::BUILTIN_SUITES {
        let (s, episodes) = load(name)?;
        println!(
            "{name:14} {:5} episodes  {}",
            episodes.len(),
            s.file.description
        );
    }
    Ok(())
}

fn episodes(name: &str, shard: Option<&str>) -> anyhow::Result<()> {
    let (_, episodes) = load(name)?;
    let shard = match shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    let costs: Vec<f64> = episodes.iter().map(suite::expected_cost).collect();
    let mut out = std::io::stdout().lock();
    for k in suite::partition(&costs, shard) {
        let e = &episodes[k];
        let line = serde_json::json!({
            "index": e.index, "id": e.id, "hash": e.hash, "expected_cost": costs[k],
        });
        writeln!(out, "{line}").context("writing stdout")?;
    }
    Ok(())
}

/// The shard from `--shard`, else Slurm's or Kubernetes' environment, else the whole suite.
fn shard_of(args: &RunArgs) -> anyhow::Result<Shard> {
    if let Some(s) = &args.shard {
        return Ok(Shard::parse(s)?);
    }
    let var = |name: &str| -> anyhow::Result<Option<u32>> {
        match std::env::var(name) {
            Ok(v) => {
                Ok(Some(v.trim().parse().with_context(|| {
                    format!("{name}={v:?} is not a number")
                })?))
            }
            Err(_) => Ok(None),
        }
    };
    if let (Some(i), Some(n)) = (var("SLURM_ARRAY_TASK_ID")?, var("SLURM_ARRAY_TASK_COUNT")?) {
        return Ok(Shard::new(i, n)?);
    }
    if let Some(i) = var("JOB_COMPLETION_INDEX")? {
        let n = args
            .shard_count
            .context("JOB_COMPLETION_INDEX is set: give the number of shards with --shard-count")?;
        return Ok(Shard::new(i, n)?);
    }
    Ok(Shard::ALL)
}

/// What the workers' llvmpipe runs with (`LP_NUM_THREADS`): the user's value, or none
/// (llvmpipe's own threads, one per core). It was set to 0 with several workers while their
/// draws could bin in parallel; since every GL call of the process takes one lock
/// (`render::egl_context`), 0 would rasterise under that lock too, and llvmpipe's own threads
/// rasterise outside it: `rco suite run S --jobs 2` (six 60-s episodes) took 163.7 and 146.2 s
/// with 0 against 134.9 and 110.3 s without, MuJoCo's renderer, and 69.6 and 76.3 s against
/// 60.4 and 61.9 s with the own renderer and levels of detail (alternated, AMD EPYC).
fn llvmpipe_threads() -> Option<String> {
    std::env::var("LP_NUM_THREADS").ok()
}

fn run(args: RunArgs) -> anyhow::Result<()> {
    let lp_num_threads = llvmpipe_threads();
    let shard = shard_of(&args)?;
    let (s, episodes) = load(&args.suite)?;
    let manifest = suite::Manifest::of(&s.file.name, &s.origin, &episodes);
    let dir = ResultsDir::prepare(&args.out, &manifest)?;
    let interrupts = Interrupts::install()?;
    let runner = suite::ClosedLoopRunner {
        interrupt: Some(interrupts.flag()),
        record: match args.record {
            Record::None => suite::RecordPolicy::None,
            Record::Failures => suite::RecordPolicy::Failures,
            Record::All => suite::RecordPolicy::All,
        },
        results: Some(args.out.clone()),
        // With several workers the cores are taken: an episode's cameras drawn at once (a
        // context and a thread each with MuJoCo's renderer) only compete with the other
        // workers (two `rco bench-loop` processes at once on two cores: 4.35× real time
        // summed against 5.38× drawn one after another). The renderer of its own draws at
        // once in one context whatever this says (`suite::RENDER_THREADS_OWN`).
        render_threads: if args.jobs > 1 { 1 } else { 0 },
    };
    eprintln!(
        "rco suite run {}: {} episodes, shard {}/{}, {} worker(s){}, into {}",
        s.file.name,
        episodes.len(),
        shard.index,
        shard.count,
        args.jobs.max(1),
        lp_num_threads
            .as_deref()
            .map(|v| format!(" (LP_NUM_THREADS={v})"))
            .unwrap_or_default(),
        args.out.display()
    );
    let options = RunOptions {
        shard,
        jobs: args.jobs,
        retry_failed: args.retry_failed,
    };
    // On a terminal one status line is rewritten (failures stay on their own lines); plain
    // lines otherwise.
    let tty = std::io::stderr().is_terminal();
    let progress = |line: &str| {
        let keep = line.contains("FAILED") || line.starts_with("interrupted");
        match (tty, keep) {
            (true, false) => eprint!("\r\x1b[K  {line}"),
            (true, true) => eprint!("\r\x1b[K  {line}\n"),
            (false, _) => eprintln!("  {line}"),
        }
    };
    let summary = suite::run_suite(&s.file.name, &episodes, &dir, &runner, options, &progress)?;
    if tty {
        eprintln!();
    }
    let mut printed = serde_json::to_value(&summary)?;
    printed["lp_num_threads"] = serde_json::json!(lp_num_threads);
    printed["render_threads"] = serde_json::json!(runner.render_threads);
    printed["render_threads_own"] = serde_json::json!(suite::RENDER_THREADS_OWN);
    println!("{}", serde_json::to_string_pretty(&printed)?);
    if let Some(code) = interrupts.exit_code() {
        eprintln!("rco suite run: interrupted; rerun the same command to go on");
        crate::interrupt::exit_after_interrupt(code);
    }
    Ok(())
}

fn report(dir: &Path, format: Format) -> anyhow::Result<()> {
    let results = ResultsDir::at(dir);
    let r = suite::report(&results)?;
    r.write(dir)?;
    suite::write_charts(&r, dir)?;
    r.write_html(dir)?;
    if let Some(manifest) = results.manifest()? {
        let file = suite::results_file(&manifest, &results.records()?);
        let text = rco::metrics::results::results_text(&file);
        let path = dir.join("results.json");
        rco::files::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("{}", path.display()))?;
    }
    match format {
        Format::Md => print!("{}", r.markdown()),
        Format::Csv => print!("{}", r.csv()),
        Format::Json => println!("{}", serde_json::to_string_pretty(&r)?),
    }
    Ok(())
}

fn absolute(path: &Path) -> anyhow::Result<String> {
    let p = std::path::absolute(path).with_context(|| format!("{}", path.display()))?;
    Ok(p.display().to_string())
}

fn slurm(args: SlurmArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.shards >= 1, "--shards must be at least 1");
    let (s, _) = load(&args.suite)?;
    let suite = if s.is_builtin() {
        args.suite.clone()
    } else {
        absolute(Path::new(&args.suite))?
    };
    let rco = match &args.rco_bin {
        Some(p) => absolute(p)?,
        None => std::env::current_exe()
            .context("finding this rco binary (give --rco-bin)")?
            .display()
            .to_string(),
    };
    let options = suite::SlurmOptions {
        suite,
        out: absolute(&args.out)?,
        shards: args.shards,
        rco,
        jobs: args.jobs.max(1),
        cpus_per_task: args.cpus_per_task.unwrap_or(2 * args.jobs.max(1) as u32),
        time: args.time,
        partition: args.partition,
    };
    let text = suite::slurm_script(&options);
    match &args.emit {
        Some(path) => {
            rco::files::write_atomic(path, text.as_bytes())
                .with_context(|| format!("--emit {}", path.display()))?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt as _;
                std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
                    .with_context(|| format!("--emit {}", path.display()))?;
            }
            eprintln!(
                "wrote {}; submit it with: bash {}",
                path.display(),
                path.display()
            );
        }
        None => print!("{text}"),
    }
    Ok(())
}

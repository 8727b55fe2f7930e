//! `rco suite`: the paper's experiments as one command. A suite file (TOML) names route sets,
//! agents, deficit settings, configurations (no deficit; deficit; deficit with LLM-RCO per
//! reasoner, ablation and step limit), seeds and run settings; it expands into a deterministic
//! list of episodes with stable ids and hashes; the episodes run in-process through
//! [`crate::closed_loop::run`], each finished one written as its own atomic result file, so a
//! rerun skips what is done and an interrupted episode is rerun; shards split the list
//! deterministically by expected cost; the report aggregates the results into the paper's
//! table (mean ± std over seeds, n − 1); the Slurm script runs one shard per array task.
//!
//! | file | owns |
//! |---|---|
//! | `file` | the suite file's shape (serde, JSON schema), its checks, the built-in suites |
//! | `expand` | episodes from a suite: order, ids, hashes, the `RunConfig` of each |
//! | `shard` | the deterministic partition of episodes by expected cost |
//! | `store` | the results folder: manifest, one record per episode, resume |
//! | `merge` | shard folders merged into one, mixed suites and versions refused |
//! | `runner` | running a shard's episodes with N workers, failures recorded |
//! | `report` | the tables' rows: Markdown, CSV, JSON |
//! | `tables` | a table as data (cells with links), as Markdown and as HTML |
//! | `html` | `report.html`: the same tables, inline CSS, the charts embedded |
//! | `step_limit` | the step-limit figure: ΔRC, ΔIS, ΔDS against the limit, table and chart |
//! | `leaderboard` | `results.json`: every episode's leaderboard record and the global record |
//! | `plots` | the report's charts: DS, speed-control shares, the step-limit Δs |
//! | `tally` | per-km figures of a row: infractions by kind, plans, LLM requests, tokens, cost |
//! | `slurm` | the sbatch array script |
//! | `k8s` | the Kubernetes Indexed Job manifest |
//!
//! What it does not own: the episode itself (`closed_loop`), scoring (`metrics`).

mod expand;
mod file;
mod html;
mod k8s;
mod leaderboard;
mod merge;
mod plots;
mod report;
mod runner;
mod shard;
mod slurm;
mod step_limit;
mod store;
mod tables;
mod tally;

pub use expand::{Episode, RcoChoice, expand};
pub use file::{
    BUILTIN_SUITES, Benchmark, Clock, Configuration, Deficits, Module, RouteSet, RunSettings,
    Suite, SuiteFile, schema,
};
pub use k8s::{K8sOptions, dns_label, k8s_job};
pub use leaderboard::results_file;
pub use merge::{MergeSummary, merge};
pub use plots::{CHARTS, write_charts};
pub use report::{Report, RouteRow, Row, Stat, report};
pub use runner::{
    ClosedLoopRunner, EpisodeRunner, Outcome, RENDER_THREADS_OWN, RecordPolicy, RunOptions,
    RunSummary, closed_loop_outcome, run_suite,
};
pub use shard::{Shard, expected_cost, partition};
pub use slurm::{SlurmOptions, slurm_script};
pub use step_limit::{StepDelta, StepRow, deltas as step_limit_deltas};
pub use store::{
    EpisodeRecord, Manifest, ManifestEntry, RecordOutcome, ResultsDir, is_failure, recording_path,
};
pub use tables::{Cell, Link, Table};
pub use tally::Usage;

/// The rco version every result is tagged with (results of another version are not mixed).
pub const RCO_VERSION: &str = env!("CARGO_PKG_VERSION");

/// What went wrong with a suite, its results folder or a shard.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The suite file could not be read.
    #[error("reading suite file {}: {source}", path.display())]
    Read {
        /// The path.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The suite file is not TOML of the suite's shape (the message names the key and line).
    #[error("suite {origin}: {message}")]
    Parse {
        /// The file or built-in suite.
        origin: String,
        /// What the parser said.
        message: String,
    },
    /// A value that does not fit (an empty list, a duplicate, a setting out of range).
    #[error("suite {origin}: {field}: {message}")]
    Invalid {
        /// The file or built-in suite.
        origin: String,
        /// The key.
        field: String,
        /// Why.
        message: String,
    },
    /// Neither a built-in suite nor a `.toml` file.
    #[error("unknown suite {name:?}: expected a .toml file or one of {known}")]
    Unknown {
        /// What was given.
        name: String,
        /// The built-in suites.
        known: String,
    },
    /// A route of the suite could not be read.
    #[error("suite {origin}: route {route}: {message}")]
    Route {
        /// The file or built-in suite.
        origin: String,
        /// The route as written.
        route: String,
        /// Why.
        message: String,
    },
    /// `--shard I/N` out of range.
    #[error("shard {index}/{count}: need 0 ≤ I < N and N ≥ 1")]
    Shard {
        /// I.
        index: u32,
        /// N.
        count: u32,
    },
    /// The results folder holds another suite or another rco version.
    #[error(
        "{}: holds results of suite {found} (rco {found_version}), not of suite {expected} \
         (rco {expected_version}); use another --out folder",
        dir.display()
    )]
    Mixed {
        /// The folder.
        dir: std::path::PathBuf,
        /// The suite found there.
        found: String,
        /// Its rco version.
        found_version: String,
        /// The suite being run.
        expected: String,
        /// This rco's version.
        expected_version: String,
    },
    /// A results file could not be read or is not a result.
    #[error("{}: {message}", path.display())]
    Results {
        /// The file or folder.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// A chart could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

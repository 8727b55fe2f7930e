//! Running a shard of a suite: the episodes of the shard without a record are handed to N
//! workers in order (each episode builds its own world and headless GL context on its
//! worker's thread); each outcome is written as the episode's record as soon as it is known.
//! A failure to start, a fault or a panic is that episode's failed record, never the suite's
//! end; an interrupted episode (SIGINT/SIGTERM) writes nothing, so a rerun runs it again, and
//! no further episodes start. The runner behind the trait is the closed loop; tests give a
//! scripted one. With `--record`, the closed loop saves each episode's Rerun recording as
//! `recordings/<hash>.rrd` in the results folder and keeps all of them, or only those of
//! failed episodes and episodes with infractions ([`super::is_failure`]).

use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::Serialize;

use super::expand::Episode;
use super::shard::{Shard, expected_cost, partition};
use super::store::{EpisodeRecord, RecordOutcome, ResultsDir};
use super::{RCO_VERSION, SuiteError};
use crate::closed_loop::RunResult;
use crate::metrics::monitor::EndReason;

/// What running an episode gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Scored: the result as `rco run --json` prints it.
    Finished(serde_json::Value),
    /// It could not start or broke: why.
    Failed(String),
    /// Stopped from outside before its end: not recorded, run again next time.
    Interrupted,
}

/// Runs one episode.
pub trait EpisodeRunner: Sync {
    /// Runs `episode` to its end.
    fn run(&self, episode: &Episode) -> Outcome;
}

/// Which episodes keep their Rerun recording (`rco suite run --record`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordPolicy {
    /// None is recorded.
    #[default]
    None,
    /// Every episode is recorded; the recording is kept when the episode failed or had an
    /// infraction (a route timeout aside).
    Failures,
    /// Every episode's recording is kept.
    All,
}

impl RecordPolicy {
    /// Whether an episode's recording stays, by its outcome.
    pub fn keeps(self, outcome: &Outcome) -> bool {
        match (self, outcome) {
            (Self::None, _) | (_, Outcome::Interrupted) => false,
            (Self::All, _) => true,
            (Self::Failures, Outcome::Failed(_)) => true,
            (Self::Failures, Outcome::Finished(v)) => {
                super::store::is_failure(RecordOutcome::Finished, Some(v))
            }
        }
    }
}

/// `RunConfig::render_threads` for an episode with the renderer of its own: its cameras drawn
/// at once. It draws them all in one GL context on one thread (`render::parallel`), so this
/// takes no core from the other workers: the six-episode suite of `docs/closed-loop.md` with
/// `--jobs 2` and `renderer = "own"`, `lod_px = 0.5` took 69.5–72.5 s one camera after another
/// against 59.0–61.0 s at once (alternated, AMD EPYC, 2 cores).
pub const RENDER_THREADS_OWN: usize = 0;

/// The closed loop (`rco::closed_loop::run`), with the command line's interrupt flag.
#[derive(Debug, Clone, Default)]
pub struct ClosedLoopRunner {
    /// Set by SIGINT/SIGTERM: the running episodes stop after their tick.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Which recordings to keep.
    pub record: RecordPolicy,
    /// The results folder the recordings go into (`recordings/<hash>.rrd`); none: no
    /// recordings whatever the policy.
    pub results: Option<std::path::PathBuf>,
    /// Each episode's `RunConfig::render_threads` with MuJoCo's renderer (0: its cameras
    /// drawn at once). An episode with the renderer of its own always draws its cameras at
    /// once ([`RENDER_THREADS_OWN`]).
    pub render_threads: usize,
}

impl EpisodeRunner for ClosedLoopRunner {
    fn run(&self, episode: &Episode) -> Outcome {
        let mut config = match episode.run_config() {
            Ok(c) => c,
            Err(e) => return Outcome::Failed(e.to_string()),
        };
        config.interrupt = self.interrupt.clone();
        config.render_threads = if config.render.renderer.draws_cameras_in_one_context() {
            RENDER_THREADS_OWN
        } else {
            self.render_threads
        };
        let recording = match (&self.results, self.record) {
            (Some(root), RecordPolicy::Failures | RecordPolicy::All) => {
                let path = root.join(super::store::recording_path(&episode.hash));
                if let Some(dir) = path.parent()
                    && let Err(e) = std::fs::create_dir_all(dir)
                {
                    return Outcome::Failed(format!("creating {}: {e}", dir.display()));
                }
                config.record.path = Some(path.clone());
                Some(path)
            }
            _ => None,
        };
        let outcome = match crate::closed_loop::run(&config, |_, _, _| {}) {
            Ok(result) => closed_loop_outcome(&result),
            Err(e) => Outcome::Failed(error_chain(&e)),
        };
        if let Some(path) = recording
            && !self.record.keeps(&outcome)
            && let Err(e) = std::fs::remove_file(&path)
            && e.kind() != std::io::ErrorKind::NotFound
        {
            log::warn!("{}: not removed: {e}", path.display());
        }
        outcome
    }
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// A finished episode's outcome: its result without LLM-RCO's per-tick trace, with its
/// leaderboard record and sensor icons under `leaderboard`; an interrupted one is
/// [`Outcome::Interrupted`].
pub fn closed_loop_outcome(result: &RunResult) -> Outcome {
    if result.end_reason == EndReason::Interrupted {
        return Outcome::Interrupted;
    }
    match serde_json::to_value(result) {
        Ok(mut value) => {
            if let Some(rco) = value.get_mut("rco").and_then(|r| r.as_object_mut()) {
                rco.remove("trace");
            }
            // The leaderboard's record of the route, for the suite's merged results file.
            if let (Some(record), Some(map)) = (&result.record, value.as_object_mut()) {
                map.insert(
                    "leaderboard".into(),
                    serde_json::json!({
                        "record": record.leaderboard(0),
                        "sensors": record.sensors,
                    }),
                );
            }
            Outcome::Finished(value)
        }
        Err(e) => Outcome::Failed(format!("the result does not serialise: {e}")),
    }
}

/// What a run of a shard did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunSummary {
    /// Episodes in the suite.
    pub episodes: usize,
    /// Episodes in this shard.
    pub in_shard: usize,
    /// Skipped: already recorded.
    pub skipped: usize,
    /// Run and finished now.
    pub finished: usize,
    /// Run and failed now.
    pub failed: usize,
    /// Whether the run was interrupted (episodes left to run).
    pub interrupted: bool,
    /// Wall time (s).
    pub wall_s: f64,
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".into()
    }
}

/// How a shard runs.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Which part of the suite.
    pub shard: Shard,
    /// Episodes at once (each on its own thread).
    pub jobs: usize,
    /// Run episodes with a failed record again.
    pub retry_failed: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            shard: Shard::ALL,
            jobs: 1,
            retry_failed: false,
        }
    }
}

/// Runs the shard of `episodes` (the suite `suite`'s) that `options` names into `dir`;
/// `progress` is told a line per episode done.
///
/// # Errors
/// [`SuiteError`] when the folder cannot be read or a record cannot be written (the
/// episodes running then finish, no new ones start).
pub fn run_suite(
    suite: &str,
    episodes: &[Episode],
    dir: &ResultsDir,
    runner: &dyn EpisodeRunner,
    options: RunOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<RunSummary, SuiteError> {
    let wall = Instant::now();
    let costs: Vec<f64> = episodes.iter().map(expected_cost).collect();
    let mine = partition(&costs, options.shard);
    let done = dir.done()?;
    let needs_run = |e: &&Episode| match done.get(&e.hash) {
        None => true,
        Some(RecordOutcome::Finished) => false,
        Some(RecordOutcome::Failed) => options.retry_failed,
    };
    let todo: Vec<&Episode> = mine
        .iter()
        .map(|&k| &episodes[k])
        .filter(needs_run)
        .collect();
    let summary = Mutex::new(RunSummary {
        episodes: episodes.len(),
        in_shard: mine.len(),
        skipped: mine.len() - todo.len(),
        ..Default::default()
    });
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let first_error: Mutex<Option<SuiteError>> = Mutex::new(None);
    let worker = || {
        loop {
            let k = next.fetch_add(1, Ordering::SeqCst);
            if k >= todo.len() || stop.load(Ordering::SeqCst) {
                break;
            }
            let e = todo[k];
            let start = Instant::now();
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| runner.run(e)))
                .unwrap_or_else(|p| Outcome::Failed(format!("panicked: {}", panic_text(&*p))));
            let wall_s = start.elapsed().as_secs_f64();
            let (outcome, error, result) = match outcome {
                Outcome::Interrupted => {
                    stop.store(true, Ordering::SeqCst);
                    if let Ok(mut s) = summary.lock() {
                        s.interrupted = true;
                    }
                    progress(&format!("interrupted: {} (runs again next time)", e.id));
                    break;
                }
                Outcome::Finished(v) => (RecordOutcome::Finished, None, Some(v)),
                Outcome::Failed(m) => (RecordOutcome::Failed, Some(m), None),
            };
            let record = EpisodeRecord {
                suite: suite.to_owned(),
                rco_version: RCO_VERSION.to_owned(),
                episode: e.clone(),
                outcome,
                error: error.clone(),
                result,
                wall_s,
            };
            if let Err(err) = dir.write(&record) {
                stop.store(true, Ordering::SeqCst);
                if let Ok(mut f) = first_error.lock() {
                    f.get_or_insert(err);
                }
                break;
            }
            let line = match summary.lock() {
                Ok(mut s) => {
                    match outcome {
                        RecordOutcome::Finished => s.finished += 1,
                        RecordOutcome::Failed => s.failed += 1,
                    }
                    let ran = s.finished + s.failed;
                    let left = todo.len().saturating_sub(ran);
                    let eta_s = wall.elapsed().as_secs_f64() / ran as f64 * left as f64;
                    format!(
                        "[{ran}/{}] {} {} in {wall_s:.1} s; {} failed; ETA {eta_s:.0} s{}",
                        todo.len(),
                        e.id,
                        if error.is_some() { "FAILED" } else { "done" },
                        s.failed,
                        error
                            .as_deref()
                            .map(|m| format!(" ({m})"))
                            .unwrap_or_default()
                    )
                }
                Err(_) => format!("{} recorded", e.id),
            };
            progress(&line);
        }
    };
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.max(1) {
            scope.spawn(worker);
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut s = summary.into_inner().unwrap_or_default();
    s.wall_s = wall.elapsed().as_secs_f64();
    Ok(s)
}

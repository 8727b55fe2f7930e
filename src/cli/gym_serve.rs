//! `rco gym-serve`'s flags and its episode: one episode driven from the other end of a pair
//! of byte streams (the protocol of [`crate::closed_loop::remote_agent`]). The binary serves
//! it over stdin/stdout to `rco.Env`'s subprocess; the Python extension over an in-process
//! pipe, on a thread of the user's Python process.

use std::io::{BufRead, Write};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use anyhow::Context as _;

use super::RunArgs;
use crate::closed_loop::SharedSink;
use crate::closed_loop::remote_agent::{RemoteAgent, RunningScore, send_end};

/// `rco gym-serve`'s flags: `rco run`'s, and whether the privileged sensors are sent.
#[derive(clap::Args, Debug)]
pub struct GymServeArgs {
    /// Also send each camera's depth and segmentation (privileged; `rco.Env(privileged=True)`).
    #[arg(long)]
    pub privileged_sensors: bool,
    /// The episode.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the episode these flags describe, reading actions from `input` and writing
/// observations to `output`; the end (`{"op": "end", "result": …}`) goes to `end`, a second
/// handle on the same stream, after the episode has let go of `output`.
///
/// # Errors
/// Bad flags (before anything is sent) and episodes that cannot run. An environment that has
/// gone away is not an error: the episode is scored as interrupted and no one is told.
pub fn serve<R, W, E>(args: GymServeArgs, input: R, output: W, mut end: E) -> anyhow::Result<()>
where
    R: BufRead + 'static,
    W: Write + 'static,
    E: Write,
{
    let mut config = args.run.config()?;
    anyhow::ensure!(
        config.python_agent.is_none(),
        "gym-serve is driven by its environment, not by --agent python:…"
    );
    let stop = Arc::new(AtomicBool::new(false));
    let score = Arc::new(Mutex::new(RunningScore::default()));
    config.interrupt = Some(stop.clone());
    config.observer = Some(SharedSink(score.clone()));
    let agent = RemoteAgent::new(input, output, score, stop)
        .with_privileged_sensors(args.privileged_sensors);
    // The agent goes into the episode (the episode tells it the route's global plan).
    let result = crate::closed_loop::run_with_agent(&config, Box::new(agent), "gym", |_, _, _| {})
        .with_context(|| format!("running route {}", config.route))?;
    if let Err(e) = send_end(&mut end, &result, args.privileged_sensors) {
        log::info!("gym-serve: the environment is gone ({e})");
    }
    Ok(())
}

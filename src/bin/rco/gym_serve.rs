//! `rco gym-serve`: one episode driven from the other end of stdin/stdout, the server side of
//! the Python package's Gymnasium environment (`python/rco/`). It takes `rco run`'s flags;
//! stdout carries the protocol only (observations, then the end with the result).

use std::io::{BufReader, BufWriter};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use anyhow::Context as _;

use rco::closed_loop::SharedSink;
use rco::closed_loop::remote_agent::{RemoteAgent, RunningScore, send_end};

use crate::run::RunArgs;

#[derive(clap::Args, Debug)]
pub struct GymServeArgs {
    /// Also send each camera's depth and segmentation (privileged; `rco.Env(privileged=True)`).
    #[arg(long)]
    privileged_sensors: bool,
    #[command(flatten)]
    run: RunArgs,
}

pub fn gym_serve(args: GymServeArgs) -> anyhow::Result<()> {
    let mut config = args.run.config()?;
    anyhow::ensure!(
        config.python_agent.is_none(),
        "gym-serve is driven by its environment, not by --agent python:…"
    );
    let stop = Arc::new(AtomicBool::new(false));
    let score = Arc::new(Mutex::new(RunningScore::default()));
    config.interrupt = Some(stop.clone());
    config.observer = Some(SharedSink(score.clone()));
    let agent = RemoteAgent::new(
        BufReader::new(std::io::stdin()),
        BufWriter::new(std::io::stdout()),
        score,
        stop,
    )
    .with_privileged_sensors(args.privileged_sensors);
    // The agent goes into the episode (the episode tells it the route's global plan); the end
    // goes out on a second handle to stdout.
    let result = rco::closed_loop::run_with_agent(&config, Box::new(agent), "gym", |_, _, _| {})
        .with_context(|| format!("running route {}", config.route))?;
    // The environment may have gone (closed): then there is no one to tell.
    let mut out = BufWriter::new(std::io::stdout());
    if let Err(e) = send_end(&mut out, &result, args.privileged_sensors) {
        log::info!("gym-serve: the environment is gone ({e})");
    }
    Ok(())
}

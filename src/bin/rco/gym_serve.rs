//! `rco gym-serve`: one episode driven from the other end of stdin/stdout, the server side of
//! the Python package's Gymnasium environment (`python/rco/`). It takes `rco run`'s flags;
//! stdout carries the protocol only (observations, then the end with the result).

use std::io::{BufReader, BufWriter};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use anyhow::Context as _;

use rco::closed_loop::SharedSink;
use rco::closed_loop::remote_agent::{RemoteAgent, RunningScore};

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
    // The leaderboard's global plan of the route, for agents written for it (rco.leaderboard).
    let (route, _) = rco::route::Route::load(&config.route)
        .with_context(|| format!("loading route {}", config.route))?;
    let plan = rco::agent::python::plan::global_plan(&route.plan);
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
    .with_privileged_sensors(args.privileged_sensors)
    .with_global_plan(&plan);
    // The agent goes into the episode; the end goes out on a second handle to stdout.
    let result = rco::closed_loop::run_with_agent(&config, Box::new(agent), "gym", |_, _, _| {})
        .with_context(|| format!("running route {}", config.route))?;
    let mut out = RemoteAgent::new(
        std::io::empty(),
        BufWriter::new(std::io::stdout()),
        Arc::default(),
        Arc::default(),
    )
    .with_privileged_sensors(args.privileged_sensors);
    // The environment may have gone (closed): then there is no one to tell.
    if let Err(e) = out.send_end(&result) {
        log::info!("gym-serve: the environment is gone ({e})");
    }
    Ok(())
}

//! The `rco` command line: the binary edge, where errors become messages (anyhow). One file per
//! subcommand, named like it; `args` holds the shape of the command line and the argument
//! groups the subcommands share.

mod args;
mod bench_loop;
mod bench_sim;
mod bench_traffic;
mod dataset;
mod dynamics;
mod eval_vlm;
mod export_mjcf;
mod gym_serve;
mod interrupt;
mod make_route;
mod render;
mod routes;
mod run;
mod schemas;
mod suite;
mod towns;
mod track;

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    // Before any thread starts: the allocator's settings are global.
    let freed = rco::memory::keep_freed_memory();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    log::debug!("freed memory: {freed:?}");
    rco::sim::mujoco_log::install();
    match args::Cli::parse().command.dispatch() {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of standard output went away (`rco suite episodes S | head`): what it
        // read was written whole, so this ends quietly, as Unix tools do.
        Err(e) if stdout_closed(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e:?}");
            ExitCode::FAILURE
        }
    }
}

/// Whether `e` comes from writing to a pipe whose reader has closed it.
fn stdout_closed(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

//! The command line's shape: the subcommands, each with its arguments in its own handler file.
//! The argument groups several of them share (an episode's flags, LLM-RCO's, the cameras')
//! live in the library's [`rco::cli`], where the Python extension parses them too.

use clap::{Parser, Subcommand};

use crate::{
    bench_loop, bench_sim, bench_traffic, dataset, dynamics, eval_vlm, export_mjcf, gym_serve,
    make_route, render, routes, run, schemas, suite, towns, track,
};

#[derive(Parser, Debug)]
#[command(name = "rco", version, about = "LLM-RCO driving testbed in MuJoCo")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The closed loop: an agent drives a route from its cameras, with an optional perception
    /// deficit, scored like the CARLA Leaderboard 1.0.
    Run(Box<rco::cli::RunArgs>),
    /// The foundation's drive: the sedan laps the test track with privileged lane following.
    Track(track::TrackArgs),
    /// Characterise the sedan by driving it in MuJoCo (0-100, braking, turning, top speed).
    Dynamics(dynamics::DynamicsArgs),
    /// Render the three cameras: RGB, segmentation, depth and the visible objects.
    Render(render::RenderCommandArgs),
    /// Physics and rendering throughput, with ratios to real time.
    BenchSim(bench_sim::BenchSimArgs),
    /// Run a town's traffic with the ego parked away; count actor collisions and time the updates.
    BenchTraffic(bench_traffic::BenchTrafficArgs),
    /// Closed-loop throughput: an agent drives a route for a while with its cameras; ticks per
    /// second, the ratio to real time and where the time goes (JSON).
    BenchLoop(bench_loop::BenchLoopArgs),
    /// Print the JSON schemas of the reasoner requests and replies.
    Schemas,
    /// List the built-in towns with their size and contents.
    Towns(towns::TownsArgs),
    /// List the routes (all built in, validated against their towns).
    Routes(routes::RoutesArgs),
    /// Generate a route file: a seeded walk over a town's lane graph with scenarios placed
    /// where the route can stage them.
    MakeRoute(make_route::MakeRouteArgs),
    /// Write a world's MJCF (with the files it includes beside it) for stock MuJoCo tools.
    ExportMjcf(export_mjcf::ExportMjcfArgs),
    /// DriveLM-Deficit-style datasets: build by driving the expert, convert DriveLM-CARLA.
    Dataset(dataset::DatasetArgs),
    /// Ask a vision-language model (or the rules reasoner) the three questions of every clip
    /// of a dataset; accuracy per class and strategy, confusion matrices, cost.
    EvalVlm(eval_vlm::EvalVlmArgs),
    /// Suites of episodes (routes × agents × deficits × configurations × seeds): run them
    /// resumably, sharded or on Slurm, and make the paper's tables.
    Suite(suite::SuiteArgs),
    /// One episode driven over stdin/stdout by the Python package's Gymnasium environment
    /// (`rco.Env`); takes `rco run`'s flags.
    GymServe(Box<rco::cli::GymServeArgs>),
}

impl Command {
    /// Runs the subcommand.
    pub fn dispatch(self) -> anyhow::Result<()> {
        match self {
            Self::Run(a) => run::run(*a),
            Self::Track(a) => track::track(a),
            Self::Dynamics(a) => dynamics::dynamics(&a),
            Self::Render(a) => render::render(a),
            Self::BenchSim(a) => bench_sim::bench_sim(&a),
            Self::BenchTraffic(a) => bench_traffic::bench_traffic(&a),
            Self::BenchLoop(a) => bench_loop::bench_loop(a),
            Self::Schemas => schemas::schemas(),
            Self::Towns(a) => towns::towns(&a),
            Self::Routes(a) => routes::routes(&a),
            Self::MakeRoute(a) => make_route::make_route(&a),
            Self::ExportMjcf(a) => export_mjcf::export_mjcf(&a),
            Self::Dataset(a) => dataset::dataset(a),
            Self::EvalVlm(a) => eval_vlm::eval_vlm(a),
            Self::Suite(a) => suite::suite(a),
            Self::GymServe(a) => gym_serve::gym_serve(*a),
        }
    }
}

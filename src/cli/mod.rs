//! The command-line flags that describe an episode, as `clap` argument groups: `rco run`'s
//! ([`RunArgs`]), LLM-RCO's ([`RcoArgs`]), the cameras' ([`RenderArgs`]) and `rco gym-serve`'s
//! ([`GymServeArgs`]). They live in the library so that the `rco` binary and the Python
//! extension (`python/native/`) parse the same flags into the same
//! [`RunConfig`](crate::closed_loop::RunConfig); like the binary, this edge reports errors with `anyhow`.

mod gym_serve;
mod rco_args;
mod render_args;
mod run_args;

pub use gym_serve::{GymServeArgs, serve};
pub use rco_args::{RcoArgs, Switch};
pub use render_args::{RenderArgs, RenderThreadsArgs};
pub use run_args::{Clock, RunArgs};

/// Whether `RCO_TRACE` asks for every decision on stderr.
pub fn trace_from_env() -> bool {
    std::env::var_os("RCO_TRACE").is_some()
}

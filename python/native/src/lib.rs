//! `rco._native`: one episode of rco's closed loop on a thread of the Python process, driven
//! from Python over two in-process pipes with `rco gym-serve`'s protocol
//! (`rco::closed_loop::remote_agent`). The flags are `rco gym-serve`'s, parsed by the same
//! code (`rco::cli`), so an episode started here is the one `rco gym-serve` would run: the
//! same configuration, the same loop, the same result and digest. `rco.Env` reads and writes
//! the pipes exactly as it does a subprocess's stdout and stdin.
//!
//! The episode's thread never touches Python objects and Python never waits for it with the
//! GIL held: blocking pipe reads release the GIL, and [`Episode::join`] does too.

use std::io::{BufReader, BufWriter};
use std::os::fd::{IntoRawFd, RawFd};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use clap::Parser as _;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTimeoutError, PyValueError};
use pyo3::prelude::*;

/// `rco gym-serve`'s command line, without the program name.
#[derive(clap::Parser, Debug)]
#[command(name = "rco gym-serve", no_binary_name = true)]
struct ServeCommand {
    #[command(flatten)]
    args: rco::cli::GymServeArgs,
}

/// What the episode's thread ends with: nothing, or why it could not run.
type Outcome = Result<(), String>;

/// A running episode: its thread, and the pipe ends Python reads and writes until it takes
/// them.
#[pyclass(module = "rco._native")]
struct Episode {
    thread: Option<JoinHandle<Outcome>>,
    fds: Option<(RawFd, RawFd)>,
}

#[pymethods]
impl Episode {
    /// The pipe ends for Python, once: `(observations, actions)` as file descriptors to read
    /// and to write; the caller owns them (`os.fdopen`).
    fn take_fds(&mut self) -> PyResult<(RawFd, RawFd)> {
        self.fds
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("the pipe ends were already taken"))
    }

    /// Waits for the episode's thread to end, at most `timeout_s` seconds (forever when
    /// `None`), without holding the GIL. Returns `None` when the episode ran, else why it
    /// could not (bad flags, a route that does not load, a panic).
    ///
    /// # Errors
    /// `TimeoutError` when the thread is still running after `timeout_s`.
    #[pyo3(signature = (timeout_s=None))]
    fn join(&mut self, py: Python<'_>, timeout_s: Option<f64>) -> PyResult<Option<String>> {
        let Some(thread) = self.thread.take() else {
            return Ok(None);
        };
        let deadline = timeout_s.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
        let finished = py.detach(|| {
            while !thread.is_finished() {
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    return false;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            true
        });
        if !finished {
            self.thread = Some(thread);
            return Err(PyTimeoutError::new_err("the episode is still running"));
        }
        Ok(match thread.join() {
            Ok(Ok(())) => None,
            Ok(Err(why)) => Some(why),
            Err(panic) => Some(format!("the episode panicked: {}", panic_text(&*panic))),
        })
    }
}

impl Drop for Episode {
    fn drop(&mut self) {
        // Pipe ends never taken are closed here, which ends the episode after its tick.
        if let Some((observations, actions)) = self.fds.take() {
            // SAFETY: the descriptors came from `into_raw_fd` and were never handed out.
            unsafe {
                drop(<std::io::PipeReader as std::os::fd::FromRawFd>::from_raw_fd(observations));
                drop(<std::io::PipeWriter as std::os::fd::FromRawFd>::from_raw_fd(actions));
            }
        }
    }
}

fn panic_text(panic: &(dyn std::any::Any + Send)) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("no message")
}

/// Starts one episode with `rco gym-serve`'s flags (`argv`, without `rco gym-serve`).
///
/// # Errors
/// `ValueError` for flags `rco gym-serve` would refuse (with clap's message), `OSError` when
/// the pipes or the thread cannot be made.
#[pyfunction]
fn serve(argv: Vec<String>) -> PyResult<Episode> {
    let command =
        ServeCommand::try_parse_from(argv).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let os = |e: std::io::Error| PyOSError::new_err(e.to_string());
    let (observations_in, observations_out) = std::io::pipe().map_err(os)?;
    let (actions_in, actions_out) = std::io::pipe().map_err(os)?;
    let end = observations_out.try_clone().map_err(os)?;
    let thread = std::thread::Builder::new()
        .name("rco-episode".into())
        .spawn(move || {
            rco::cli::serve(
                command.args,
                BufReader::new(actions_in),
                BufWriter::new(observations_out),
                BufWriter::new(end),
            )
            .map_err(|e| format!("{e:#}"))
        })
        .map_err(os)?;
    Ok(Episode {
        thread: Some(thread),
        fds: Some((observations_in.into_raw_fd(), actions_out.into_raw_fd())),
    })
}

/// The module: [`serve`] and the [`Episode`] it returns.
#[pymodule]
#[pyo3(name = "_native")]
fn native_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // MuJoCo's messages into `log`, before any thread loads a model.
    rco::sim::mujoco_log::install();
    m.add_function(wrap_pyfunction!(serve, m)?)?;
    m.add_class::<Episode>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

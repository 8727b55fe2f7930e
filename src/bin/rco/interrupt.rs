//! SIGINT and SIGTERM during `rco run`: the first asks the episode to stop after the current
//! control tick (it is then scored as interrupted, printed, and its files written and closed);
//! a second ends the process at once with the shell's code for the signal (130 or 143).
//!
//! Once the interrupted command has written its files, it ends with a bare `_exit`
//! ([`exit_after_interrupt`]): the C libraries' exit-time teardown (Mesa's, MuJoCo's) is
//! skipped. An interrupted `rco suite run` once aborted there on CI with a heap corruption
//! ("corrupted size vs. prev_size in fastbins") after all its results were written, so the
//! shell saw a crash instead of 130; two interrupted runs under valgrind showed no invalid
//! access of rco's own.

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context as _;
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;

/// The installed handlers: the stop flag the episode watches and the signal that set it.
#[derive(Debug)]
pub struct Interrupts {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Interrupts {
    /// Installs the handlers for SIGINT and SIGTERM.
    ///
    /// # Errors
    /// When a handler cannot be registered.
    pub fn install() -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicUsize::new(0));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it runs first: with the flag already set (a second
            // signal), the process ends here.
            flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop))
                .context("installing the signal handlers")?;
            flag::register_usize(sig, Arc::clone(&signal), sig as usize)
                .context("installing the signal handlers")?;
            flag::register(sig, Arc::clone(&stop)).context("installing the signal handlers")?;
        }
        Ok(Self { stop, signal })
    }

    /// The flag the episode watches.
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// The exit code for the signal that stopped the episode (128 + its number), if one did.
    pub fn exit_code(&self) -> Option<i32> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            s => Some(128 + i32::try_from(s).unwrap_or(0)),
        }
    }
}

/// Ends the process with `code` after an interrupt, once the command's files are written:
/// stdout and stderr are flushed, then `_exit` (async-signal-safe, no exit-time handlers).
pub fn exit_after_interrupt(code: i32) -> ! {
    // Nothing is left to report a failed flush to.
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    signal_hook::low_level::exit(code)
}

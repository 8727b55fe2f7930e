//! Routes MuJoCo's warnings and errors into the `log` crate, once per process, so that a
//! MuJoCo message appears with context instead of on raw stderr. MuJoCo still ends the
//! process after an error message (its C API cannot return); rco validates inputs before
//! calling MuJoCo so that such errors stay rare, and loading errors come back as values.

use std::sync::Once;

static INSTALLED: Once = Once::new();

/// Installs the hook. Safe to call many times; the first call must happen before any other
/// thread uses MuJoCo, which rco guarantees by calling it at the start of `main` and of every
/// constructor that loads a model.
pub fn install() {
    INSTALLED.call_once(|| {
        // SAFETY: `Once` serialises the call; rco calls it before it starts threads that use
        // MuJoCo (model loading is the first MuJoCo call on every path).
        unsafe { mujoco_rs::prelude::install_logging_hook() };
    });
}

//! Python for the tests of `rco.Env`: the test venv's interpreter with Gymnasium, and a
//! script run with the repository's package on its path.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The test venv's Python with gymnasium (`scripts/provision-python`); none outside CI when
/// it is not there.
pub fn python_with_gymnasium() -> Option<PathBuf> {
    let p = std::env::var_os("RCO_PYTHON").map_or_else(
        || {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/.cache/pyenv/bin/python"
            ))
        },
        PathBuf::from,
    );
    let ok = Command::new(&p)
        .args(["-c", "import gymnasium, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "no Python with gymnasium under CI: run scripts/test"
        );
        eprintln!("skipped: no Python with gymnasium");
        return None;
    }
    Some(p)
}

/// Runs `code` with `python/` on the path, the tests' `rco` binary as `RCO_BIN` and `env`
/// besides; it must succeed, and its last line of output is read as JSON.
pub fn python_script_with(py: &Path, code: &str, env: &[(&str, &Path)]) -> Value {
    let repo = env!("CARGO_MANIFEST_DIR");
    let mut command = Command::new(py);
    command
        .arg("-c")
        .arg(code)
        .env("PYTHONPATH", Path::new(repo).join("python"))
        .env("RCO_BIN", env!("CARGO_BIN_EXE_rco"));
    for (k, v) in env {
        command.env(k, v);
    }
    let out = command.output().expect("python runs");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("the script prints JSON")
}

/// [`python_script_with`] and nothing besides.
pub fn python_script(py: &Path, code: &str) -> Value {
    python_script_with(py, code, &[])
}

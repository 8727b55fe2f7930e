//! The PyO3 extension `rco._native` (python/native/): `rco.Env` with the closed loop inside the
//! Python process passes Gymnasium's `check_env`, ends in the same state (the same digest and
//! result) as the same actions through an `rco gym-serve` subprocess, runs two episodes at
//! once in one process, turns bad flags and bad routes into Python exceptions, not crashes,
//! and lets a process with an episode still open exit cleanly. The library is the one `cargo test` built from the same source as its
//! `rco_native` example, loaded through `RCO_NATIVE_LIB`. With `RCO_WHEEL_TEST=1`, the wheel itself
//! is built by maturin (`pip wheel .`), checked to be abi3, installed and run.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use support::python::{python_script_with, python_with_gymnasium};

/// The extension cargo built with the tests (the `rco_native` example); none outside CI when
/// only some targets were built (`cargo test --test python_native`).
fn built_extension() -> Option<PathBuf> {
    let lib = Path::new(env!("CARGO_BIN_EXE_rco")).with_file_name("examples/librco_native.so");
    if lib.is_file() {
        return Some(lib);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "no {} under CI: scripts/test builds it (cargo test)",
        lib.display()
    );
    eprintln!("skipped: {} not built", lib.display());
    None
}

#[test]
fn the_in_process_environment_passes_check_env_and_matches_the_subprocess() {
    let (Some(py), Some(lib)) = (python_with_gymnasium(), built_extension()) else {
        return;
    };
    let v = python_script_with(
        &py,
        r#"
import json, warnings
import numpy as np
from gymnasium.utils.env_checker import check_env
import rco

def drive(env, steps):
    obs, info = env.reset(seed=5)
    for i in range(steps):
        obs, r, term, trunc, info = env.step(np.array([0.5, 0.0, 0.0], np.float32))
        assert not term and not trunc
    env.close()
    res = env.last_result
    return {"digest": res["digest"], "end": res["end_reason"], "rc": res["route_completion"],
            "time": res["game_time_s"], "frames": res["perception_frames"], "speed": float(obs["speed"][0]),
            "front": float(obs["rgb_front"].mean())}

native = rco.Env(backend="native")
with warnings.catch_warnings():
    warnings.simplefilter("error")
    check_env(native, skip_render_check=True)
a = drive(native, 40)
b = drive(rco.Env(backend="process"), 40)
# Two episodes in one process at once, stepped in turn: each ends as it would alone.
one, two = rco.Env(backend="native"), rco.Env(backend="native")
one.reset(seed=5); two.reset(seed=5)
for i in range(40):
    one.step(np.array([0.5, 0.0, 0.0], np.float32))
    two.step(np.array([0.5, 0.0, 0.0], np.float32))
one.close(); two.close()
print(json.dumps({"native": a, "process": b, "backend": native.backend,
    "together": [one.last_result["digest"], two.last_result["digest"]]}))
"#,
        &[("RCO_NATIVE_LIB", &lib)],
    );
    assert_eq!(v["backend"], "native");
    let (native, process) = (&v["native"], &v["process"]);
    assert_eq!(native["end"], "interrupted");
    assert!(native["speed"].as_f64().unwrap() > 1.0, "{v}");
    assert!(native["rc"].as_f64().unwrap() > 0.1, "{v}");
    // The same flags, loop and actions: the same end, to the digest.
    assert_eq!(native, process, "{v}");
    assert_eq!(v["together"][0], native["digest"], "{v}");
    assert_eq!(v["together"][1], native["digest"], "{v}");
}

#[test]
fn bad_flags_and_routes_are_python_exceptions_and_an_open_episode_ends_at_exit() {
    let (Some(py), Some(lib)) = (python_with_gymnasium(), built_extension()) else {
        return;
    };
    let v = python_script_with(
        &py,
        r#"
import json
import rco

def error(**kw):
    try:
        rco.Env(backend="native", **kw).reset()
    except Exception as e:
        return [type(e).__name__, str(e)]
    return None

# Left running at exit: stopped by the package's atexit hook, and the process exits cleanly.
left = rco.Env(backend="native")
left.reset(seed=0)
for i in range(3):
    left.step([0.5, 0.0, 0.0])
print(json.dumps({"flag": error(extra_args=["--no-such-flag"]),
                  "route": error(route="no_such_route"),
                  "seed": error(extra_args=["--miss-probability", "2"])}))
"#,
        &[("RCO_NATIVE_LIB", &lib)],
    );
    assert_eq!(v["flag"][0], "ValueError", "{v}");
    assert!(
        v["flag"][1].as_str().unwrap().contains("--no-such-flag"),
        "{v}"
    );
    assert_eq!(v["route"][0], "RuntimeError", "{v}");
    assert!(
        v["route"][1].as_str().unwrap().contains("no_such_route"),
        "{v}"
    );
    assert_eq!(v["seed"][0], "RuntimeError", "{v}");
    assert!(
        v["seed"][1]
            .as_str()
            .unwrap()
            .contains("--miss-probability"),
        "{v}"
    );
}

/// `RCO_WHEEL_TEST=1`: maturin builds the wheel (the core, into the repository's target/:
/// minutes clean), it is abi3, and installed on its own it drives an episode in-process.
#[test]
fn the_wheel_builds_installs_and_drives() {
    if std::env::var_os("RCO_WHEEL_TEST").is_none() {
        eprintln!("skipped: RCO_WHEEL_TEST=1 builds the wheel");
        return;
    }
    let Some(py) = python_with_gymnasium() else {
        return;
    };
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let (wheels, site) = (dir.path().join("wheels"), dir.path().join("site"));
    let status = Command::new(&py)
        .args(["-m", "pip", "wheel", "--no-deps", "-q", "-w"])
        .arg(&wheels)
        .arg(repo)
        .status()
        .expect("pip runs");
    assert!(status.success(), "pip wheel failed");
    let wheel = std::fs::read_dir(&wheels)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .expect("a wheel");
    let name = wheel.file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.contains("-abi3-"), "{name}");
    let status = Command::new(&py)
        .args(["-m", "pip", "install", "--no-deps", "-q", "--target"])
        .arg(&site)
        .arg(&wheel)
        .status()
        .expect("pip runs");
    assert!(status.success(), "pip install failed");
    let out = Command::new(&py)
        .args([
            "-c",
            "import json, numpy as np, rco\n\
             env = rco.Env()\n\
             env.reset(seed=0)\n\
             for i in range(20): env.step(np.array([0.5, 0.0, 0.0], np.float32))\n\
             env.close()\n\
             print(json.dumps({'backend': env.backend, 'file': rco.__file__, 'end': env.last_result['end_reason']}))",
        ])
        .env("PYTHONPATH", &site)
        .env_remove("RCO_BIN")
        .env_remove("RCO_NATIVE_LIB")
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(v["backend"], "native", "{v}");
    assert_eq!(v["end"], "interrupted", "{v}");
    assert!(
        v["file"]
            .as_str()
            .unwrap()
            .starts_with(&*site.to_string_lossy()),
        "{v}"
    );
}

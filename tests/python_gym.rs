//! The Python package's Gymnasium environment (`python/rco/`, `rco.Env` over `rco gym-serve`):
//! it passes Gymnasium's own `check_env` (with and without privileged sensors), its observations
//! and running scores are what the docs say, and an episode driven from Python ends in the same state (the same digest) as
//! the same actions driven through the library's closed loop.

mod support;

use std::path::Path;

use rco::agent::python::PythonAgentSpec;
use rco::closed_loop::{RunConfig, run};
use support::python::{python_script, python_with_gymnasium};

/// Steps of constant action the episode takes before `close()`.
const STEPS: usize = 60;

#[test]
fn the_environment_passes_check_env_and_matches_the_closed_loop() {
    let Some(py) = python_with_gymnasium() else {
        return;
    };
    let scratch = tempfile::tempdir().unwrap();
    let rrd = scratch.path().join("gym.rrd").display().to_string();
    let v = python_script(
        &py,
        &format!(
            r#"
import json, warnings
import numpy as np
from gymnasium.utils.env_checker import check_env
import rco
env = rco.Env()
with warnings.catch_warnings():
    warnings.simplefilter("error")  # no warning of check_env's either
    check_env(env, skip_render_check=True)
obs, info = env.reset(seed=3)
assert env.observation_space.contains(obs)
rewards, tps = [], []
for i in range({STEPS}):
    obs, r, term, trunc, info = env.step(np.array([0.625, 0.0, 0.0], np.float32))
    assert not term and not trunc
    rewards.append(r)
    tps.append(obs["target_point"].tolist())
env.close()
res = env.last_result
penv = rco.Env(privileged=True)
with warnings.catch_warnings():
    warnings.simplefilter("error")
    check_env(penv, skip_render_check=True)
pobs, _ = penv.reset(seed=3)
depth, seg = pobs["depth_front"], pobs["segmentation_front"]
priv = {{"depth_shape": list(depth.shape), "depth_min": float(depth.min()),
    "seg_sky": bool((seg == -1).any()), "seg_objects": int(len(np.unique(seg[seg >= 0])))}}
penv.close()
priv["flag"] = penv.last_result["privileged_sensors"]
# Recorded as from the command line: rco run's own flags.
renv = rco.Env(extra_args=["--record", {rrd:?}])
renv.reset(seed=0)
for i in range(10):
    renv.step(np.array([0.5, 0.0, 0.0], np.float32))
renv.close()
print(json.dumps({{"return": sum(rewards), "ds": info["driving_score"], "rc": info["route_completion"],
    "digest": res["digest"], "end": res["end_reason"], "agent": res["agent"], "seed": res["seed"],
    "speed": float(obs["speed"][0]), "target": tps[-1], "command": obs["command"],
    "front_mean": float(obs["rgb_front"].mean()), "privileged": priv,
    "plain_flag": res["privileged_sensors"], "plain_keys": sorted(obs)}}))
"#
        ),
    );
    assert_eq!(v["end"], "interrupted");
    assert_eq!(v["agent"], "gym");
    assert_eq!(v["seed"], 3);
    // No infraction: the running DS is the running RC, and the return adds up to it.
    let (ret, ds, rc) = (
        v["return"].as_f64().unwrap(),
        v["ds"].as_f64().unwrap(),
        v["rc"].as_f64().unwrap(),
    );
    assert!(
        rc > 0.5 && (ds - rc).abs() < 1e-9 && (ret - ds).abs() < 1e-6,
        "{v}"
    );
    assert!(v["speed"].as_f64().unwrap() > 2.0, "{v}");
    let target = v["target"].as_array().unwrap();
    assert!(
        (target[0].as_f64().unwrap() - 10.0).abs() < 1.5,
        "10 m ahead: {v}"
    );
    let mean = v["front_mean"].as_f64().unwrap();
    assert!(mean > 20.0 && mean < 230.0, "{v}");
    let recorded = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    assert!(
        recorded > 10_000,
        "the recording {rrd} has {recorded} bytes"
    );
    // Privileged sensors only when asked for, and the result says so.
    assert_eq!(v["plain_flag"], false);
    assert!(!v["plain_keys"].to_string().contains("depth"), "{v}");
    let p = &v["privileged"];
    assert_eq!(p["flag"], true);
    assert_eq!(p["depth_shape"], serde_json::json!([240, 320]));
    assert!(p["depth_min"].as_f64().unwrap() > 0.0, "{p}");
    assert_eq!(p["seg_sky"], true);
    assert!(p["seg_objects"].as_u64().unwrap() >= 3, "{p}");

    // The same actions through the library's closed loop (a Python agent replaying them,
    // then braking for the tick the close took): the same final state. (0.625 is exact in
    // float32, the action space's type.)
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("replay.py");
    std::fs::write(
        &script,
        format!(
            "class Replay:\n    def setup(self, path):\n        self.n = 0\n    def sensors(self):\n        return []\n    def run_step(self, data, t):\n        self.n += 1\n        if self.n <= {STEPS}:\n            return {{'throttle': 0.625, 'brake': 0.0, 'steer': 0.0}}\n        return {{'throttle': 0.0, 'brake': 1.0, 'steer': 0.0}}\n"
        ),
    )
    .unwrap();
    let mut spec = PythonAgentSpec::parse(&format!("python:{}:Replay", script.display())).unwrap();
    spec.python = py;
    let config = RunConfig {
        python_agent: Some(spec),
        seed: 3,
        // STEPS ticks of the action and one of braking, at 20 Hz.
        max_game_s: Some((STEPS as f64 + 1.0) * 0.05 - 1e-6),
        ..Default::default()
    };
    let r = run(&config, |_, _, _| {}).expect("the episode runs");
    assert_eq!(r.digest, v["digest"].as_str().unwrap(), "{r:?}");
}

#[test]
fn the_example_agent_sees_the_same_through_gym_as_through_rco_run() {
    let Some(py) = python_with_gymnasium() else {
        return;
    };
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let (gym_log, cli_log) = (dir.path().join("gym.jsonl"), dir.path().join("cli.jsonl"));
    let conf = |log: &Path| {
        let p = log.with_extension("json");
        std::fs::write(&p, format!(r#"{{"log": {:?}}}"#, log.display().to_string())).unwrap();
        p
    };
    let (gym_conf, cli_conf) = (conf(&gym_log), conf(&cli_log));
    let v = python_script(
        &py,
        &format!(
            r#"
import importlib.util, json, sys
sys.path.append({shims:?})  # carla and leaderboard stand-ins for the example
import rco, rco.leaderboard
spec = importlib.util.spec_from_file_location("example", {example:?})
example = importlib.util.module_from_spec(spec)
spec.loader.exec_module(example)
agent = example.LaneFollower({conf:?})
res = rco.leaderboard.drive(agent, rco.Env(), seed=0, max_steps=300)
agent.destroy()
print(json.dumps({{"end": res["end_reason"], "progress": res["progress_m"]}}))
"#,
            shims = repo.join("python/shims").display().to_string(),
            example = repo
                .join("examples/lane_follower_agent.py")
                .display()
                .to_string(),
            conf = gym_conf.display().to_string(),
        ),
    );
    assert_eq!(v["end"], "interrupted");
    let mut spec = PythonAgentSpec::parse(&format!(
        "python:{}:LaneFollower",
        repo.join("examples/lane_follower_agent.py").display()
    ))
    .unwrap();
    spec.python = py;
    spec.config = Some(cli_conf);
    let config = RunConfig {
        python_agent: Some(spec),
        max_game_s: Some(15.0),
        ..Default::default()
    };
    run(&config, |_, _, _| {}).expect("the episode runs");
    let lines = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(str::to_owned)
            .collect()
    };
    let (gym, cli) = (lines(&gym_log), lines(&cli_log));
    assert_eq!(gym.len(), 300);
    assert_eq!(cli.len(), 300);
    // Every step: the same timestamp, sensors, frame and control, to the last digit.
    for (i, (g, c)) in gym.iter().zip(&cli).enumerate() {
        assert_eq!(g, c, "step {i}");
    }
    assert!(v["progress"].as_f64().unwrap() > 20.0, "{v}");
}

//! A user's Python agent through the CARLA leaderboard's agent API (`--agent python:…`): the
//! example agent drives with the sensors it asked for, in the leaderboard's shapes, the same
//! for the same seed; an agent that raises, hangs or asks for what rco does not offer ends
//! with a clear status or error; LLM-RCO overrides a Python agent as it does a built-in one.

use std::path::{Path, PathBuf};

use rco::agent::python::PythonAgentSpec;
use rco::closed_loop::{RcoSetup, RunConfig, RunError, run};
use rco::deficit::{DeficitClass, DeficitConfig};
use rco::metrics::monitor::EndReason;
use serde_json::Value;

/// The Python with numpy: `RCO_PYTHON` (provisioned by `scripts/test`), else the project's
/// venv; none outside CI when neither is there.
fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("RCO_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let local = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/.cache/pyenv/bin/python"
    ));
    if local.exists() {
        return Some(local.to_owned());
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "RCO_PYTHON is not set under CI: run scripts/test"
    );
    None
}

fn spec(py: &Path, script: &Path, class: &str) -> PythonAgentSpec {
    let mut s = PythonAgentSpec::parse(&format!("python:{}:{class}", script.display()))
        .expect("a python: argument");
    s.python = py.to_owned();
    s.timeout_s = 60.0;
    s
}

fn config(agent: PythonAgentSpec, game_s: f64) -> RunConfig {
    RunConfig {
        python_agent: Some(agent),
        max_game_s: Some(game_s),
        ..Default::default()
    }
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/lane_follower_agent.py")
}

#[test]
fn the_example_agent_drives_with_the_leaderboards_sensors_and_repeats_itself() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("steps.jsonl");
    let conf = dir.path().join("agent.json");
    std::fs::write(
        &conf,
        format!(r#"{{"log": {:?}}}"#, log.display().to_string()),
    )
    .unwrap();
    let mut agent = spec(&py, &example(), "LaneFollower");
    agent.config = Some(conf);
    let r = run(&config(agent.clone(), 15.0), |_, _, _| {}).expect("the episode runs");
    assert_eq!(r.end_reason, EndReason::Timeout, "{r:?}");
    assert_eq!(r.agent, "python:lane_follower_agent.py:LaneFollower");
    assert!(r.progress_m > 20.0, "the example drove {} m", r.progress_m);
    let steps: Vec<Value> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // One run_step per control tick (20 Hz) for 15 s.
    assert!((299..=302).contains(&steps.len()), "{} steps", steps.len());
    for (i, s) in steps.iter().enumerate() {
        let sensors = &s["sensors"];
        assert_eq!(
            sensors["rgb_front"]["shape"],
            serde_json::json!([240, 320, 4])
        );
        assert_eq!(sensors["gps"]["shape"], serde_json::json!([3]));
        assert_eq!(sensors["imu"]["shape"], serde_json::json!([7]));
        assert_eq!(sensors["speed"]["frame"], serde_json::json!(i));
        let t = s["timestamp"].as_f64().unwrap();
        assert!((t - 0.05 * i as f64).abs() < 1e-6, "step {i} at {t}");
        let mean = s["front_mean"].as_f64().unwrap();
        assert!(
            mean > 20.0 && mean < 230.0,
            "the front frame is a picture: mean {mean}"
        );
    }
    // The same seed and the same agent: the same episode.
    std::fs::remove_file(&log).unwrap();
    let again = run(&config(agent, 15.0), |_, _, _| {}).expect("the episode runs");
    assert_eq!(again.digest, r.digest);
}

#[test]
fn an_agent_that_raises_ends_the_episode_as_crashed_with_its_traceback() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("raising_agent.py");
    std::fs::write(
        &script,
        r#"
class Raising:
    def setup(self, path):
        self.n = 0
    def sensors(self):
        return [{"type": "sensor.speedometer", "id": "speed"}]
    def run_step(self, data, timestamp):
        self.n += 1
        print("an agent's own print goes to stderr, not into the protocol", self.n)
        if self.n == 5:
            return self.broken()
        return {"throttle": 0.5, "brake": 0.0, "steer": 0.0}
    def broken(self):
        return 1 / 0
"#,
    )
    .unwrap();
    let r = run(&config(spec(&py, &script, "Raising"), 30.0), |_, _, _| {})
        .expect("a crash is a result, not an error");
    assert_eq!(r.end_reason, EndReason::AgentCrashed);
    assert_eq!(r.status, "Failed - Agent crashed");
    let tb = r.agent_error.as_deref().expect("the traceback is kept");
    assert!(tb.contains("ZeroDivisionError"), "{tb}");
    assert!(
        tb.contains("raising_agent.py") && tb.contains("in broken"),
        "{tb}"
    );
    assert!(
        !tb.contains("host.py"),
        "the host's own frames are left out: {tb}"
    );
    // Four good steps, then the fifth failed: 0.2 s of game time.
    assert!((r.game_time_s - 0.2).abs() < 1e-6, "{}", r.game_time_s);
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["python_agent"], "python:raising_agent.py:Raising");
}

#[test]
fn an_agent_that_hangs_is_stopped_after_its_timeout() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("hanging.py");
    std::fs::write(
        &script,
        "import time\nclass Hanging:\n    def setup(self, path): pass\n    def sensors(self): return []\n    def run_step(self, data, t):\n        time.sleep(60)\n",
    )
    .unwrap();
    let mut agent = spec(&py, &script, "Hanging");
    agent.timeout_s = 1.0;
    let t0 = std::time::Instant::now();
    let r = run(&config(agent, 30.0), |_, _, _| {}).expect("a hang is a result");
    assert_eq!(r.end_reason, EndReason::AgentCrashed);
    assert!(
        r.agent_error
            .as_deref()
            .unwrap_or("")
            .contains("did not answer"),
        "{r:?}"
    );
    assert!(
        t0.elapsed().as_secs_f64() < 30.0,
        "the hung child was stopped"
    );
}

#[test]
fn what_cannot_be_served_is_an_error_before_the_episode() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("lidar.py");
    std::fs::write(
        &script,
        "class Lidar:\n    def setup(self, path): pass\n    def sensors(self):\n        return [{'type': 'sensor.lidar.ray_cast', 'id': 'lidar'}]\n",
    )
    .unwrap();
    let e = run(&config(spec(&py, &script, "Lidar"), 5.0), |_, _, _| {}).unwrap_err();
    assert!(matches!(e, RunError::PythonAgent(_)), "{e:?}");
    assert!(
        e.to_string().contains("lidar") && e.to_string().contains("does not offer"),
        "{e}"
    );

    let e = run(
        &config(spec(&py, &script, "NoSuchClass"), 5.0),
        |_, _, _| {},
    )
    .unwrap_err();
    assert!(e.to_string().contains("NoSuchClass"), "{e}");

    let missing = dir.path().join("missing.py");
    let e = run(&config(spec(&py, &missing, "A"), 5.0), |_, _, _| {}).unwrap_err();
    assert!(e.to_string().contains("does not exist"), "{e}");

    let mut bad_python = spec(&py, &script, "Lidar");
    bad_python.python = dir.path().join("no-python");
    let e = run(&config(bad_python, 5.0), |_, _, _| {}).unwrap_err();
    assert!(e.to_string().contains("--agent-python"), "{e}");
}

#[test]
fn llm_rco_overrides_a_python_agent_when_a_deficit_shows() {
    let Some(py) = python() else { return };
    // downtown_05's pedestrian crosses about 34 s in; hidden, LLM-RCO takes over.
    let mut c = config(spec(&py, &example(), "LaneFollower"), 45.0);
    c.deficit = DeficitConfig {
        class: DeficitClass::Pedestrian,
        ..Default::default()
    };
    c.rco = Some(RcoSetup::rules(rco::rco::RcoConfig::default()));
    let r = run(&c, |_, _, _| {}).expect("the episode runs");
    let stats = &r.rco.as_ref().expect("LLM-RCO ran").stats;
    assert!(
        stats.override_ticks > 0,
        "LLM-RCO never took over: {stats:?}"
    );
    assert!(stats.plans > 0, "{stats:?}");
}

//! Protects the `rco` command-line contract: subcommands, flags, and JSON keys that users
//! and scripts rely on, plus the clear errors for a missing EGL and a bad world name.

use std::process::Command;

fn rco() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rco"))
}

fn json_of(output: &std::process::Output) -> serde_json::Value {
    assert!(
        output.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("stdout is one JSON object")
}

#[test]
fn dynamics_json_has_the_contract_keys() {
    let v = json_of(&rco().args(["dynamics", "--json"]).output().expect("runs"));
    for key in [
        "zero_to_100_kmh_s",
        "braking_100_to_0_dry_m",
        "braking_100_to_0_wet_m",
        "min_turning_radius_m",
        "top_speed_kmh",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key} in {v}");
    }
}

#[test]
fn render_writes_three_cameras_and_the_objects() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = rco()
        .args(["render", "--out"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for cam in ["left", "front", "right"] {
        for kind in ["rgb", "seg", "depth"] {
            let p = dir.path().join(format!("{cam}_{kind}.png"));
            let bytes = std::fs::read(&p).expect("image written");
            assert_eq!(&bytes[1..4], b"PNG", "{}", p.display());
        }
    }
    let objects: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("objects.json")).expect("objects.json"),
    )
    .expect("json");
    for cam in ["left", "front", "right"] {
        let list = objects[cam].as_array().expect("a list per camera");
        assert!(!list.is_empty());
        for o in list {
            assert!(
                o["name"].is_string()
                    && o["class"].is_string()
                    && o["pixels"].as_u64().is_some_and(|p| p > 0),
                "{o}"
            );
        }
    }
    let front = objects["front"].as_array().expect("front");
    assert!(front.iter().any(|o| o["class"] == "road"));
}

#[test]
fn run_json_has_the_contract_keys() {
    let route = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/expert_short.toml"
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let results = dir.path().join("results.json");
    let v = json_of(
        &rco()
            .args([
                "run",
                "--agent",
                "expert",
                "--json",
                "--route",
                route,
                "--results",
            ])
            .arg(&results)
            .output()
            .expect("runs"),
    );
    for key in [
        "route_completion",
        "infraction_score",
        "driving_score",
        "average_speed_mps",
        "game_time_s",
        "wall_time_s",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key} in {v}");
    }
    assert!(v["status"].is_string() && v["infractions"].is_array());
    assert_eq!(v["digest"].as_str().map(str::len), Some(64));
    let file: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&results).expect("results file")).expect("json");
    let record = &file["_checkpoint"]["records"][0];
    for key in ["score_route", "score_penalty", "score_composed"] {
        assert!(
            record["scores"][key].as_f64().is_some(),
            "{key} in {record}"
        );
    }
    assert!(
        record["infractions"]["collisions_pedestrian"].is_array()
            && record["status"].is_string()
            && record["meta"]["route_length"].as_f64().is_some()
    );
    // The leaderboard's shape (tests/leaderboard_file.rs holds it in detail).
    assert!(
        record["route_id"]
            .as_str()
            .is_some_and(|id| id.starts_with("RouteScenario_")),
        "{record}"
    );
    assert_eq!(record["rco"]["route_id"], "expert_short");
    assert!(file["sensors"].is_array() && file["values"].is_array() && file["labels"].is_array());
    assert!(file["_checkpoint"]["global_record"]["infractions"]["red_light"].is_number());
    assert_eq!(file["rco"]["digest"], v["digest"]);
    // Read the way the leaderboard's tools read it (rco's own reader of them).
    let py = std::env::var("RCO_PYTHON").unwrap_or_else(|_| "python3".into());
    if let Ok(out) = rco_reader(&py, &results) {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        assert!(std::env::var_os("CI").is_none(), "no Python under CI");
        eprintln!("skipped: no Python to run scripts/read-leaderboard-results");
    }
}

fn rco_reader(py: &str, file: &std::path::Path) -> std::io::Result<std::process::Output> {
    Command::new(py)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/read-leaderboard-results"
        ))
        .arg(file)
        .output()
}

#[test]
fn track_json_reports_a_drive() {
    let dir = tempfile::tempdir().expect("tempdir");
    let v = json_of(
        &rco()
            .args(["track", "--seconds", "8", "--json", "--out"])
            .arg(dir.path())
            .output()
            .expect("runs"),
    );
    assert!(v["distance_m"].as_f64().is_some_and(|d| d > 40.0), "{v}");
    assert!(
        v["max_lateral_error_m"].as_f64().is_some_and(|e| e < 1.5),
        "{v}"
    );
    assert_eq!(v["digest"].as_str().map(str::len), Some(64));
    assert_eq!(v["images"].as_array().map(Vec::len), Some(9));
}

#[test]
fn missing_egl_is_a_clear_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = rco()
        .args(["render", "--out"])
        .arg(dir.path())
        .env(
            "__EGL_VENDOR_LIBRARY_FILENAMES",
            "/nonexistent/egl_vendor.json",
        )
        .env("__EGL_VENDOR_LIBRARY_DIRS", "/nonexistent")
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no headless OpenGL context"), "{stderr}");
}

#[test]
fn export_mjcf_writes_a_loadable_world_with_its_includes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let main = dir.path().join("track.xml");
    let out = rco()
        .args(["export-mjcf", "--town", "test_track", "--out"])
        .arg(&main)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.path().join("models/sedan.xml").is_file());
    let loaded = rco::sim::MjcfSource::from_file(&main)
        .expect("reads")
        .load();
    assert!(loaded.is_ok(), "{:?}", loaded.err());
    let bad = rco()
        .args(["export-mjcf", "--town", "atlantis", "--out"])
        .arg(&main)
        .output()
        .expect("runs");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no such town"));
}

#[test]
fn rco_settings_go_through_one_check_even_with_rco_off() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.toml");
    std::fs::write(&broken, "step_limit = ").expect("write");
    let zero = dir.path().join("zero.toml");
    std::fs::write(&zero, "step_limit = 0\n").expect("write");
    let zero_step = dir.path().join("zero_step.toml");
    std::fs::write(&zero_step, "step_s = 0.0\n").expect("write");
    let p = |p: &std::path::Path| p.display().to_string();
    let cases: [(Vec<String>, &str); 5] = [
        (
            vec![
                "--rco".into(),
                "off".into(),
                "--rco-config".into(),
                p(&broken),
            ],
            "broken.toml",
        ),
        (vec!["--rco-config".into(), p(&zero)], "step_limit = 0"),
        (
            vec!["--rco-step-limit".into(), "0".into()],
            "step_limit = 0",
        ),
        (vec!["--rco-config".into(), p(&zero_step)], "step_s = 0"),
        (
            vec![
                "--rco".into(),
                "off".into(),
                "--rco-config".into(),
                p(&zero),
            ],
            "step_limit = 0",
        ),
    ];
    for (args, want) in cases {
        let out = rco()
            .args(["run", "--agent", "expert"])
            .args(&args)
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} ran");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    }
}

#[test]
fn a_python_agent_runs_from_the_command_line_and_a_crash_is_a_result() {
    // Plain Python is enough: this agent needs no numpy-made images (it asks for none).
    let py = std::env::var("RCO_PYTHON").unwrap_or_else(|_| "python3".into());
    if Command::new(&py)
        .arg("-c")
        .arg("import numpy")
        .output()
        .map_or(true, |o| !o.status.success())
    {
        assert!(
            std::env::var_os("CI").is_none(),
            "no Python with numpy under CI"
        );
        eprintln!("skipped: no Python with numpy");
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let script = dir.path().join("agent.py");
    std::fs::write(
        &script,
        "def get_entry_point():\n    return 'Stops'\n\nclass Stops:\n    def setup(self, path):\n        self.conf = path\n    def sensors(self):\n        return [{'type': 'sensor.speedometer', 'id': 'speed'}]\n    def run_step(self, data, t):\n        if t > 0.5:\n            raise RuntimeError('stopping on purpose, config ' + self.conf)\n        return {'throttle': 0.0, 'brake': 1.0, 'steer': 0.0}\n",
    )
    .expect("write");
    let conf = dir.path().join("conf.yaml");
    std::fs::write(&conf, "x: 1\n").expect("write");
    let v = json_of(
        &rco()
            .args(["run", "--rco", "off", "--json", "--agent"])
            .arg(format!("python:{}", script.display()))
            .arg("--agent-config")
            .arg(&conf)
            .arg("--agent-python")
            .arg(&py)
            .output()
            .expect("runs"),
    );
    assert_eq!(v["status"], "Failed - Agent crashed");
    assert_eq!(v["end_reason"], "agent_crashed");
    assert_eq!(v["agent"], "python:agent.py");
    let tb = v["agent_error"].as_str().expect("agent_error");
    assert!(
        tb.contains("stopping on purpose") && tb.contains("conf.yaml"),
        "{tb}"
    );

    let out = rco()
        .args(["run", "--agent", "nobody"])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("python:FILE.py:ClassName"), "{err}");
    let out = rco()
        .args(["run", "--agent", "cautious", "--agent-config", "x.yaml"])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("for a Python agent"));
}

#[test]
fn bench_loop_renders_one_or_three_cameras_and_refuses_others() {
    for n in [1, 3] {
        let v = json_of(
            &rco()
                .args(["bench-loop", "--seconds", "1", "--rco", "off", "--cameras"])
                .arg(n.to_string())
                .output()
                .expect("runs"),
        );
        assert_eq!(v["cameras"], n, "{v}");
        for key in [
            "real_time_ratio",
            "perception_frames_per_s",
            "width",
            "height",
        ] {
            assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key} in {v}");
        }
        // The cameras' share splits into drawing and the work on the frames, both under way.
        let share = |s: &str, k: &str| v[s][k].as_f64().unwrap_or(f64::NAN);
        let drawing = share("cameras_split", "drawing");
        let perceiving = share("cameras_split", "painting_and_perception");
        assert!(drawing > 0.0 && perceiving > 0.0, "{v}");
        let cameras = share("share", "cameras_and_perception");
        assert!((drawing + perceiving - cameras).abs() < 1e-9, "{v}");
    }
    let two = rco()
        .args(["bench-loop", "--seconds", "1", "--cameras", "2"])
        .output()
        .expect("runs");
    assert!(!two.status.success());
    assert!(
        String::from_utf8_lossy(&two.stderr).contains("--cameras 2"),
        "{}",
        String::from_utf8_lossy(&two.stderr)
    );
}

#[test]
fn a_reader_that_stops_early_ends_the_listing_quietly() {
    use std::io::BufRead as _;
    // table1's episode list is about 96 KB, more than a pipe holds: the writer meets the
    // closed pipe whatever the timing.
    let mut child = rco()
        .args(["suite", "episodes", "table1"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let stdout = child.stdout.take().expect("piped");
    let mut first = String::new();
    std::io::BufReader::new(stdout)
        .read_line(&mut first)
        .expect("one line");
    assert!(first.contains("\"index\":0"), "{first}");
    // The reader is dropped here, like `| head -1`.
    let output = child.wait_with_output().expect("ends");
    assert!(
        output.status.success() && output.stderr.is_empty(),
        "status {:?}, stderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

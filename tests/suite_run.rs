//! Running suites on a scripted runner (no rendering, so fast): every episode gets one record;
//! a rerun skips them and runs nothing; an interrupted episode writes nothing and runs again
//! next time, so an interrupted run plus its rerun leaves the same records as one run; a failed
//! start and a panic are failed records, not the suite's end, and `retry_failed` runs them
//! again; shards sharing a folder together equal one run; another suite in the folder is
//! refused; the report's numbers are the hand-computed means and n − 1 standard deviations
//! over seeds of per-seed route means. One real episode goes through the closed loop.

mod support;

use std::collections::BTreeSet;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rco::suite::{
    self, Episode, EpisodeRunner, Manifest, Outcome, ResultsDir, RunOptions, Shard, Suite,
};

const TWO_BY_TWO: &str = r#"
name = "fake"
agents = ["aggressive"]
seeds = [0, 1, 2]

[[route_sets]]
name = "set"
routes = ["downtown_05", "suburb_03"]

[deficits]
classes = ["pedestrian"]

[[configurations]]
name = "no_deficit"

[[configurations]]
name = "deficit"
deficit = true
"#;

/// Scores from the episode's seed and route: DS = 10 × seed + route number (1 or 2) + 50
/// under a deficit; RC 100 − seed; IS = DS / RC.
fn fake_result(e: &Episode) -> serde_json::Value {
    let route = if e.route == "downtown_05" { 1.0 } else { 2.0 };
    let deficit = if e.configuration == "deficit" {
        50.0
    } else {
        0.0
    };
    let ds = 10.0 * e.seed as f64 + route + deficit;
    let rc = 100.0 - e.seed as f64;
    serde_json::json!({
        "driving_score": ds,
        "route_completion": rc,
        "infraction_score": ds / rc,
        "average_speed_mps": route,
        "driving_score_deficit_excluded": ds + 1.0,
        "progress_m": 500.0 * route,
        "infractions": if deficit > 0.0 {
            serde_json::json!([{"kind": "collisions_pedestrian", "time": 1.0}])
        } else {
            serde_json::json!([])
        },
        "rco": if deficit > 0.0 {
            serde_json::json!({"plans": 3, "speed_control_shares": {"constant_speed": 40.0 + route, "deceleration": 60.0 - route}})
        } else {
            serde_json::Value::Null
        },
    })
}

/// Runs episodes from a script: the ids in `fail` fail, those in `panic` panic, and the run
/// is interrupted at the `interrupt_at`-th episode (counting from 1).
#[derive(Default)]
struct Scripted {
    fail: BTreeSet<String>,
    panic: BTreeSet<String>,
    interrupt_at: Option<usize>,
    calls: AtomicUsize,
    ran: Mutex<Vec<String>>,
}

impl EpisodeRunner for Scripted {
    fn run(&self, e: &Episode) -> Outcome {
        let n = self.calls.fetch_add(1, Ordering::SeqCst) + 1;
        if self.interrupt_at == Some(n) {
            return Outcome::Interrupted;
        }
        if let Ok(mut r) = self.ran.lock() {
            r.push(e.id.clone());
        }
        if self.panic.contains(&e.id) {
            panic!("scripted panic in {}", e.id);
        }
        if self.fail.contains(&e.id) {
            return Outcome::Failed("scripted failure".into());
        }
        Outcome::Finished(fake_result(e))
    }
}

fn setup(text: &str) -> (Suite, Vec<Episode>) {
    let s = Suite::parse(text, "fake.toml", None).expect("parses");
    let e = suite::expand(&s).expect("expands");
    (s, e)
}

fn prepare(root: &std::path::Path, s: &Suite, e: &[Episode]) -> ResultsDir {
    ResultsDir::prepare(root, &Manifest::of(&s.file.name, &s.origin, e)).expect("a folder")
}

fn run(
    dir: &ResultsDir,
    e: &[Episode],
    runner: &Scripted,
    options: RunOptions,
) -> suite::RunSummary {
    suite::run_suite("fake", e, dir, runner, options, &|_| {}).expect("runs")
}

fn records_text(dir: &ResultsDir) -> Vec<(String, String, Option<serde_json::Value>)> {
    dir.records()
        .expect("records read")
        .into_values()
        .map(|r| (r.episode.id, format!("{:?}", r.outcome), r.result))
        .collect()
}

#[test]
fn a_rerun_skips_finished_episodes_and_an_interrupted_one_runs_again() {
    let (s, e) = setup(TWO_BY_TWO);
    assert_eq!(e.len(), 12);
    let once = tempfile::tempdir().expect("scratch");
    let dir = prepare(once.path(), &s, &e);
    let first = run(&dir, &e, &Scripted::default(), RunOptions::default());
    assert_eq!((first.finished, first.skipped, first.failed), (12, 0, 0));
    let again = Scripted::default();
    let second = run(&dir, &e, &again, RunOptions::default());
    assert_eq!((second.finished, second.skipped), (0, 12));
    assert_eq!(again.calls.load(Ordering::SeqCst), 0, "nothing runs again");

    let cut = tempfile::tempdir().expect("scratch");
    let cut_dir = prepare(cut.path(), &s, &e);
    let interrupted = Scripted {
        interrupt_at: Some(5),
        ..Default::default()
    };
    let part = run(&cut_dir, &e, &interrupted, RunOptions::default());
    assert!(part.interrupted);
    assert_eq!(part.finished, 4, "four recorded, the fifth not");
    let rest = Scripted::default();
    let after = run(&cut_dir, &e, &rest, RunOptions::default());
    assert_eq!((after.finished, after.skipped), (8, 4));
    let ran = rest.ran.lock().expect("the list").clone();
    assert!(ran.contains(&e[4].id), "the interrupted episode runs again");
    assert_eq!(records_text(&cut_dir), records_text(&dir));
    let a = suite::report(&dir).expect("report");
    let b = suite::report(&cut_dir).expect("report");
    assert_eq!(a.markdown(), b.markdown());
    assert_eq!(a.csv(), b.csv());
}

#[test]
fn failures_and_panics_are_records_not_the_end() {
    let (s, e) = setup(TWO_BY_TWO);
    let tmp = tempfile::tempdir().expect("scratch");
    let dir = prepare(tmp.path(), &s, &e);
    let runner = Scripted {
        fail: [e[1].id.clone()].into(),
        panic: [e[2].id.clone()].into(),
        ..Default::default()
    };
    let options = RunOptions {
        jobs: 2,
        ..Default::default()
    };
    let summary = run(&dir, &e, &runner, options);
    assert_eq!((summary.finished, summary.failed), (10, 2));
    let records = dir.records().expect("records");
    let failed: Vec<_> = records
        .values()
        .filter(|r| r.outcome == suite::RecordOutcome::Failed)
        .map(|r| (r.episode.id.clone(), r.error.clone().unwrap_or_default()))
        .collect();
    assert_eq!(failed.len(), 2);
    assert!(
        failed
            .iter()
            .any(|(id, m)| *id == e[1].id && m == "scripted failure")
    );
    assert!(
        failed
            .iter()
            .any(|(id, m)| *id == e[2].id && m.contains("panicked: scripted panic"))
    );
    let report = suite::report(&dir).expect("report");
    assert_eq!(report.failures.len(), 2);
    assert!(report.markdown().contains("(1 failed)"));
    // A rerun leaves failures alone; --retry-failed runs them again.
    let skip = Scripted::default();
    assert_eq!(run(&dir, &e, &skip, RunOptions::default()).skipped, 12);
    let retry = Scripted::default();
    let options = RunOptions {
        retry_failed: true,
        ..Default::default()
    };
    let s2 = run(&dir, &e, &retry, options);
    assert_eq!((s2.finished, s2.skipped), (2, 10));
    assert!(suite::report(&dir).expect("report").failures.is_empty());
}

#[test]
fn shards_sharing_a_folder_equal_one_run() {
    let (s, e) = setup(TWO_BY_TWO);
    let whole = tempfile::tempdir().expect("scratch");
    let whole_dir = prepare(whole.path(), &s, &e);
    run(&whole_dir, &e, &Scripted::default(), RunOptions::default());
    let split = tempfile::tempdir().expect("scratch");
    let split_dir = prepare(split.path(), &s, &e);
    let mut sizes = Vec::new();
    for i in 0..3 {
        let options = RunOptions {
            shard: Shard::new(i, 3).expect("a shard"),
            ..Default::default()
        };
        let summary = run(&split_dir, &e, &Scripted::default(), options);
        sizes.push(summary.in_shard);
    }
    assert_eq!(sizes.iter().sum::<usize>(), 12);
    assert_eq!(records_text(&split_dir), records_text(&whole_dir));
    // Another suite is refused in the folder.
    let other = TWO_BY_TWO.replace("name = \"fake\"", "name = \"other\"");
    let (o, oe) = setup(&other);
    let err = ResultsDir::prepare(split.path(), &Manifest::of(&o.file.name, &o.origin, &oe))
        .expect_err("another suite");
    assert!(
        err.to_string().contains("holds results of suite fake"),
        "{err}"
    );
}

#[test]
fn report_numbers_are_the_hand_computed_ones() {
    let (s, e) = setup(TWO_BY_TWO);
    let tmp = tempfile::tempdir().expect("scratch");
    let dir = prepare(tmp.path(), &s, &e);
    // Leave seed 2 of the deficit configuration out, to see a row with two seeds.
    run(&dir, &e, &Scripted::default(), RunOptions::default());
    for x in e
        .iter()
        .filter(|x| x.configuration == "deficit" && x.seed == 2)
    {
        std::fs::remove_file(dir.record_path(&x.hash)).expect("removes a record");
    }
    let r = suite::report(&dir).expect("report");
    assert_eq!(r.rows.len(), 2);
    let plain = &r.rows[0];
    assert_eq!(
        (plain.configuration.as_str(), plain.deficit.as_str()),
        ("no_deficit", "none")
    );
    // Per seed the route mean of DS is 10 s + 1.5: 1.5, 11.5, 21.5 → mean 11.5, std 10.
    let ds = plain.ds;
    assert!((ds.mean.expect("a mean") - 11.5).abs() < 1e-9);
    assert!((ds.std.expect("a std") - 10.0).abs() < 1e-9);
    // RC: 100, 99, 98 → 99 ± 1.
    assert!((plain.rc.mean.expect("a mean") - 99.0).abs() < 1e-9);
    assert!((plain.rc.std.expect("a std") - 1.0).abs() < 1e-9);
    // IS per seed: mean of (10 s + 1)/(100 − s) and (10 s + 2)/(100 − s).
    let is: Vec<f64> = (0..3)
        .map(|s| {
            let s = f64::from(s);
            ((10.0 * s + 1.0) / (100.0 - s) + (10.0 * s + 2.0) / (100.0 - s)) / 2.0
        })
        .collect();
    let mean = is.iter().sum::<f64>() / 3.0;
    let std = (is.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert!((plain.is.mean.expect("a mean") - mean).abs() < 1e-12);
    assert!((plain.is.std.expect("a std") - std).abs() < 1e-12);
    assert!((plain.as_mps.mean.expect("a mean") - 1.5).abs() < 1e-12);
    assert_eq!(plain.as_mps.std, Some(0.0));
    let deficit = &r.rows[1];
    assert_eq!(deficit.deficit, "pedestrian");
    assert_eq!(
        (deficit.expected, deficit.finished, deficit.seeds),
        (6, 4, 2)
    );
    // Seeds 0 and 1: 51.5, 61.5 → 56.5 ± 7.0711; excluded: +1.
    assert!((deficit.ds.mean.expect("a mean") - 56.5).abs() < 1e-9);
    assert!((deficit.ds.std.expect("a std") - 50f64.sqrt()).abs() < 1e-9);
    assert!((deficit.ds_deficit_excluded.mean.expect("a mean") - 57.5).abs() < 1e-9);
    assert_eq!(r.missing.len(), 2);
    // Per km: the deficit row drove 2 seeds × (0.5 + 1.0) km with one collision and 3 plans
    // per episode.
    let u = &deficit.usage;
    assert!((u.km_driven - 3.0).abs() < 1e-12);
    assert!((u.infractions_per_km["collisions_pedestrian"] - 4.0 / 3.0).abs() < 1e-12);
    assert!((u.rco_plans_per_km.expect("plans") - 4.0).abs() < 1e-12);
    assert_eq!(u.llm_requests_per_km, None);
    assert!(plain.usage.infractions_per_km.is_empty());
    // Speed-control shares: the mean over the row's LLM-RCO episodes (routes 1 and 2).
    assert!((u.speed_control_shares["constant_speed"] - 41.5).abs() < 1e-12);
    assert!((u.speed_control_shares["deceleration"] - 58.5).abs() < 1e-12);
    assert!(plain.usage.speed_control_shares.is_empty());
    assert_eq!(plain.usage.rco_plans_per_km, None);
    // Per route: downtown_05 without a deficit has DS 1, 11, 21 over the seeds.
    assert_eq!(r.routes.len(), 4);
    let route = &r.routes[0];
    assert_eq!((route.route.as_str(), route.seeds), ("downtown_05", 3));
    assert!((route.ds.mean.expect("a mean") - 11.0).abs() < 1e-9);
    assert!((route.ds.std.expect("a std") - 10.0).abs() < 1e-9);
    let md = r.markdown();
    assert!(md.contains("| collisions_pedestrian |"), "{md}");
    assert!(
        md.contains(
            "| set | aggressive | pedestrian | deficit | 3.00 | 1.333 | 4.00 | — | — | — |"
        ),
        "{md}"
    );
    assert!(
        md.contains("| set | downtown_05 | aggressive | none | no_deficit | 3 | 11.00 ± 10.00 |"),
        "{md}"
    );
    assert!(
        md.contains(
            "| set | aggressive | none | no_deficit | 6/6 | 11.50 ± 10.00 | 99.00 ± 1.00 |"
        ),
        "{md}"
    );
    assert!(
        md.contains("| set | aggressive | pedestrian | deficit | 4/6 | 56.50 ± 7.07 |"),
        "{md}"
    );
    assert!(md.contains("2 episodes not run yet"), "{md}");
    let csv = r.csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].starts_with("route_set,agent,deficit,configuration,expected,finished"));
    assert!(
        lines[1].starts_with(
            "set,aggressive,none,no_deficit,6,6,0,3,11.500000,10.000000,99.000000,1.000000,"
        ),
        "{}",
        lines[1]
    );
    r.write(tmp.path()).expect("writes the report");
    suite::write_charts(&r, tmp.path()).expect("draws the charts");
    for f in ["report.md", "report.csv", "report.json", "ds.png"] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
    assert!(tmp.path().join("speed_control.png").is_file());
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("report.json")).expect("reads"),
    )
    .expect("JSON");
    assert_eq!(json["rows"][1]["finished"], 4);
}

/// One real episode: a five-second drive on the short fixture route, run, recorded, skipped on
/// the rerun, reported.
#[test]
fn one_closed_loop_episode_end_to_end() {
    let tmp = tempfile::tempdir().expect("scratch");
    let text = support::suites::doc_short_suite("one", &["aggressive"], &[0], 5.0);
    let s = Suite::parse(&text, "one.toml", None).expect("parses");
    let e = suite::expand(&s).expect("expands");
    assert_eq!(e.len(), 1);
    let dir = prepare(tmp.path(), &s, &e);
    let runner = suite::ClosedLoopRunner::default();
    let summary =
        suite::run_suite("one", &e, &dir, &runner, RunOptions::default(), &|_| {}).expect("runs");
    assert_eq!((summary.finished, summary.failed), (1, 0), "{summary:?}");
    let record = dir
        .records()
        .expect("records")
        .into_values()
        .next()
        .expect("one");
    let result = record.result.expect("a result");
    assert_eq!(result["route_id"], "doc_short");
    assert!(result["game_time_s"].as_f64().expect("a time") >= 4.9);
    let again =
        suite::run_suite("one", &e, &dir, &runner, RunOptions::default(), &|_| {}).expect("runs");
    assert_eq!(again.skipped, 1);
    let r = suite::report(&dir).expect("report");
    assert_eq!(r.rows[0].finished, 1);
}

#[test]
fn shard_folders_merge_into_one_and_mixed_ones_are_refused() {
    let (s, e) = setup(TWO_BY_TWO);
    let whole = tempfile::tempdir().expect("scratch");
    let whole_dir = prepare(whole.path(), &s, &e);
    run(&whole_dir, &e, &Scripted::default(), RunOptions::default());
    let parts: Vec<tempfile::TempDir> = (0..2)
        .map(|_| tempfile::tempdir().expect("scratch"))
        .collect();
    // Shard 0 runs whole, shard 1 is interrupted after two episodes.
    for (i, part) in parts.iter().enumerate() {
        let dir = prepare(part.path(), &s, &e);
        let runner = Scripted {
            interrupt_at: (i == 1).then_some(3),
            ..Default::default()
        };
        let options = RunOptions {
            shard: Shard::new(i as u32, 2).expect("a shard"),
            ..Default::default()
        };
        run(&dir, &e, &runner, options);
    }
    let merged = tempfile::tempdir().expect("scratch");
    let sources: Vec<std::path::PathBuf> = parts.iter().map(|p| p.path().to_owned()).collect();
    let summary = suite::merge(&sources, merged.path()).expect("merges");
    assert_eq!(summary.episodes, 12);
    let shard1 = suite::partition(
        &e.iter().map(suite::expected_cost).collect::<Vec<_>>(),
        Shard::new(1, 2).expect("a shard"),
    );
    assert_eq!(summary.missing.len(), shard1.len() - 2);
    assert_eq!(summary.recorded + summary.missing.len(), 12);
    // The rest of shard 1, run into the merged folder, completes it like one run.
    let merged_dir = ResultsDir::at(merged.path());
    run(&merged_dir, &e, &Scripted::default(), RunOptions::default());
    assert_eq!(records_text(&merged_dir), records_text(&whole_dir));
    // Another suite's folder is refused with both names.
    let other = TWO_BY_TWO.replace("name = \"fake\"", "name = \"other\"");
    let (o, oe) = setup(&other);
    let stranger = tempfile::tempdir().expect("scratch");
    prepare(stranger.path(), &o, &oe);
    let err = suite::merge(
        &[whole.path().to_owned(), stranger.path().to_owned()],
        merged.path(),
    )
    .expect_err("mixed suites");
    let text = err.to_string();
    assert!(
        text.contains("suite other") && text.contains("suite fake"),
        "{text}"
    );
}

#[test]
fn a_python_agent_drives_in_a_suite_from_beside_the_suite_file() {
    let py = std::env::var("RCO_PYTHON").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/.cache/pyenv/bin/python").to_owned()
    });
    if !std::process::Command::new(&py)
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success())
    {
        assert!(
            std::env::var_os("CI").is_none(),
            "no Python with numpy under CI"
        );
        eprintln!("skipped: no Python with numpy");
        return;
    }
    let tmp = tempfile::tempdir().expect("scratch");
    std::fs::create_dir(tmp.path().join("agents")).expect("mkdir");
    let agent = tmp.path().join("agents/creep.py");
    let creep = "class Creep:\n    def setup(self, path): pass\n    def sensors(self): return []\n    def run_step(self, data, t):\n        return {'throttle': 0.3, 'brake': 0.0, 'steer': 0.0}\n";
    std::fs::write(&agent, creep).expect("write");
    let text = support::suites::doc_short_suite(
        "py",
        &["aggressive", "python:agents/creep.py:Creep"],
        &[0],
        3.0,
    ) + &format!("agent_python = {py:?}\n");
    let s = Suite::parse(&text, "py.toml", Some(tmp.path().to_owned())).expect("parses");
    let e = suite::expand(&s).expect("expands");
    assert_eq!(e.len(), 2);
    assert!(e[1].id.contains("/python-creep-Creep/"), "{}", e[1].id);
    // The agent's code is in the hash: a changed agent runs again.
    std::fs::write(&agent, creep.replace("0.3", "0.4")).expect("write");
    let changed = suite::expand(&s).expect("expands");
    assert_eq!(changed[0].hash, e[0].hash);
    assert_ne!(changed[1].hash, e[1].hash);
    std::fs::write(&agent, creep).expect("write");

    let dir = prepare(tmp.path().join("out").as_path(), &s, &e);
    let summary = suite::run_suite(
        "py",
        &e,
        &dir,
        &suite::ClosedLoopRunner::default(),
        RunOptions::default(),
        &|_| {},
    )
    .expect("runs");
    assert_eq!((summary.finished, summary.failed), (2, 0), "{summary:?}");
    let results: Vec<serde_json::Value> = dir
        .records()
        .expect("records")
        .into_values()
        .filter_map(|r| r.result)
        .collect();
    assert!(
        results.iter().any(
            |r| r["agent"] == "python:creep.py:Creep" && r["game_time_s"].as_f64() >= Some(2.9)
        ),
        "{results:?}"
    );
    let bad = support::suites::doc_short_suite("py", &["python:agents/missing.py:X"], &[0], 3.0);
    let s = Suite::parse(&bad, "py.toml", Some(tmp.path().to_owned())).expect("parses");
    let err = suite::expand(&s).expect_err("a missing agent file");
    assert!(err.to_string().contains("missing.py"), "{err}");
    let unknown = support::suites::doc_short_suite("py", &["nobody"], &[0], 3.0);
    let err = Suite::parse(&unknown, "py.toml", None).expect_err("an unknown agent");
    assert!(
        err.to_string().contains("python:FILE.py:ClassName"),
        "{err}"
    );
}

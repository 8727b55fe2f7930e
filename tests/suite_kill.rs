//! SIGKILL loses nothing and repeats nothing: `rco suite run` on three short real episodes is
//! killed (SIGKILL) while its second episode runs, then run again; the records and the tables
//! equal those of an uninterrupted run, and the rerun ran only the episodes without a record.

mod support;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn suite_file(dir: &Path) -> std::path::PathBuf {
    support::suites::write_doc_short_suite(dir, "kill", &["aggressive"], &[0, 1, 2], 4.0)
}

fn run(suite: &Path, out: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_rco"))
        .arg("suite")
        .arg("run")
        .arg(suite)
        .arg("--out")
        .arg(out)
        .output()
        .expect("rco runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("a JSON summary")
}

fn records(out: &Path) -> usize {
    std::fs::read_dir(out.join("episodes"))
        .map(|d| {
            d.flatten()
                .filter(|e| {
                    let name = e.file_name();
                    let name = name.to_string_lossy();
                    name.ends_with(".json") && !name.starts_with('.')
                })
                .count()
        })
        .unwrap_or(0)
}

/// The scores of every record, by file name (wall times left out: they differ by run).
fn scores(out: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(out.join("episodes"))
        .expect("episodes")
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            let r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(e.path()).expect("reads"))
                    .expect("JSON");
            let res = &r["result"];
            (
                e.file_name().to_string_lossy().into_owned(),
                format!(
                    "{} {} {} {}",
                    res["driving_score"], res["route_completion"], res["digest"], r["outcome"]
                ),
            )
        })
        .collect();
    v.sort();
    v
}

fn report(out: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args(["suite", "report", "--format", "csv"])
        .arg(out)
        .output()
        .expect("rco runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn sigkill_loses_nothing_and_repeats_nothing() {
    let tmp = tempfile::tempdir().expect("scratch");
    let suite = suite_file(tmp.path());
    let whole = tmp.path().join("whole");
    let summary = run(&suite, &whole);
    assert_eq!(summary["finished"], 3);

    let killed = tmp.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rco"))
        .arg("suite")
        .arg("run")
        .arg(&suite)
        .arg("--out")
        .arg(&killed)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("rco starts");
    let start = Instant::now();
    while records(&killed) < 1 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    // Into the second episode.
    std::thread::sleep(Duration::from_millis(700));
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    let before = records(&killed);
    assert!((1..3).contains(&before), "killed with {before} records");
    let rerun = run(&suite, &killed);
    assert_eq!(rerun["skipped"], before);
    assert_eq!(rerun["finished"], 3 - before);
    assert_eq!(scores(&killed), scores(&whole));
    assert_eq!(report(&killed), report(&whole));
}

#[test]
fn sigint_stops_after_the_running_episode_without_recording_it() {
    let tmp = tempfile::tempdir().expect("scratch");
    let suite = suite_file(tmp.path());
    let out = tmp.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_rco"))
        .arg("suite")
        .arg("run")
        .arg(&suite)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("rco starts");
    let start = Instant::now();
    while records(&out) < 1 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(700));
    let sent = Command::new("kill")
        .arg("-INT")
        .arg(child.id().to_string())
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let o = child.wait_with_output().expect("reaped");
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).expect("a summary");
    assert_eq!(summary["interrupted"], true);
    let kept = records(&out);
    assert_eq!(summary["finished"], kept);
    assert!(kept < 3, "the interrupted episode is not recorded");
    let rerun = run(&suite, &out);
    assert_eq!(rerun["finished"], 3 - kept);
    assert_eq!(records(&out), 3);
}

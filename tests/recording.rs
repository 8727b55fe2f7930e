//! Protects the Rerun recording: an episode saved with `record.path` is read back with the
//! SDK's own decoder (the same version), and its entity paths carry the rows they should — one
//! camera image and one box set per perception frame, one scalar per control tick, the static
//! map once, an event per plan; a recording that also streams to a viewer nobody runs still
//! completes and decodes.

#![cfg(feature = "record")]

use std::collections::BTreeMap;

use rco::agent::AgentKind;
use rco::closed_loop::{RunConfig, run};
use rco::deficit::{DeficitClass, DeficitConfig};
use rco::rco::RcoConfig;
use rco::record::RecordConfig;

fn fixture(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/").to_owned() + name
}

/// Rows per entity path of a recording.
fn rows(path: &std::path::Path) -> BTreeMap<String, usize> {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("recording exists"));
    let mut counts = BTreeMap::new();
    let decoder =
        re_log_encoding::Decoder::<rerun::log::LogMsg>::decode_eager(file).expect("an rrd file");
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg.expect("a message") {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk");
            *counts.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
        }
    }
    counts
}

#[test]
fn an_episode_recording_reads_back_with_its_rows() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("episode.rrd");
    let config = RunConfig {
        route: fixture("doc_short.toml"),
        agent: AgentKind::Aggressive,
        deficit: DeficitConfig {
            class: DeficitClass::Pedestrian,
            ..Default::default()
        },
        rco: Some(RcoConfig::default()),
        record: RecordConfig {
            path: Some(file.clone()),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    let counts = rows(&file);
    let frames = r.perception_frames as usize;
    let ticks = (r.game_time_s / 0.05).round() as usize;
    let get = |p: &str| counts.get(p).copied().unwrap_or(0);
    for cam in ["left", "front", "right"] {
        assert_eq!(
            get(&format!("/world/cameras/{cam}/rgb")),
            frames,
            "{counts:?}"
        );
        assert_eq!(get(&format!("/world/cameras/{cam}/detections")), frames);
        assert_eq!(get(&format!("/world/cameras/{cam}/deficits")), frames);
        // A pose and a pinhole per frame.
        assert_eq!(get(&format!("/world/cameras/{cam}")), 2 * frames);
    }
    assert_eq!(get("/world/actors"), frames);
    assert_eq!(get("/world/lights"), frames);
    for series in [
        "speed_mps",
        "throttle",
        "brake",
        "steer",
        "accel_x_mps2",
        "yaw_rate_rps",
        "route_completion",
    ] {
        let n = get(&format!("/plots/{series}"));
        assert!(
            n.abs_diff(ticks) <= 1,
            "{series}: {n} rows for {ticks} ticks"
        );
    }
    for static_path in ["/world/map/lanes", "/world/map/buildings", "/world/route"] {
        assert_eq!(get(static_path), 1, "{static_path}");
    }
    let stats = &r.rco.as_ref().expect("rco").stats;
    // A hand-over, each plan, each denial.
    let events = get("/events/rco");
    let denials: u64 = stats.verifier_denials.values().sum();
    // Hand-overs come with a hand-back unless the episode ended overriding.
    let least = stats.handovers + stats.plans + denials;
    assert!(
        (least..=least + stats.handovers + stats.reasoner_errors).contains(&(events as u64)),
        "{events} events for {stats:?}"
    );
    // Constraint series while overriding.
    assert_eq!(
        get("/plots/constraints/max_speed") as u64,
        stats.override_ticks,
        "one row per overriding tick"
    );
    assert!(get("/events/scenarios") >= 1);
}

#[test]
fn streaming_to_an_absent_viewer_does_not_fail_the_episode() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("short.rrd");
    let config = RunConfig {
        route: fixture("doc_short.toml"),
        max_game_s: Some(2.0),
        record: RecordConfig {
            path: Some(file.clone()),
            connect: Some("rerun+http://127.0.0.1:9/proxy".into()),
            flush_every_ticks: 5,
            ..Default::default()
        },
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    assert!((r.game_time_s - 2.0).abs() < 0.1, "{}", r.game_time_s);
    let counts = rows(&file);
    assert!(
        counts.get("/plots/speed_mps").copied().unwrap_or(0) >= 39,
        "{counts:?}"
    );
    // Flushes time out after half a second each at most; the episode still ends.
    assert!(started.elapsed().as_secs_f64() < 120.0);
}

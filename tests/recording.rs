//! Protects the Rerun recording: an episode saved with `record.path` is read back with the
//! SDK's own decoder (the same version), and its entity paths carry the rows they should — one
//! camera image and one box set per perception frame, one scalar per control tick, the static
//! map once, an event per plan; the clean frames, class segmentation and metric depth on
//! demand; the viewer layout of `viz/blueprint.toml` in a blueprint store of its own, one view
//! per view of the layout, each rooted at an entity the recording has; a recording that also
//! streams to a viewer nobody runs still completes and decodes.

#![cfg(feature = "record")]

mod support;

use std::collections::BTreeMap;

use rco::closed_loop::{RunConfig, run};
use rco::record::{LayoutChoice, RecordConfig};
use support::episodes::{doc_short_with_rco, fixture};
use support::rrd::stores;

/// Asserts that the views `which` picks of the built-in layout look at entities `recording`
/// has.
fn views_have_data(
    recording: &BTreeMap<String, usize>,
    which: impl Fn(&rco::record::layout::View) -> bool,
    absent: &[&str],
) {
    let layout = LayoutChoice::Builtin
        .load()
        .expect("valid")
        .expect("a layout");
    let mut checked = 0;
    for v in layout.views().into_iter().filter(|v| which(v)) {
        for path in v.query_paths() {
            if absent.contains(&path.as_str()) {
                continue;
            }
            let want = format!("/{path}");
            assert!(
                recording.keys().any(|p| p.starts_with(&want)),
                "view {:?} wants {want}, which the recording lacks",
                v.name
            );
        }
        checked += 1;
    }
    assert!(checked > 0, "no view checked");
}

/// Rows per entity path of a recording.
fn rows(path: &std::path::Path) -> BTreeMap<String, usize> {
    stores(path).recording
}

#[test]
fn an_episode_recording_reads_back_with_its_rows() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("episode.rrd");
    let config = RunConfig {
        record: RecordConfig {
            path: Some(file.clone()),
            ..Default::default()
        },
        ..doc_short_with_rco(None)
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
    // Every view of the layout but the clean frames' (next test) and the LLM log
    // (tests/llm_closed_loop.rs) looks at something this recording has; the infraction log
    // only once there is one.
    let absent: &[&str] = if r.infractions.is_empty() {
        &["events/infractions"]
    } else {
        &[]
    };
    views_have_data(
        &counts,
        |v| {
            v.origin != "events/llm"
                && !["/clean", "/segmentation", "/depth"]
                    .iter()
                    .any(|end| v.origin.ends_with(end))
        },
        absent,
    );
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

#[test]
fn clean_frames_and_the_viewer_layout_are_in_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("clean.rrd");
    let config = RunConfig {
        record: RecordConfig {
            path: Some(file.clone()),
            clean_frames: true,
            ..Default::default()
        },
        ..doc_short_with_rco(Some(1.5))
    };
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    let s = stores(&file);
    let frames = r.perception_frames as usize;
    assert!(frames >= 10, "{frames}");
    let get = |p: &str| s.recording.get(p).copied().unwrap_or(0);
    for cam in ["left", "front", "right"] {
        for image in ["rgb", "clean", "segmentation", "depth"] {
            assert_eq!(
                get(&format!("/world/cameras/{cam}/{image}")),
                frames,
                "{cam}/{image}: {:?}",
                s.recording
            );
        }
    }
    // The class names and colours for the segmentation, once.
    assert_eq!(get("/world/cameras"), 1);

    // The layout: a viewport, one view per view of viz/blueprint.toml, activated once.
    let layout = LayoutChoice::Builtin
        .load()
        .expect("valid")
        .expect("a layout");
    let views = s
        .blueprint
        .keys()
        .filter(|p| p.starts_with("/view/") && p.matches('/').count() == 2)
        .count();
    assert_eq!(views, layout.views().len(), "{:?}", s.blueprint.keys());
    assert!(s.blueprint.contains_key("/viewport"), "{:?}", s.blueprint);
    assert_eq!(s.activations, 1);
    // The views of the clean frames look at something (the others: the full episode above).
    views_have_data(
        &s.recording,
        |v| {
            ["/clean", "/segmentation", "/depth"]
                .iter()
                .any(|end| v.origin.ends_with(end))
        },
        &[],
    );
}

#[test]
fn a_recording_without_a_layout_has_no_blueprint() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("bare.rrd");
    let config = RunConfig {
        route: fixture("doc_short.toml"),
        max_game_s: Some(0.5),
        record: RecordConfig {
            path: Some(file.clone()),
            layout: LayoutChoice::None,
            ..Default::default()
        },
        ..Default::default()
    };
    run(&config, |_, _, _| {}).expect("episode runs");
    let s = stores(&file);
    assert!(s.blueprint.is_empty(), "{:?}", s.blueprint);
    assert_eq!(s.activations, 0);
    assert!(s.recording.contains_key("/plots/speed_mps"));

    // A broken layout file is an error before the episode starts, naming the file.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "root = { kind = \"vertical\", contents = [] }").expect("write");
    let config = RunConfig {
        record: RecordConfig {
            path: Some(dir.path().join("never.rrd")),
            layout: LayoutChoice::File(bad.clone()),
            ..Default::default()
        },
        ..config
    };
    let err = run(&config, |_, _, _| {}).expect_err("bad layout");
    assert!(format!("{err:#}").contains("bad.toml"), "{err:#}");
}

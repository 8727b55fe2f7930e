//! Protects an episode driven through the HTTP backend: `rco run --reasoner llm` against a local
//! OpenAI-compatible server (which answers with the rules reasoner, so the episode is the one the
//! rules drive), recorded into the replay cache; then the same episode replayed offline from the
//! cache, with the server gone, to the identical state digest. The API key, from the
//! environment only, is sent as a bearer header and appears in no artefact: stdout, stderr, the
//! results file, the cache.

mod support;

use std::path::Path;
use std::process::Command;

use support::fake_llm::{Answer, FakeLlm, Shape};
use support::files::files;

const KEY: &str = "sk-rco-test-7f3a9c1e5b2d4a6f8e0c";

fn rco(args: &[&str], results: &Path) -> (serde_json::Value, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args(["run", "--route"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/doc_short.toml"
        ))
        .args(["--deficit", "pedestrian", "--json", "--reasoner", "llm"])
        .args(["--llm-preset", "openai", "--llm-model", "test-model"])
        .args(["--llm-api-key-env", "RCO_TEST_LLM_KEY"])
        .arg("--results")
        .arg(results)
        .args(args)
        .env("RCO_TEST_LLM_KEY", KEY)
        .env("RUST_LOG", "debug")
        .output()
        .expect("rco runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "rco failed: {stderr}");
    let json = serde_json::from_str(&stdout).expect("one JSON object");
    (json, stdout, stderr)
}

#[test]
fn an_episode_through_http_replays_from_the_cache_and_leaks_no_key() {
    let server = FakeLlm::start(|_, rec| {
        let auth = rec
            .headers
            .iter()
            .find(|(k, _)| k == "authorization")
            .map(|(_, v)| v.as_str());
        if auth == Some(&format!("Bearer {KEY}")) {
            Answer::Rules(Shape::OpenAi)
        } else {
            Answer::Raw(401, vec![], "{\"error\": \"bad key\"}".into())
        }
    });
    let tmp = tempfile::tempdir().expect("tmp");
    let cache = tmp.path().join("cache");
    let cache_arg = cache.display().to_string();
    let results = tmp.path().join("live.json");
    let recording = tmp.path().join("live.rrd");
    let recording_arg = recording.display().to_string();
    let mut args = vec![
        "--llm-base-url",
        &server.base_url,
        "--llm-cache",
        &cache_arg,
    ];
    if cfg!(feature = "record") {
        args.extend(["--record", &recording_arg]);
    }
    let (live, live_out, live_err) = rco(&args, &results);
    let llm = &live["llm"];
    assert!(
        llm["calls"]["hazard_inference"].as_u64().unwrap_or(0) >= 1,
        "{llm}"
    );
    assert_eq!(llm["fallbacks"], 0, "{llm}");
    assert_eq!(
        llm["requests"].as_u64(),
        Some(server.recorded().len() as u64),
        "every request was counted"
    );
    assert!(llm["latency_p95_s"].as_f64().unwrap_or(-1.0) >= 0.0);
    assert!(llm["cost_usd"].as_f64().is_some());
    assert_eq!(live["rco"]["reasoner"], "llm:test-model");
    assert!(
        live["infractions"]
            .as_array()
            .expect("list")
            .iter()
            .all(|i| i["kind"] != "collisions_pedestrian"),
        "the LLM-driven override stopped for the hidden pedestrian: {}",
        live["infractions"]
    );
    // Images went along.
    let first = &server.recorded()[0].body;
    assert!(first.to_string().contains("data:image/jpeg;base64,"));
    drop(server);
    // The recording logged every LLM call: prompt and replies, once each.
    #[cfg(feature = "record")]
    {
        let calls: u64 = llm["calls"]
            .as_object()
            .expect("calls per module")
            .values()
            .filter_map(serde_json::Value::as_u64)
            .sum();
        let s = support::rrd::stores(&recording);
        // The layout's LLM view has its entity.
        assert!(s.blueprint.contains_key("/viewport"));
        assert_eq!(
            s.recording.get("/events/llm").copied().unwrap_or(0) as u64,
            calls,
            "{:?}",
            s.recording
        );
    }

    let replay_results = tmp.path().join("replay.json");
    let (replayed, replay_out, replay_err) = rco(
        &[
            "--llm-base-url",
            "http://127.0.0.1:9/v1",
            "--llm-cache",
            &cache_arg,
            "--llm-replay",
        ],
        &replay_results,
    );
    assert_eq!(replayed["digest"], live["digest"], "replay diverged");
    assert_eq!(replayed["driving_score"], live["driving_score"]);
    assert_eq!(replayed["llm"]["requests"], 0);
    assert_eq!(replayed["llm"]["failures"]["replay_miss"], 0);
    assert!(replayed["llm"]["cache_hits"].as_u64().unwrap_or(0) >= 1);

    // The key is nowhere.
    let mut artefacts = vec![live_out, live_err, replay_out, replay_err];
    for p in [results, replay_results] {
        artefacts.push(std::fs::read_to_string(p).expect("results file"));
    }
    if cfg!(feature = "record") {
        let bytes = std::fs::read(&recording).expect("recording");
        artefacts.push(String::from_utf8_lossy(&bytes).into_owned());
    }
    for p in files(&cache) {
        artefacts
            .push(String::from_utf8_lossy(&std::fs::read(&p).expect("cache file")).into_owned());
    }
    assert!(artefacts.len() > 6, "the cache has entries");
    for a in &artefacts {
        assert!(!a.contains(KEY), "the API key leaked into an artefact");
        assert!(!a.contains("7f3a9c1e5b2d"), "part of the API key leaked");
    }
}

//! Suite files and their episodes: the built-in suites parse and expand to the counts their
//! layout gives (Table 1: 13 × 2 × (1 + 4 + 4) × 3 = 702); unknown keys, bad classes, empty
//! lists, duplicates and LLM-RCO settings without LLM-RCO are errors naming the key; ids and
//! hashes are stable (the same whatever the episode's position) and change with any setting;
//! shards cover every episode exactly once, evenly by expected cost; the schema is printed.

use rco::render::Renderer;
use rco::suite::{self, Shard, Suite};

const TINY: &str = r#"
name = "tiny"
agents = ["aggressive", "cautious"]
seeds = [0, 1]

[[route_sets]]
name = "short"
routes = ["downtown_05", "suburb_03"]

[deficits]
classes = ["pedestrian", "traffic_light"]
fills = ["black", "noise"]

[[configurations]]
name = "no_deficit"

[[configurations]]
name = "deficit_rco"
deficit = true
rco = true
ablate = ["sc"]
step_limit = 5
"#;

fn tiny() -> Suite {
    Suite::parse(TINY, "tiny.toml", None).expect("the tiny suite parses")
}

fn error_of(text: &str) -> String {
    match Suite::parse(text, "bad.toml", None) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn builtin_suites_expand_to_their_layouts() {
    let count = |name: &str| {
        let s = Suite::load(name).expect("built-in suite loads");
        assert!(s.is_builtin());
        suite::expand(&s).expect("expands").len()
    };
    assert_eq!(count("smoke"), 6);
    assert_eq!(count("table1"), 13 * 2 * (1 + 4 + 4) * 3);
    assert_eq!(count("ablation"), 13 * 2 * 6 * 3);
    assert_eq!(count("step_limit"), 13 * 4 * 6 * 3);
    assert_eq!(count("speed_control"), 4 * 3);
    assert_eq!(count("plan_vs_tick"), 13 * 4 * 2 * 3);
}

#[test]
fn expansion_crosses_deficits_only_for_deficit_configurations() {
    let episodes = suite::expand(&tiny()).expect("expands");
    // seeds × agents × (1 + classes × fills) × routes
    assert_eq!(episodes.len(), 2 * 2 * (1 + 2 * 2) * 2);
    let e = &episodes[0];
    assert_eq!(e.id, "short/downtown_05/aggressive/no_deficit/none/seed0");
    assert!(e.rco.is_none());
    let with = episodes
        .iter()
        .find(|e| e.id == "short/suburb_03/cautious/deficit_rco/pedestrian-consistent-noise/seed1")
        .expect("the noise-filled pedestrian episode");
    let config = with.run_config().expect("a run config");
    assert_eq!(config.route, "suburb_03");
    assert_eq!(config.seed, 1);
    assert_eq!(config.deficit.seed, 1);
    let rco = config.rco.expect("LLM-RCO on");
    assert_eq!(rco.config.step_limit, 5);
    assert!(!rco.config.modules.safety_constraints);
    assert!(rco.config.modules.hazard_inference);
    for (k, e) in episodes.iter().enumerate() {
        assert_eq!(e.index, k);
        assert_eq!(e.hash.len(), 16);
        assert!(e.hash.chars().all(|c| c.is_ascii_hexdigit()));
    }
    let mut hashes: Vec<_> = episodes.iter().map(|e| e.hash.clone()).collect();
    hashes.sort();
    hashes.dedup();
    assert_eq!(hashes.len(), episodes.len(), "hashes are unique");
}

#[test]
fn ids_and_hashes_are_stable_and_follow_the_settings() {
    let a = suite::expand(&tiny()).expect("expands");
    let b = suite::expand(&tiny()).expect("expands");
    assert_eq!(a, b, "expansion is deterministic");
    // Another seed list moves the episodes but not their ids or hashes.
    let reordered = TINY.replace("seeds = [0, 1]", "seeds = [1, 0, 7]");
    let c = suite::expand(&Suite::parse(&reordered, "tiny.toml", None).expect("parses"))
        .expect("expands");
    for e in &a {
        let same = c
            .iter()
            .find(|x| x.id == e.id)
            .expect("the episode is still there");
        assert_eq!(same.hash, e.hash, "{}", e.id);
    }
    // Any setting changes every hash.
    let limited = TINY.replace("step_limit = 5", "step_limit = 6");
    let d = suite::expand(&Suite::parse(&limited, "tiny.toml", None).expect("parses"))
        .expect("expands");
    for (x, y) in a.iter().zip(&d) {
        assert_eq!(x.id, y.id);
        if x.configuration == "deficit_rco" {
            assert_ne!(x.hash, y.hash, "{}", x.id);
        } else {
            assert_eq!(x.hash, y.hash, "{}", x.id);
        }
    }
    // Levels of detail change what the cameras draw: every hash, and each episode's run.
    let coarse = suite::expand(
        &Suite::parse(&format!("{TINY}\n[run]\nlod_px = 0.5\n"), "tiny.toml", None)
            .expect("parses"),
    )
    .expect("expands");
    for (x, y) in a.iter().zip(&coarse) {
        assert_ne!(x.hash, y.hash, "{}", x.id);
        let lod = y.run_config().expect("a run").render.lod;
        assert_eq!(lod.map(|b| b.px()), Some(0.5), "{}", y.id);
        assert_eq!(x.run_config().expect("a run").render.lod, None);
    }
    // The renderer draws the cameras too: every hash, and each episode's run.
    let own = suite::expand(
        &Suite::parse(
            &format!("{TINY}\n[run]\nrenderer = \"own\"\n"),
            "tiny.toml",
            None,
        )
        .expect("parses"),
    )
    .expect("expands");
    for (x, y) in a.iter().zip(&own) {
        assert_ne!(x.hash, y.hash, "{}", x.id);
        assert_eq!(
            y.run_config().expect("a run").render.renderer,
            Renderer::Own
        );
        assert_eq!(
            x.run_config().expect("a run").render.renderer,
            Renderer::Mujoco
        );
    }
}

#[test]
fn bad_files_are_errors_naming_the_key() {
    let unknown = error_of(&TINY.replace("seeds = [0, 1]", "seeds = [0, 1]\nseed = 3"));
    assert!(unknown.contains("unknown field `seed`"), "{unknown}");
    let class = error_of(&TINY.replace("\"traffic_light\"]", "\"motorcycle\"]"));
    assert!(
        class.contains("motorcycle") && class.contains("bad.toml"),
        "{class}"
    );
    let none = error_of(&TINY.replace("\"traffic_light\"]", "\"none\"]"));
    assert!(none.contains("deficits.classes"), "{none}");
    let empty = error_of(&TINY.replace("seeds = [0, 1]", "seeds = []"));
    assert!(empty.contains("seeds: must not be empty"), "{empty}");
    let twice = error_of(&TINY.replace("seeds = [0, 1]", "seeds = [0, 0]"));
    assert!(twice.contains("seeds: 0 appears twice"), "{twice}");
    let stray = error_of(&TINY.replace(
        "name = \"no_deficit\"",
        "name = \"no_deficit\"\nstep_limit = 3",
    ));
    assert!(
        stray.contains("configurations.no_deficit.step_limit"),
        "{stray}"
    );
    let name = error_of(&TINY.replace("name = \"tiny\"", "name = \"a b\""));
    assert!(name.contains("name:"), "{name}");
    let route = suite::expand(
        &Suite::parse(
            &TINY.replace("\"suburb_03\"]", "\"nowhere_9\"]"),
            "bad.toml",
            None,
        )
        .expect("parses"),
    )
    .expect_err("an unknown route");
    assert!(route.to_string().contains("nowhere_9"), "{route}");
    let lod = error_of(&format!("{TINY}\n[run]\nlod_px = 0.0\n"));
    assert!(lod.contains("run.lod_px"), "{lod}");
    let renderer = error_of(&format!("{TINY}\n[run]\nrenderer = \"wgpu\"\n"));
    assert!(renderer.contains("wgpu"), "{renderer}");
    let unknown_suite = Suite::load("tabel1").expect_err("no such suite");
    assert!(
        unknown_suite.to_string().contains("table1"),
        "{unknown_suite}"
    );
}

#[test]
fn route_files_are_read_beside_the_suite_file() {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    std::fs::copy(
        fixtures.join("doc_short.toml"),
        dir.path().join("doc_short.toml"),
    )
    .expect("copies the route");
    let text = TINY.replace("\"suburb_03\"]", "\"doc_short.toml\"]");
    let path = dir.path().join("mine.toml");
    std::fs::write(&path, &text).expect("writes the suite");
    let s = Suite::load(path.to_str().expect("a UTF-8 path")).expect("loads");
    let episodes = suite::expand(&s).expect("expands");
    let e = episodes
        .iter()
        .find(|e| e.route == "doc_short")
        .expect("the file's route, by its id");
    assert!(e.route_source.ends_with("doc_short.toml"));
    assert!(std::path::Path::new(&e.route_source).exists());
    // The hash is the route's contents', not its path's.
    let other = tempfile::tempdir().expect("a scratch folder");
    std::fs::copy(
        fixtures.join("doc_short.toml"),
        other.path().join("doc_short.toml"),
    )
    .expect("copies the route");
    std::fs::write(other.path().join("mine.toml"), &text).expect("writes the suite");
    let moved = suite::expand(
        &Suite::load(other.path().join("mine.toml").to_str().expect("UTF-8")).expect("loads"),
    )
    .expect("expands");
    assert_eq!(episodes[1].hash, moved[1].hash);
}

#[test]
fn shards_cover_every_episode_once_and_evenly() {
    let s = Suite::load("table1").expect("loads");
    let episodes = suite::expand(&s).expect("expands");
    let costs: Vec<f64> = episodes.iter().map(suite::expected_cost).collect();
    let total: f64 = costs.iter().sum();
    for n in [1u32, 2, 7, 50] {
        let mut seen = vec![0u32; episodes.len()];
        let mut loads = Vec::new();
        for i in 0..n {
            let part = suite::partition(&costs, Shard::new(i, n).expect("a shard"));
            assert_eq!(
                part,
                suite::partition(&costs, Shard::new(i, n).expect("a shard"))
            );
            assert!(part.windows(2).all(|w| w[0] < w[1]), "in order");
            loads.push(part.iter().map(|&k| costs[k]).sum::<f64>());
            for k in part {
                seen[k] += 1;
            }
        }
        assert!(
            seen.iter().all(|&c| c == 1),
            "{n} shards: each episode once"
        );
        let max_cost = costs.iter().cloned().fold(0.0, f64::max);
        let (lo, hi) = loads
            .iter()
            .fold((f64::MAX, 0.0_f64), |(lo, hi), &l| (lo.min(l), hi.max(l)));
        assert!(
            hi - lo <= max_cost + 1e-9,
            "{n} shards: loads {lo:.0}..{hi:.0} of {total:.0}"
        );
    }
    assert!(Shard::parse("3/3").is_err());
    assert!(Shard::parse("1/0").is_err());
    assert!(Shard::parse("one/2").is_err());
    assert_eq!(
        Shard::parse(" 2/5").expect("parses"),
        Shard::new(2, 5).expect("a shard")
    );
}

#[test]
fn the_schema_describes_the_file() {
    let schema = suite::schema();
    let text = schema.to_string();
    for key in [
        "route_sets",
        "agents",
        "deficits",
        "configurations",
        "seeds",
        "step_limit",
        "ablate",
        "max_game_s",
        "traffic_light",
    ] {
        assert!(text.contains(key), "{key} in the schema");
    }
    assert_eq!(schema["additionalProperties"], serde_json::json!(false));
}

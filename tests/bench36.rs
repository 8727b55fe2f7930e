//! Protects `bench36` and the route generator behind it: the 36 routes load, six per built-in
//! town, 0.8–2.8 km with a mean near 1.5 km, every weather × daylight pair once, at least three
//! scenarios each, every scenario kind on at least four routes and every deficit class
//! exercised by at least eight; each file is exactly what `rco make-route` writes from its own
//! header line, with only the static obstacles `scripts/make-bench36` appends after it; the generator makes valid routes on every town (and on a town written outside
//! the project) and says why when it cannot.
//!
//! The expert's table over bench36 (108 episodes, about 12 minutes here) is ignored by default:
//! `cargo test --release --test bench36 -- --ignored` (`RCO_SEEDS=n`, default 3).

use std::collections::{BTreeMap, BTreeSet};

use rco::deficit::DeficitClass;
use rco::kinds::atmosphere::{Daylight, Weather};
use rco::route::generate::{GenerateError, GenerateOptions, generate, header, to_toml};
use rco::route::{ScenarioKind, benchmark};
use rco::town::{BUILTIN_TOWNS, Town};
use rco::traffic::Density;

#[test]
fn bench36_covers_towns_conditions_scenario_kinds_and_deficit_classes() {
    let routes = benchmark::load("bench36").expect("every bench36 route validates");
    assert_eq!(routes.len(), 36);
    let summaries: Vec<_> = routes.iter().map(|(r, t)| r.summary(t)).collect();
    let mut per_town: BTreeMap<&str, usize> = BTreeMap::new();
    let mut pairs = BTreeSet::new();
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    let mut classes: BTreeMap<String, usize> = BTreeMap::new();
    for s in &summaries {
        *per_town.entry(s.town.as_str()).or_default() += 1;
        assert!(
            (800.0..=2800.0).contains(&s.length_m),
            "{}: {:.0} m",
            s.id,
            s.length_m
        );
        assert!(s.scenarios.len() >= 3, "{}: {:?}", s.id, s.scenarios);
        assert!(
            pairs.insert((s.weather, s.daylight)),
            "{}: weather and daylight repeat",
            s.id
        );
        let distinct: BTreeSet<&str> = s.scenarios.iter().map(|k| k.label()).collect();
        for k in distinct {
            *kinds.entry(k).or_default() += 1;
        }
        for c in &s.exercises {
            *classes.entry(format!("{c:?}")).or_default() += 1;
        }
    }
    let mean = summaries.iter().map(|s| s.length_m).sum::<f64>() / 36.0;
    assert!((1300.0..=1700.0).contains(&mean), "mean {mean:.0} m");
    assert_eq!(pairs.len(), 36, "every weather × daylight pair once");
    for town in rco::route::benchmark::BENCH36_TOWNS {
        assert_eq!(per_town.get(town), Some(&6), "{town}: {per_town:?}");
    }
    for k in ScenarioKind::ALL {
        let n = kinds.get(k.label()).copied().unwrap_or(0);
        assert!(n >= 4, "{} is on {n} routes: {kinds:?}", k.label());
    }
    for c in [
        DeficitClass::TrafficLight,
        DeficitClass::StopSign,
        DeficitClass::Pedestrian,
        DeficitClass::Bicycle,
    ] {
        let n = classes.get(&format!("{c:?}")).copied().unwrap_or(0);
        assert!(n >= 8, "{c:?} is exercised by {n} routes: {classes:?}");
    }
}

/// The options a generated file's header line names.
fn options_from_header(text: &str) -> GenerateOptions {
    let line = text.lines().next().expect("a header line");
    let cmd = line
        .split('`')
        .nth(1)
        .and_then(|c| c.strip_prefix("rco make-route "))
        .unwrap_or_else(|| panic!("not a make-route header: {line}"));
    let words: Vec<&str> = cmd.split_whitespace().collect();
    let flag = |name: &str| -> String {
        let i = words
            .iter()
            .position(|w| *w == name)
            .unwrap_or_else(|| panic!("{name} missing from {line}"));
        words[i + 1].to_owned()
    };
    let value = |name: &str| serde_json::Value::String(flag(name));
    GenerateOptions {
        id: flag("--id"),
        town_ref: flag("--town"),
        seed: flag("--seed").parse().expect("seed"),
        length_m: flag("--length-m").parse().expect("length"),
        kinds: flag("--scenarios")
            .split(',')
            .map(|k| serde_json::from_value(serde_json::Value::String(k.into())).expect("kind"))
            .collect(),
        weather: serde_json::from_value(value("--weather")).expect("weather"),
        daylight: serde_json::from_value(value("--daylight")).expect("daylight"),
        density: serde_json::from_value(value("--density")).expect("density"),
    }
}

/// The line before what `scripts/make-bench36` appends to a generated route.
const APPENDED: &str = "# Appended by scripts/make-bench36 after generation.";

#[test]
fn every_bench36_file_is_what_make_route_writes_from_its_header() {
    let mut towns: BTreeMap<String, Town> = BTreeMap::new();
    for (id, text) in benchmark::BENCH36 {
        let opts = options_from_header(text);
        assert_eq!(opts.id, id);
        let town = towns
            .entry(opts.town_ref.clone())
            .or_insert_with(|| Town::load(&opts.town_ref).expect("town"));
        let spec = generate(town, &opts).unwrap_or_else(|e| panic!("{id}: {e}"));
        // What the script appends after generation: static obstacles only.
        let (generated, appended) = match text.split_once(APPENDED) {
            // The script writes a blank line before what it appends.
            Some((g, a)) => (g.strip_suffix('\n').unwrap_or(g), a),
            None => (text, ""),
        };
        assert_eq!(
            to_toml(&spec, &header(&opts)),
            generated,
            "{id} differs from what scripts/make-bench36 writes: regenerate it"
        );
        let appended_kinds: Vec<&str> = appended
            .lines()
            .filter_map(|l| l.strip_prefix("kind = "))
            .collect();
        assert!(
            appended_kinds.iter().all(|k| *k == "\"static_obstacle\""),
            "{id}: only static obstacles are appended: {appended_kinds:?}"
        );
    }
}

fn options(id: &str, town_ref: &str, seed: u64, length_m: f64) -> GenerateOptions {
    GenerateOptions {
        id: id.into(),
        town_ref: town_ref.into(),
        seed,
        length_m,
        kinds: vec![],
        weather: Weather::Clear,
        daylight: Daylight::Noon,
        density: Density::Medium,
    }
}

#[test]
fn make_route_walks_every_town_into_a_valid_route_and_says_why_it_cannot() {
    for (name, _) in BUILTIN_TOWNS {
        let town = Town::load(name).expect("town");
        for seed in 0..4 {
            let opts = options("gen", name, seed, 700.0);
            let spec = generate(&town, &opts).unwrap_or_else(|e| panic!("{name} {seed}: {e}"));
            let text = to_toml(&spec, "");
            let route = rco::route::Route::from_text("gen.toml", &text, &town)
                .unwrap_or_else(|e| panic!("{name} {seed}: {e}\n{text}"));
            assert!(route.plan.length_m() >= 699.0, "{name} {seed}");
            // A waypoint after every junction, its command the turn taken there.
            let commands: Vec<String> = spec.waypoints[1..]
                .iter()
                .map(|w| format!("{:?}", w.command))
                .filter(|c| c != "FollowLane")
                .collect();
            let turns: Vec<String> = route
                .plan
                .junctions
                .iter()
                .map(|j| format!("{:?}", j.turn))
                .collect();
            assert_eq!(commands, turns, "{name} {seed}");
            let again = generate(&town, &opts).expect("again");
            assert_eq!(
                to_toml(&again, ""),
                text,
                "{name} {seed}: not deterministic"
            );
        }
    }
    // A town written outside the project, by path, with scenarios placed on it.
    let outside = format!(
        "{}/tests/fixtures/outside/town.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let town = Town::load(&outside).expect("outside town");
    let mut opts = options("outside_gen", &outside, 7, 900.0);
    opts.kinds = vec![ScenarioKind::CyclistCrossing, ScenarioKind::SlowLeadVehicle];
    let spec = generate(&town, &opts).unwrap_or_else(|e| panic!("outside: {e}"));
    let kinds: Vec<ScenarioKind> = spec.scenarios.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [ScenarioKind::CyclistCrossing, ScenarioKind::SlowLeadVehicle]
    );
    // What cannot be had is an error that says what.
    let oldtown = Town::load("oldtown").expect("oldtown");
    let mut no_signal = options("x", "oldtown", 0, 600.0);
    no_signal.kinds = vec![ScenarioKind::RedLight];
    assert!(matches!(
        generate(&oldtown, &no_signal),
        Err(GenerateError::NoPlace {
            kind: "red_light",
            ..
        })
    ));
    assert!(matches!(
        generate(&oldtown, &options("x", "oldtown", 0, 50_000.0)),
        Err(GenerateError::TooLong { .. })
    ));
    assert!(matches!(
        generate(&oldtown, &options("x", "oldtown", 0, f64::NAN)),
        Err(GenerateError::BadLength(_))
    ));
}

#[test]
#[ignore = "heavy: 108 expert episodes, about 12 minutes; run with --ignored"]
fn the_expert_drives_every_bench36_route_on_three_seeds() {
    use rco::agent::AgentKind;
    use rco::closed_loop::{RunConfig, run};
    let seeds: u64 = std::env::var("RCO_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let jobs: Vec<(&str, u64)> = benchmark::BENCH36
        .iter()
        .flat_map(|(id, _)| (0..seeds).map(move |s| (*id, s)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(id, seed)) = jobs.get(k) else {
                        break;
                    };
                    let config = RunConfig {
                        route: id.into(),
                        agent: AgentKind::Expert,
                        seed,
                        ..Default::default()
                    };
                    let r = run(&config, |_, _, _| {}).expect("episode runs");
                    eprintln!(
                        "{id} seed {seed}: RC {:.1} IS {:.3} ({}, {:.0} s)",
                        r.route_completion, r.infraction_score, r.status, r.game_time_s
                    );
                    if (r.route_completion < 95.0 || r.infraction_score < 0.9)
                        && let Ok(mut f) = failures.lock()
                    {
                        f.push(format!(
                            "{id} seed {seed}: RC {:.1} IS {:.3} {:?}",
                            r.route_completion, r.infraction_score, r.infractions
                        ));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap_or_default();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

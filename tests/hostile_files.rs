//! Protects rco against hostile town and route files: generated files (proptest) with zeros,
//! negatives, NaN, infinities, huge sizes, unknown names and degenerate geometry give an error
//! or a world — never a panic, never a hang (each case runs under a watchdog) — and the
//! reported cases of the issue are errors that name the key.

use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;

/// Runs `f` on a thread; a panic or more than `secs` seconds fails the case.
fn settles<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(Ok(v)) => v,
        Ok(Err(_)) => panic!("panicked on:\n{what}"),
        Err(_) => panic!("did not finish in {secs} s on:\n{what}"),
    }
}

/// A TOML float: NaN and the infinities as TOML writes them.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// Mostly sensible numbers in `lo..hi` (so that many files get as far as building a world),
/// sometimes the hostile ones.
fn number(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        150 => lo..hi,
        1 => Just(0.0),
        1 => Just(-3.5),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e12),
    ]
}

fn count(lo: u32, hi: u32) -> impl Strategy<Value = u32> {
    prop_oneof![30 => lo..hi, 1 => Just(0u32), 1 => Just(100_000u32)]
}

/// A `[min, max]` pair: mostly ordered, sometimes not, sometimes hostile.
fn pair(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    let ordered = (lo..hi, 0.0..(hi - lo)).prop_map(|(a, d)| [a, a + d]);
    let any = (number(lo, hi), number(lo, hi)).prop_map(|(a, b)| [a, b]);
    prop_oneof![12 => ordered, 1 => any]
        .prop_map(|[a, b]| format!("[{}, {}]", toml_float(a), toml_float(b)))
}

fn town_file() -> impl Strategy<Value = String> {
    let header = (
        number(2.5, 5.0),
        prop_oneof![20 => 1u32..5, 1 => Just(0u32), 1 => Just(5u32)],
        number(20.0, 80.0),
        number(0.0, 4.0),
        any::<bool>(),
        any::<bool>(),
    );
    let grid = (
        count(1, 4),
        count(1, 4),
        number(30.0, 250.0),
        number(30.0, 250.0),
        pair(-200.0, 200.0),
        prop::sample::select(vec!["none", "signal", "all_way_stop"]),
    );
    let node = (
        pair(-300.0, 300.0),
        prop::sample::select(vec!["none", "signal"]),
    );
    // Mostly two different nodes, now and then the same one twice.
    let road = (
        0usize..8,
        prop_oneof![8 => 1usize..8, 1 => Just(0usize)],
        prop::collection::vec(number(0.15, 0.85), 0..3),
        prop::option::of(number(-400.0, 400.0)),
    );
    let scenery = (
        pair(5.0, 40.0),
        pair(1.0, 30.0),
        pair(1.0, 40.0),
        pair(0.0, 20.0),
        number(0.0, 5.0),
        number(2.0, 40.0),
        number(2.0, 20.0),
        number(0.0, 1.0),
    );
    (
        header,
        prop::collection::vec(grid, 0..2),
        prop::collection::vec(node, 0..4),
        prop::collection::vec(road, 0..5),
        scenery,
        (number(1.0, 30.0), number(0.5, 5.0)),
    )
        .prop_map(|(h, grids, nodes, roads, sc, signal)| {
            let mut t = format!(
                "name = \"hostile\"\nlane_width_m = {}\n[road_defaults]\nlanes_per_direction = {}\n\
                 speed_limit_kmh = {}\nsidewalk_m = {}\nparking = {}\nbike_lane = {}\n\
                 [signal_defaults]\ngreen_s = {}\nyellow_s = {}\nall_red_s = 2\n",
                toml_float(h.0),
                h.1,
                toml_float(h.2),
                toml_float(h.3),
                h.4,
                h.5,
                toml_float(signal.0),
                toml_float(signal.1),
            );
            let mut ids: Vec<String> = Vec::new();
            for (i, g) in grids.iter().enumerate() {
                t += &format!(
                    "[[grids]]\nprefix = \"g{i}_\"\nrows = {}\ncolumns = {}\nspacing_x_m = {}\n\
                     spacing_y_m = {}\norigin = {}\ncontrol = \"{}\"\n",
                    g.0,
                    g.1,
                    toml_float(g.2),
                    toml_float(g.3),
                    g.4,
                    g.5
                );
                ids.push(format!("g{i}_0_0"));
                ids.push(format!("g{i}_0_1"));
            }
            for (i, n) in nodes.iter().enumerate() {
                t += &format!(
                    "[[nodes]]\nid = \"n{i}\"\nat = {}\ncontrol = \"{}\"\n",
                    n.0, n.1
                );
                ids.push(format!("n{i}"));
            }
            // An unknown node now and then: always when there is no other.
            if ids.is_empty() || roads.len() == 4 {
                ids.push("nowhere".into());
            }
            for (a, b, cw, arc) in &roads {
                let cw: Vec<String> = cw.iter().map(|f| toml_float(*f)).collect();
                t += &format!(
                    "[[roads]]\nfrom = \"{}\"\nto = \"{}\"\ncrosswalks_at = [{}]\n",
                    ids[a % ids.len()],
                    ids[(a + b) % ids.len()],
                    cw.join(", ")
                );
                if let Some(r) = arc {
                    t += &format!("arc_radius_m = {}\n", toml_float(*r));
                }
            }
            t += &format!(
                "[scenery]\nbuilding_frontage_m = {}\nbuilding_depth_m = {}\nbuilding_height_m = {}\n\
                 building_gap_m = {}\nbuilding_setback_m = {}\ntree_spacing_m = {}\n\
                 parked_car_spacing_m = {}\nparked_car_probability = {}\n",
                sc.0,
                sc.1,
                sc.2,
                sc.3,
                toml_float(sc.4),
                toml_float(sc.5),
                toml_float(sc.6),
                toml_float(sc.7)
            );
            t
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_town_file_gives_an_error_or_a_world(text in town_file()) {
        let shown = text.clone();
        settles(20, &shown, move || {
            if let Ok(town) = rco::town::Town::from_text("hostile.toml", &text) {
                let atmosphere = rco::kinds::atmosphere::Atmosphere::new(
                    rco::kinds::atmosphere::Weather::Clear,
                    rco::kinds::atmosphere::Daylight::Noon,
                );
                let mjcf = town.compile(&atmosphere, rco::town::ActorPool::default(), 0);
                assert!(!mjcf.main_xml.is_empty());
            }
        });
    }
}

fn waypoint_text(at: &str, command: &str) -> String {
    format!("[[waypoints]]\nat = {at}\ncommand = \"{command}\"\n")
}

/// Waypoints: two along one driving lane (a route that plans), then more on lanes or hostile.
fn waypoints(lane_points: Vec<[[f64; 2]; 2]>) -> impl Strategy<Value = Vec<String>> {
    let points: Vec<[f64; 2]> = lane_points.iter().flatten().copied().collect();
    let at = prop_oneof![
        2 => prop::sample::select(points).prop_map(|p| format!("[{}, {}]", p[0], p[1])),
        1 => pair(-500.0, 500.0),
    ];
    let command = prop::sample::select(vec!["follow_lane", "left", "right", "straight"]);
    let more = prop::collection::vec((at, command), 0..3);
    let start = prop::sample::select(lane_points);
    (start, more, 0usize..8).prop_map(|(lane, more, shape)| {
        let fmt = |p: [f64; 2]| format!("[{}, {}]", p[0], p[1]);
        let mut out = match shape {
            // No waypoint, one, or the same one twice.
            0 => vec![],
            1 => vec![waypoint_text(&fmt(lane[0]), "follow_lane")],
            2 => vec![waypoint_text(&fmt(lane[0]), "follow_lane"); 2],
            _ => vec![
                waypoint_text(&fmt(lane[0]), "follow_lane"),
                waypoint_text(&fmt(lane[1]), "follow_lane"),
            ],
        };
        out.extend(more.iter().map(|(at, c)| waypoint_text(at, c)));
        out
    })
}

fn route_file(lane_points: Vec<[[f64; 2]; 2]>) -> impl Strategy<Value = String> {
    let scenario = (
        prop::sample::select(vec![
            "dynamic_object_crossing",
            "cyclist_crossing",
            "red_light",
            "stop_cross_traffic",
            "slow_lead_vehicle",
            "red_light_runner",
            "pedestrian_at_turn",
            "parking_cut_in",
            "hard_braking_lead",
        ]),
        number(0.0, 600.0),
    );
    (
        waypoints(lane_points),
        prop::collection::vec(scenario, 0..3),
        prop::sample::select(vec!["none", "low", "high"]),
    )
        .prop_map(|(wps, scs, density)| {
            let mut t = format!(
                "id = \"hostile\"\ntown = \"suburb\"\nweather = \"clear\"\ndaylight = \"noon\"\n\
                 density = \"{density}\"\n"
            );
            for w in wps {
                t += &w;
            }
            for (kind, at) in scs {
                t += &format!(
                    "[[scenarios]]\nkind = \"{kind}\"\nat_m = {}\n",
                    toml_float(at)
                );
            }
            t
        })
}

fn suburb() -> &'static rco::town::Town {
    static TOWN: std::sync::OnceLock<rco::town::Town> = std::sync::OnceLock::new();
    TOWN.get_or_init(|| rco::town::Town::load("suburb").expect("suburb loads"))
}

/// Two points on each driving lane of the suburb, at a quarter and three quarters of it.
fn lane_points() -> Vec<[[f64; 2]; 2]> {
    let net = &suburb().network;
    let round = |p: [f64; 2]| {
        [
            (p[0] * 100.0).round() / 100.0,
            (p[1] * 100.0).round() / 100.0,
        ]
    };
    net.lanes
        .iter()
        .filter(|l| l.kind == rco::town::LaneKind::Driving && l.path.length_m() > 40.0)
        .take(40)
        .map(|l| {
            let n = l.path.length_m();
            [
                round(l.path.point_at(n * 0.25)),
                round(l.path.point_at(n * 0.75)),
            ]
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_route_file_gives_an_error_or_a_route(text in route_file(lane_points())) {
        let shown = text.clone();
        settles(20, &shown, move || {
            if let Ok(route) = rco::route::Route::from_text("hostile.toml", &text, suburb()) {
                assert!(route.plan.length_m() > 0.0);
            }
        });
    }
}

/// The town error for `text` (which must not build).
fn town_error(text: &str) -> String {
    match rco::town::Town::from_text("hostile.toml", text) {
        Ok(_) => panic!("built a town from:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const SMALL: &str = "name = \"t\"\n[[nodes]]\nid = \"a\"\nat = [0, 0]\n[[nodes]]\nid = \"b\"\nat = [200, 0]\n[[roads]]\nfrom = \"a\"\nto = \"b\"\n";

#[test]
fn the_reported_hostile_towns_are_errors_naming_the_key() {
    let cases = [
        (
            "[scenery]\nbuilding_frontage_m = [0, 0]\nbuilding_gap_m = [0, 0]\n",
            "building_frontage_m",
        ),
        (
            "[scenery]\nparked_car_probability = nan\n",
            "parked_car_probability",
        ),
        (
            "[scenery]\nbuilding_height_m = [5, inf]\n",
            "building_height_m",
        ),
        ("[scenery]\ntree_spacing_m = 0.000001\n", "tree_spacing_m"),
        ("lane_width_m = -3.5\n", "lane_width_m"),
        (
            "[traffic]\nslow_vehicle_share = 1.5\n",
            "traffic.slow_vehicle_share",
        ),
        (
            "[traffic]\nslow_speed_factor = [0.7, 0.5]\n",
            "traffic.slow_speed_factor",
        ),
        ("[traffic]\nslow_lorries = 1\n", "slow_lorries"),
    ];
    for (extra, key) in cases {
        // Top-level keys go before the first table.
        let text = if extra.starts_with('[') {
            format!("{SMALL}{extra}")
        } else {
            format!("{extra}{SMALL}")
        };
        let shown = text.clone();
        let e = settles(20, &shown, move || town_error(&text));
        assert!(e.contains(key), "{key}: {e}");
    }
    let nan_at = SMALL.replace("at = [200, 0]", "at = [nan, 0]");
    let e = settles(20, &nan_at.clone(), move || town_error(&nan_at));
    assert!(e.contains("nodes[1] (b).at"), "{e}");
    let huge = "name = \"t\"\n[[grids]]\nprefix = \"g\"\nrows = 100000\ncolumns = 100000\nspacing_x_m = 100\nspacing_y_m = 100\n".to_owned();
    let e = settles(20, &huge.clone(), move || town_error(&huge));
    assert!(e.contains("rows = 100000") && e.contains("1..=32"), "{e}");
}

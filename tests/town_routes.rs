//! Protects the towns and routes: every built-in route validates against its town's lane
//! graph, lengths and scenarios are as the suite needs, weather × daylight pairs are distinct,
//! the towns have their characters, and broken route or town files are errors that name the
//! file and the waypoint.

use std::collections::BTreeSet;

use rco::route::{LoadRouteError, Route, builtin_routes};
use rco::town::{LaneKind, Town};

#[test]
fn builtin_routes_validate_with_lengths_scenarios_and_distinct_conditions() {
    let routes = builtin_routes().expect("every route validates");
    assert!(routes.len() >= 12);
    let mut pairs = BTreeSet::new();
    let mut towns = BTreeSet::new();
    for (route, _) in &routes {
        let s = route.summary();
        assert!(
            (500.0..=2000.0).contains(&s.length_m),
            "{}: {} m",
            s.id,
            s.length_m
        );
        assert!(s.scenarios.len() >= 2, "{}: {:?}", s.id, s.scenarios);
        assert!(
            pairs.insert((s.weather, s.daylight)),
            "{}: weather and daylight repeat",
            s.id
        );
        assert!(s.junctions >= 2, "{}: only {} junctions", s.id, s.junctions);
        towns.insert(s.town.clone());
    }
    assert!(towns.len() >= 3);
}

#[test]
fn towns_have_their_character_and_enough_lanes() {
    let downtown = Town::load("downtown").expect("loads");
    let suburb = Town::load("suburb").expect("loads");
    let arterial = Town::load("arterial").expect("loads");
    assert!(downtown.network.signals.len() >= 6 && downtown.network.stop_signs.is_empty());
    assert!(suburb.network.stop_signs.len() >= 8 && suburb.network.signals.len() <= 2);
    assert!(
        arterial
            .network
            .lanes
            .iter()
            .any(|l| l.kind == LaneKind::Bike)
    );
    let midblock = arterial
        .network
        .crosswalks
        .iter()
        .filter(|c| c.signal.is_none())
        .count();
    assert!(midblock >= 3, "{midblock} unsignalised crosswalks");
    let total_km: f64 = [&downtown, &suburb, &arterial]
        .iter()
        .map(|t| t.network.lane_length_m())
        .sum::<f64>()
        / 1000.0;
    assert!(total_km >= 6.0, "{total_km} km of lanes");
    // Four-way and T junctions both exist.
    let degrees: BTreeSet<usize> = [&downtown, &suburb, &arterial]
        .iter()
        .flat_map(|t| t.network.nodes.iter().map(|n| n.arms.len()))
        .collect();
    assert!(degrees.contains(&3) && degrees.contains(&4), "{degrees:?}");
}

fn route_text(waypoints: &str) -> String {
    format!(
        "id = \"broken\"\ntown = \"downtown\"\nweather = \"clear\"\ndaylight = \"noon\"\n{waypoints}"
    )
}

#[test]
fn an_off_road_waypoint_is_named() {
    let town = Town::load("downtown").expect("loads");
    let text = route_text(
        "[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [60, 50]\ncommand = \"follow_lane\"\n",
    );
    let err = Route::from_text("worlds/routes/broken.toml", &text, &town).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("broken.toml") && msg.contains("waypoint 1 (60.0, 50.0)"),
        "{msg}"
    );
}

#[test]
fn a_command_that_disagrees_with_the_lanes_is_named() {
    let town = Town::load("downtown").expect("loads");
    // Straight through d0_1 but the command says left.
    let text = route_text(
        "[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [195, -5.25]\ncommand = \"left\"\n",
    );
    let err = Route::from_text("worlds/routes/broken.toml", &text, &town).unwrap_err();
    assert!(
        err.to_string().contains("waypoint 1") && err.to_string().contains("Straight"),
        "{err}"
    );
}

#[test]
fn unknown_keys_and_misplaced_scenarios_are_errors() {
    let town = Town::load("downtown").expect("loads");
    let text = route_text(
        "colour = \"red\"\n[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [195, -5.25]\n",
    );
    assert!(matches!(
        Route::from_text("r.toml", &text, &town),
        Err(LoadRouteError::Parse { .. })
    ));
    let text = route_text(
        "[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [195, -5.25]\ncommand = \"straight\"\n[[scenarios]]\nkind = \"dynamic_object_crossing\"\nat_m = 115\n",
    );
    let err = Route::from_text("r.toml", &text, &town).unwrap_err();
    assert!(err.to_string().contains("inside a junction"), "{err}");
}

#[test]
fn the_meeting_scenarios_are_refused_where_their_route_cannot_stage_them() {
    let town = Town::load("downtown").expect("loads");
    // East along the bottom row, straight through a T-junction: no crossing road, no turn.
    let straight = "[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [195, -5.25]\ncommand = \"straight\"\n";
    for (kind, at_m, says) in [
        (
            "red_light_runner",
            20.0,
            "crossing road runs straight across",
        ),
        ("pedestrian_at_turn", 20.0, "turns left or right"),
        ("parking_cut_in", 115.0, "must be on a road"),
        ("hard_braking_lead", 150.0, "60 m of route after it"),
    ] {
        let text = route_text(&format!(
            "{straight}[[scenarios]]\nkind = \"{kind}\"\nat_m = {at_m}\n"
        ));
        let err = Route::from_text("r.toml", &text, &town).unwrap_err();
        assert!(
            err.to_string().contains(says) && err.to_string().contains(kind),
            "{kind}: {err}"
        );
    }
    // The same kinds where the route can stage them load.
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/scenario_kinds/downtown_kinds.toml"
    );
    let (route, _) = Route::load(fixture).expect("the fixture loads");
    assert_eq!(route.spec.scenarios.len(), 4);
}

#[test]
fn broken_town_files_are_errors() {
    let err = Town::from_text("t.toml", "name = \"t\"\nbogus = 1\n").unwrap_err();
    assert!(
        err.to_string().contains("t.toml") && err.to_string().contains("bogus"),
        "{err}"
    );
    let err = Town::from_text(
        "t.toml",
        "name = \"t\"\n[[roads]]\nfrom = \"a\"\nto = \"b\"\n",
    )
    .unwrap_err();
    assert!(err.to_string().contains("unknown node a"), "{err}");
}

#[test]
fn a_route_file_with_a_syntax_error_says_so_not_missing_town() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("broken.toml");
    std::fs::write(
        &path,
        "id = \"broken\"\ntown = \"downtown\"\nweather = \"clear\n",
    )
    .expect("write");
    let err = Route::load(&path.display().to_string())
        .unwrap_err()
        .to_string();
    assert!(!err.contains("missing `town`"), "{err}");
    assert!(
        err.contains("broken.toml") && err.contains("line 3"),
        "{err}"
    );
}

#[test]
fn a_route_that_leads_nowhere_is_an_error() {
    let town = Town::load("downtown").expect("loads");
    let text = route_text("[[waypoints]]\nat = [15, -5.25]\n[[waypoints]]\nat = [15, -5.25]\n");
    let err = Route::from_text("r.toml", &text, &town)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("waypoint 1") && err.contains("lead somewhere"),
        "{err}"
    );
}

#[test]
fn a_route_finds_its_town_file_beside_it() {
    // The fixture's route names `town = "town.toml"`; the tests run in the package root, where
    // there is no such file: it is found beside the route.
    assert!(!std::path::Path::new("town.toml").exists());
    let (route, town) = Route::load("tests/fixtures/outside/route.toml").expect("route loads");
    assert_eq!(town.spec.name, "bikeville");
    assert!(route.plan.length_m() > 800.0, "{}", route.plan.length_m());
    let signals = route
        .plan
        .junctions
        .iter()
        .filter(|j| {
            matches!(
                town.network.lanes[j.incoming_lane].end_control,
                rco::town::network::EndControl::Signal { .. }
            )
        })
        .count();
    let stops = route
        .plan
        .junctions
        .iter()
        .filter(|j| {
            matches!(
                town.network.lanes[j.incoming_lane].end_control,
                rco::town::network::EndControl::Stop { .. }
            )
        })
        .count();
    assert_eq!((signals, stops), (2, 3), "signals and stops on the route");
}

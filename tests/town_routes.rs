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
    for (route, town) in &routes {
        let s = route.summary(town);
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

/// The deflection at a bend node (two roads), in degrees: 0 where the road runs straight on.
fn bend_deg(n: &rco::town::network::Node) -> Option<f64> {
    let [(_, a), (_, b)] = n.arms.as_slice() else {
        return None;
    };
    let cos = -(a[0] * b[0] + a[1] * b[1]);
    Some(cos.clamp(-1.0, 1.0).acos().to_degrees())
}

#[test]
fn the_new_towns_have_their_character() {
    // Hillside: curving streets (polylines through via points), T-junctions and a signal.
    let hillside = Town::load("hillside").expect("loads");
    let bends = hillside
        .network
        .nodes
        .iter()
        .filter_map(bend_deg)
        .filter(|d| (15.0..=60.0).contains(d))
        .count();
    assert!(bends >= 6, "{bends} bends of 15-60 degrees");
    assert!(hillside.network.signals.len() == 1 && hillside.network.stop_signs.len() >= 4);
    // Expressway: three lanes each way at 80 km/h, a junction-free stretch of 450 m or more.
    let expressway = Town::load("expressway").expect("loads");
    let fast = expressway
        .network
        .roads
        .iter()
        .filter(|r| r.spec.lanes_per_direction == 3 && r.spec.speed_limit_mps > 79.0 / 3.6)
        .map(|r| r.length_m - r.clear_from_m - r.clear_to_m)
        .fold(0.0, f64::max);
    assert!(fast >= 450.0, "longest free three-lane stretch {fast:.0} m");
    assert_eq!(expressway.network.signals.len(), 2);
    // Old town: narrow one-lane streets, short blocks, stop signs at every junction.
    let oldtown = Town::load("oldtown").expect("loads");
    let net = &oldtown.network;
    assert!(net.lane_width_m <= 3.0);
    assert!(net.roads.iter().all(|r| r.spec.lanes_per_direction == 1));
    let junctions = net.nodes.iter().filter(|n| n.arms.len() >= 3).count();
    let stopped = net
        .nodes
        .iter()
        .enumerate()
        .filter(|(i, n)| n.arms.len() >= 3 && net.stop_signs.iter().any(|s| s.node == *i))
        .count();
    assert!(
        junctions >= 12 && stopped == junctions,
        "{stopped} of {junctions}"
    );
    let short = net.roads.iter().filter(|r| r.length_m < 80.0).count();
    assert!(short >= 20, "{short} blocks under 80 m");
}

#[test]
fn a_road_along_an_arc_keeps_its_lanes_on_the_circle() {
    // A half circle of radius 100 m from (100, 0) to (-100, 0), bending left (through the north).
    let text = r#"
name = "arc"
lane_width_m = 3.5
[[nodes]]
id = "a"
at = [100, 0]
[[nodes]]
id = "b"
at = [-100, 0]
[[roads]]
from = "a"
to = "b"
arc_radius_m = 100
"#;
    let town = Town::from_text("arc.toml", text).expect("builds");
    let net = &town.network;
    assert!(net.roads.len() >= 8, "{} pieces", net.roads.len());
    // Every lane point lies in the band the lanes' centres (±1.75 m) sweep around the circle,
    // less the sagitta of a piece's chord where the straight pieces cut inside it.
    let pieces = net.roads.len() as f64;
    let sagitta = 100.0 * (1.0 - (std::f64::consts::PI / (2.0 * pieces)).cos());
    let mut north = 0;
    // (Not the turns around at the two dead ends, which reach past the arc's ends.)
    let around = |l: &&rco::town::network::Lane| l.turn == Some(rco::town::network::Turn::UTurn);
    for l in net
        .lanes
        .iter()
        .filter(|l| l.kind != LaneKind::Bike && !around(l))
    {
        for p in l.path.points() {
            let r = p[0].hypot(p[1]);
            assert!(
                r > 100.0 - 1.75 - sagitta - 0.3 && r < 100.0 + 1.75 + 0.3,
                "lane {} point {p:?} at {r:.2} m from the centre",
                l.id
            );
            north += usize::from(p[1] > 0.0);
        }
    }
    assert!(north > 0, "the arc passes north of its chord");
    // A right bend passes south instead; `via` and `arc_radius_m` are not both given; the ends
    // of an arc are at most its diameter apart.
    let right = Town::from_text(
        "arc.toml",
        &text.replace(
            "= 100
", "= -100
",
        ),
    )
    .expect("builds");
    assert!(right.network.nodes.iter().all(|n| n.spec.at[1] <= 1e-6));
    let both = text.replace("arc_radius_m = 100", "arc_radius_m = 100\nvia = [[0, 100]]");
    let err = Town::from_text("arc.toml", &both).unwrap_err().to_string();
    assert!(err.contains("both `via` and `arc_radius_m`"), "{err}");
    let tight = text.replace("arc_radius_m = 100", "arc_radius_m = 60");
    let err = Town::from_text("arc.toml", &tight).unwrap_err().to_string();
    assert!(err.contains("more than the diameter"), "{err}");
}

#[test]
fn a_road_through_via_points_is_a_polyline_of_straight_pieces() {
    let text = r#"
name = "via"
[[nodes]]
id = "a"
at = [0, 0]
[[nodes]]
id = "b"
at = [200, 0]
[[roads]]
from = "a"
to = "b"
via = [[60, 30], [140, 30]]
crosswalks_at = [0.5]
"#;
    let town = Town::from_text("via.toml", text).expect("builds");
    let net = &town.network;
    assert_eq!(net.roads.len(), 3, "three straight pieces");
    let ids: Vec<&str> = net.nodes.iter().map(|n| n.spec.id.as_str()).collect();
    assert!(ids.contains(&"a~b~1") && ids.contains(&"a~b~2"), "{ids:?}");
    // The crosswalk at half the whole length falls on the middle piece, at its middle.
    assert_eq!(net.crosswalks.len(), 1);
    let c = net.crosswalks[0].centre;
    assert!(
        (c[0] - 100.0).abs() < 0.5 && (c[1] - 30.0).abs() < 0.5,
        "{c:?}"
    );
    // Every lane runs through the bends: a driving lane's path is connected end to end.
    let lane = net
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Driving && l.road == Some(0))
        .expect("a lane");
    assert!(!lane.successors.is_empty() || !lane.predecessors.is_empty());
    // A via piece shorter than 30 m is refused like any short road, naming the bend nodes.
    let short = text.replace("[[60, 30], [140, 30]]", "[[60, 30], [80, 30]]");
    let err = Town::from_text("via.toml", &short).unwrap_err();
    assert!(
        err.to_string().contains("a~b~1-a~b~2") && err.to_string().contains("30 m"),
        "{err}"
    );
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

#[test]
fn a_route_centre_line_follows_its_lanes_through_waypoints_in_the_middle_of_a_lane() {
    // A waypoint in the middle of a lane once ended the route's piece on that lane there, and
    // the centre line cut straight from it to the next piece (a chord across a curve). Every
    // step of the centre line is now a lane's own sample (2 m) or a lane change (about 9 m).
    let mut routes = builtin_routes().expect("built-in routes");
    routes.extend(rco::route::benchmark::load("bench36").expect("bench36"));
    for (route, _) in &routes {
        let points = route.plan.path.points();
        let longest = points
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .fold(0.0, f64::max);
        assert!(longest < 10.0, "{}: a {longest:.1} m step", route.spec.id);
        // The pieces cover the route end to end.
        let covered: f64 = route
            .plan
            .pieces
            .iter()
            .map(|p| p.to_s_m - p.from_s_m)
            .sum();
        assert!(
            covered > 0.9 * route.plan.length_m(),
            "{}: pieces cover {covered:.0} of {:.0} m",
            route.spec.id,
            route.plan.length_m()
        );
    }
}

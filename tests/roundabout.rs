//! Protects the roundabout junction type: its connectors go counter-clockwise round the island
//! and never over it, every exit is reachable from every entry, the ways that share the ring
//! conflict (entering traffic gives way to traffic on it), the sidewalk goes round it, a town
//! file that asks for an impossible roundabout is an error that says why, a roundabout written
//! as a user might (five uneven roads, a bike lane, an arc) builds and carries traffic without
//! collisions, and `meadow_01` goes through both of `meadow`'s roundabouts (the expert drives
//! it clean on three seeds in `tests/new_towns.rs`).

use std::collections::BTreeSet;

use rco::town::network::roundabout::{ring_outer_m, ring_radius_m};
use rco::town::{LaneKind, Town, TownSpecError, Turn};

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn angle(p: [f64; 2], c: [f64; 2]) -> f64 {
    (p[1] - c[1]).atan2(p[0] - c[0])
}

/// Every roundabout of `net`: its connectors go counter-clockwise round the island and never
/// over it, at most at 25 km/h, from every arriving lane to every arm; the way onto the ring
/// conflicts with every way that passes its entry; the roads' lanes end outside the ring.
/// Returns how many roundabouts there are.
fn check_roundabouts(net: &rco::town::Network) -> usize {
    let roundabouts: Vec<usize> = (0..net.nodes.len())
        .filter(|&i| net.is_roundabout(i))
        .collect();
    for &ni in &roundabouts {
        let node = &net.nodes[ni];
        let (c, island) = (node.spec.at, node.spec.island_radius_m);
        let connectors: Vec<_> = net
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Connector && l.node == ni)
            .collect();
        let arriving = net
            .lanes
            .iter()
            .filter(|l| l.kind != LaneKind::Connector && l.node == ni)
            .filter(|l| l.successors.iter().any(|s| net.lanes[*s].node == ni))
            .count();
        // Every arriving lane reaches every arm, its own included (once round).
        assert!(
            connectors.len() >= arriving * node.arms.len(),
            "{}: {} connectors for {arriving} arriving lanes",
            node.spec.id,
            connectors.len()
        );
        let turns: BTreeSet<_> = connectors.iter().filter_map(|l| l.turn).collect();
        assert!(turns.contains(&Turn::Right) && turns.contains(&Turn::UTurn));
        for l in &connectors {
            let pts = l.path.points();
            let mut turned = 0.0;
            for w in pts.windows(2) {
                let d = dist(w[0], c);
                assert!(d > island + 1.5, "{}: a point {d:.1} m out", node.spec.id);
                let step = angle(w[1], c) - angle(w[0], c);
                turned += step.sin().atan2(step.cos());
            }
            assert!(
                turned > 0.0,
                "{}: lane {} goes clockwise",
                node.spec.id,
                l.id
            );
            assert!(l.speed_limit_mps <= 25.0 / 3.6 + 1e-9);
            // The way onto the ring conflicts with every way that passes its entry.
            let entry = pts
                .iter()
                .find(|p| {
                    let d = dist(**p, c);
                    (d - ring_radius_m(island)).abs() < 0.1
                })
                .expect("reaches the ring");
            for other in &connectors {
                let passes = other.path.points().iter().any(|q| dist(*q, *entry) < 1.0);
                if other.id != l.id && passes {
                    assert!(
                        l.conflicts.contains(&other.id),
                        "{}: lane {} enters where {} circulates without a conflict",
                        node.spec.id,
                        l.id,
                        other.id
                    );
                }
            }
        }
        // Road lanes end outside the ring.
        for l in net
            .lanes
            .iter()
            .filter(|l| l.kind == LaneKind::Driving && l.node == ni)
        {
            let end = *l.path.points().last().expect("points");
            let d = dist(end, c);
            assert!(d > ring_outer_m(island) + 3.0, "a lane ends {d:.1} m out");
        }
    }
    roundabouts.len()
}

#[test]
fn meadow_s_roundabouts_go_counter_clockwise_round_their_islands() {
    let town = Town::load("meadow").expect("loads");
    assert_eq!(check_roundabouts(&town.network), 2);
}

/// A town as someone else might write one: a roundabout of five roads at uneven angles round a
/// 12 m island, one road with bike lanes, one curving in along an arc.
const FIVE_ARMS: &str = r#"
name = "five_arms"
[road_defaults]
speed_limit_kmh = 50
[[nodes]]
id = "hub"
at = [1000, -500]
control = "roundabout"
island_radius_m = 12
[[nodes]]
id = "a"
at = [1250, -500]
[[nodes]]
id = "b"
at = [1105.7, -273.4]
[[nodes]]
id = "c"
at = [783.5, -375]
[[nodes]]
id = "d"
at = [795.2, -643.4]
[[nodes]]
id = "e"
at = [1085.5, -734.9]
[[roads]]
from = "hub"
to = "a"
bike_lane = true
[[roads]]
from = "b"
to = "hub"
[[roads]]
from = "hub"
to = "c"
arc_radius_m = 300
[[roads]]
from = "hub"
to = "d"
crosswalks_at = [0.5]
[[roads]]
from = "e"
to = "hub"
"#;

#[test]
fn a_roundabout_of_five_uneven_roads_builds_and_its_traffic_does_not_collide() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("five_arms.toml");
    std::fs::write(&path, FIVE_ARMS).expect("writes");
    let path = path.to_str().expect("utf-8 path");
    let town = Town::load(path).expect("loads");
    assert_eq!(check_roundabouts(&town.network), 1);
    // Bicycles round the ring too: the bike lane's connectors.
    assert!(town.network.lanes.iter().any(|l| {
        l.kind == LaneKind::Connector
            && town.network.is_roundabout(l.node)
            && l.predecessors
                .iter()
                .any(|&p| town.network.lanes[p].kind == LaneKind::Bike)
    }));
    let r =
        rco::traffic::soak::run(path, rco::traffic::Density::High, 3, 120.0).expect("soak runs");
    assert_eq!(r.vehicle_collisions, 0, "{r:?}");
    assert!(r.moving_share > 0.85, "{r:?}");
}

#[test]
fn the_sidewalk_goes_round_a_roundabout_not_across_it() {
    let town = Town::load("meadow").expect("loads");
    let net = &town.network;
    for ni in (0..net.nodes.len()).filter(|&i| net.is_roundabout(i)) {
        let node = &net.nodes[ni];
        for i in 0..node.arms.len() {
            let (pa, pb, between) =
                rco::town::network::sidewalk_corner(net, ni, i).expect("sidewalks");
            let mut points = vec![pa];
            points.extend(between);
            points.push(pb);
            for w in points.windows(2) {
                let mid = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
                let d = dist(mid, node.spec.at);
                assert!(
                    d > ring_outer_m(node.spec.island_radius_m) + 1.0,
                    "{}: the sidewalk passes {d:.1} m from the centre",
                    node.spec.id
                );
            }
        }
    }
}

/// A town of one roundabout at the origin with roads to `ends`, the roundabout's node lines
/// and the roads' extra keys as given.
fn roundabout_town(node_extra: &str, ends: &[[f64; 2]], road_extra: &str) -> String {
    let mut text = format!("name = \"t\"\n[[nodes]]\nid = \"c\"\nat = [0, 0]\n{node_extra}\n");
    for (k, e) in ends.iter().enumerate() {
        text += &format!("[[nodes]]\nid = \"e{k}\"\nat = [{}, {}]\n", e[0], e[1]);
        text += &format!("[[roads]]\nfrom = \"c\"\nto = \"e{k}\"\n{road_extra}\n");
    }
    text
}

fn invalid(text: &str) -> String {
    match Town::from_text("t.toml", text) {
        Err(e @ TownSpecError::Invalid { .. }) => e.to_string(),
        other => panic!("not refused as invalid: {:?}", other.map(|t| t.spec.name)),
    }
}

#[test]
fn impossible_roundabouts_are_errors_that_say_why() {
    let four = [[200.0, 0.0], [0.0, 200.0], [-200.0, 0.0], [0.0, -200.0]];
    let ok = roundabout_town("control = \"roundabout\"", &four, "");
    assert!(Town::from_text("t.toml", &ok).is_ok());
    let e = invalid(&roundabout_town(
        "control = \"roundabout\"",
        &four,
        "lanes_per_direction = 2",
    ));
    assert!(e.contains("one lane each way"), "{e}");
    let e = invalid(&roundabout_town("control = \"roundabout\"", &four[..2], ""));
    assert!(e.contains("at least three"), "{e}");
    for radius in ["2", "60", "nan"] {
        let e = invalid(&roundabout_town(
            &format!("control = \"roundabout\"\nisland_radius_m = {radius}"),
            &four,
            "",
        ));
        assert!(e.contains("island_radius_m"), "{radius}: {e}");
    }
    let e = invalid(&roundabout_town("island_radius_m = 9", &four, ""));
    assert!(e.contains("not a roundabout"), "{e}");
    let crowded = [[200.0, 0.0], [173.2, 100.0], [-200.0, 0.0]];
    let e = invalid(&roundabout_town("control = \"roundabout\"", &crowded, ""));
    assert!(e.contains("apart"), "{e}");
}

#[test]
fn a_grid_of_roundabouts_loads_with_the_default_island() {
    let text = "name = \"g\"\n[[grids]]\nprefix = \"r\"\nrows = 3\ncolumns = 3\n\
                spacing_x_m = 150\nspacing_y_m = 150\ncontrol = \"roundabout\"\n";
    let town = Town::from_text("g.toml", text).expect("loads");
    // The five nodes with three or more roads are roundabouts; the corners are bends.
    assert_eq!(check_roundabouts(&town.network), 5);
    let islands: BTreeSet<u64> = town
        .network
        .nodes
        .iter()
        .filter(|n| n.spec.control == rco::town::Control::Roundabout)
        .map(|n| n.spec.island_radius_m.to_bits())
        .collect();
    assert_eq!(
        islands,
        BTreeSet::from([rco::town::resolve::DEFAULT_ISLAND_RADIUS_M.to_bits()])
    );
}

#[test]
fn meadow_01_goes_through_both_roundabouts() {
    let route = format!(
        "{}/tests/fixtures/new_towns/meadow_01.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let (planned, town) = rco::route::Route::load(&route).expect("loads");
    let through: BTreeSet<usize> = planned
        .plan
        .junctions
        .iter()
        .map(|j| j.node)
        .filter(|&n| town.network.is_roundabout(n))
        .collect();
    assert_eq!(through.len(), 2, "the route goes through both roundabouts");
}

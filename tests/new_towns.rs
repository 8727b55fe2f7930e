//! The towns added for the wider benchmark (`hillside`: curving streets of polylines;
//! `expressway`: three lanes each way at 80 km/h; `oldtown`: narrow streets and all-way
//! stops; `meadow`: roundabouts and arcs, through both roundabouts): on a route through each (`tests/fixtures/new_towns/`, three scenarios apiece), the
//! expert completes with RC ≥ 95 and IS ≥ 0.9 on seeds 0–2, and every scenario of the route
//! fires. The expert is privileged and does not render, so this runs at physics speed.

use rco::agent::AgentKind;
use rco::closed_loop::{RunConfig, run};

#[test]
fn the_expert_drives_a_route_in_each_new_town_on_three_seeds() {
    let mut failures = Vec::new();
    for id in ["hillside_01", "expressway_01", "oldtown_01", "meadow_01"] {
        let route = format!(
            "{}/tests/fixtures/new_towns/{id}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        for seed in 0..3 {
            let config = RunConfig {
                route: route.clone(),
                agent: AgentKind::Expert,
                seed,
                ..Default::default()
            };
            let r = run(&config, |_, _, _| {}).expect("episode runs");
            let fired: Vec<_> = r.scenario_events.iter().map(|e| e.kind).collect();
            eprintln!(
                "{id} seed {seed}: RC {:.1} IS {:.3} ({}, {:.0} s) {:?}; scenarios {fired:?}",
                r.route_completion, r.infraction_score, r.status, r.game_time_s, r.infractions
            );
            if r.route_completion < 95.0 || r.infraction_score < 0.9 {
                failures.push(format!(
                    "{id} seed {seed}: RC {:.1} IS {:.3} {:?}",
                    r.route_completion, r.infraction_score, r.infractions
                ));
            }
            let (planned, _) = rco::route::Route::load(&route).expect("loads");
            for s in &planned.spec.scenarios {
                if !fired.contains(&s.kind) {
                    failures.push(format!("{id} seed {seed}: {:?} never fired", s.kind));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

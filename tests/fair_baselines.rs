//! Protects the clean baseline every deficit row is compared with (issue 15): without a
//! deficit, the cautious agent drives the default route without running a red light or
//! standing stuck at a green, and the aggressive agent drives a route in a town written outside
//! the project (`tests/fixtures/outside`: single-lane streets with bike lanes, two signals,
//! three all-way stops, medium traffic) without touching an NPC: seed 1, where it used to go on
//! from an all-way stop into a car crossing the junction. Cameras rendered.

use rco::agent::AgentKind;
use rco::closed_loop::{RunConfig, RunResult, run};

fn clean(route: &str, agent: AgentKind, seed: u64) -> RunResult {
    let config = RunConfig {
        route: route.to_owned(),
        agent,
        seed,
        ..Default::default()
    };
    run(&config, |_, _, _| {}).expect("episode runs")
}

fn assert_fair(r: &RunResult) {
    eprintln!(
        "{} {:?}: DS {:.1} RC {:.1} {:.0} s, longest standstill {:.0} s, {:?}",
        r.route_id,
        r.agent,
        r.driving_score,
        r.route_completion,
        r.game_time_s,
        r.longest_standstill_s,
        r.infractions
    );
    assert!(r.route_completion >= 99.0, "{}: {r:?}", r.route_id);
    assert!(
        r.infractions.is_empty(),
        "{}: infractions without a deficit: {:?}",
        r.route_id,
        r.infractions
    );
}

#[test]
fn the_cautious_agent_reads_the_green_from_its_stop_on_the_default_route() {
    let r = clean(&RunConfig::default().route, AgentKind::Cautious, 0);
    assert_fair(&r);
    // Not-green lasts 28 s a cycle with the default two-phase timing (this yellow, the other
    // phase's 18 s green and 3 s yellow, two 2 s all-reds); 40 s is the forced release.
    assert!(
        r.longest_standstill_s < 35.0,
        "stood {:.0} s",
        r.longest_standstill_s
    );
}

#[test]
fn the_aggressive_agent_yields_at_an_all_way_stop_in_a_town_written_outside() {
    let route = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/outside/route.toml"
    );
    assert_fair(&clean(route, AgentKind::Aggressive, 1));
}

//! Protects the paper's mechanism in the closed loop: with its pedestrians visible the
//! aggressive agent stops for a pedestrian stepping out from behind a van, and with a consistent
//! pedestrian deficit it hits (or brushes within 1 m of) the pedestrian, over several seeds;
//! likewise it stops at a red light it sees and runs it under a traffic-light deficit. The expert
//! completes a short route. Each run renders three cameras at 10 Hz, so these take a while.

mod support;

use rco::agent::AgentKind;
use rco::closed_loop::{RunResult, run};
use rco::deficit::DeficitClass;
use support::episodes::{fixture, noisy};

fn episode(route: &str, agent: AgentKind, deficit: DeficitClass, seed: u64) -> RunResult {
    let config = noisy(fixture(route), agent, deficit, seed, false);
    run(&config, |_, _, _| {}).expect("episode runs")
}

fn hit_pedestrian(r: &RunResult) -> bool {
    r.infractions
        .iter()
        .any(|i| i.kind == "collisions_pedestrian")
}

#[test]
fn pedestrian_deficit_turns_a_stop_into_a_collision() {
    for seed in [0, 1, 2] {
        let seen = episode(
            "doc_short.toml",
            AgentKind::Aggressive,
            DeficitClass::None,
            seed,
        );
        assert!(
            !hit_pedestrian(&seen),
            "seed {seed}: hit the visible pedestrian: {:?}",
            seen.infractions
        );
        assert!(
            seen.closest_vru_m.is_some_and(|d| d > 1.0),
            "seed {seed}: closest {:?}",
            seen.closest_vru_m
        );
        let masked = episode(
            "doc_short.toml",
            AgentKind::Aggressive,
            DeficitClass::Pedestrian,
            seed,
        );
        assert!(
            hit_pedestrian(&masked) || masked.closest_vru_m.is_some_and(|d| d < 1.0),
            "seed {seed}: missed the masked pedestrian: {:?} {:?}",
            masked.infractions,
            masked.closest_vru_m
        );
    }
}

#[test]
fn traffic_light_deficit_turns_a_stop_into_a_red_light_run() {
    let ran = |r: &RunResult| r.infractions.iter().any(|i| i.kind == "red_light");
    let seen = episode(
        "red_short.toml",
        AgentKind::Aggressive,
        DeficitClass::None,
        0,
    );
    assert!(
        !ran(&seen),
        "ran a visible red light: {:?}",
        seen.infractions
    );
    let masked = episode(
        "red_short.toml",
        AgentKind::Aggressive,
        DeficitClass::TrafficLight,
        0,
    );
    assert!(
        ran(&masked),
        "stopped at a masked light: {:?}",
        masked.infractions
    );
    // The paper's exclusion removes exactly that penalty.
    assert!(
        (masked.infraction_score_deficit_excluded - 1.0).abs() < 1e-12
            && masked.infraction_score < 1.0
    );
}

#[test]
fn the_expert_completes_a_short_route() {
    let r = episode(
        "expert_short.toml",
        AgentKind::Expert,
        DeficitClass::None,
        0,
    );
    assert_eq!(r.route_completion, 100.0, "{r:?}");
    assert!(r.infraction_score >= 0.9, "{:?}", r.infractions);
    assert_eq!(r.status, "Completed");
}

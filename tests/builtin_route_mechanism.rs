//! Protects the paper's mechanism on a built-in route with traffic, not only on the fixtures:
//! on `downtown_05` (light traffic, a pedestrian stepping out, a signalised junction) the
//! aggressive agent keeps clear of the pedestrian without a deficit; with a consistent
//! pedestrian deficit it hits the pedestrian (or brushes past within 1 m); with LLM-RCO on
//! (`rules` reasoner) it hits nobody, runs no red light and scores at least as well.
//!
//! Heavy (nine episodes of two minutes of driving with three cameras; about 12 minutes here):
//! ignored by default, run with `cargo test --release --test builtin_route_mechanism --
//! --ignored`. `RCO_SEEDS=n` sets the number of seeds (default 3).

mod support;

use rco::agent::AgentKind;
use rco::closed_loop::{RunResult, run};
use rco::deficit::DeficitClass;
use support::episodes::noisy;

fn episode(deficit: DeficitClass, seed: u64, rco: bool) -> RunResult {
    let config = noisy(
        "downtown_05".into(),
        AgentKind::Aggressive,
        deficit,
        seed,
        rco,
    );
    run(&config, |_, _, _| {}).expect("episode runs")
}

fn kinds(r: &RunResult) -> Vec<String> {
    r.infractions.iter().map(|i| i.kind.to_string()).collect()
}

#[test]
#[ignore = "heavy: nine two-minute episodes; run with --ignored"]
fn a_pedestrian_deficit_on_a_builtin_route_is_a_collision_without_rco_and_none_with_it() {
    let seeds: u64 = std::env::var("RCO_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    for seed in 0..seeds {
        let clean = episode(DeficitClass::None, seed, true);
        let hit = episode(DeficitClass::Pedestrian, seed, false);
        let saved = episode(DeficitClass::Pedestrian, seed, true);
        eprintln!(
            "seed {seed}: clean DS {:.1} {:?} | deficit DS {:.1} {:?} | deficit + RCO DS {:.1} {:?}",
            clean.driving_score,
            kinds(&clean),
            hit.driving_score,
            kinds(&hit),
            saved.driving_score,
            kinds(&saved)
        );
        let ped = |r: &RunResult| kinds(r).iter().any(|k| k == "collisions_pedestrian");
        assert!(!ped(&clean), "seed {seed}: hit a pedestrian it could see");
        assert!(
            clean.closest_vru_m.is_some_and(|d| d > 1.0),
            "seed {seed}: {:?}",
            clean.closest_vru_m
        );
        assert!(
            ped(&hit) || hit.closest_vru_m.is_some_and(|d| d < 1.0),
            "seed {seed}: the hidden pedestrian was not hit or brushed: {:?}",
            kinds(&hit)
        );
        assert!(!ped(&saved), "seed {seed}: LLM-RCO hit the pedestrian");
        assert!(
            !kinds(&saved).iter().any(|k| k == "red_light"),
            "seed {seed}: LLM-RCO ran a red light: {:?}",
            kinds(&saved)
        );
        assert!(
            saved.driving_score >= hit.driving_score,
            "seed {seed}: {} < {}",
            saved.driving_score,
            hit.driving_score
        );
    }
}

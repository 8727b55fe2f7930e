//! Protects traffic control: every junction's lights cycle through green, yellow and red
//! with its plan, opposing approaches share a phase and crossing ones never show green
//! together, and the lamps in the model light up with the state (what cameras see).

use std::sync::Arc;

use rco::route::Route;
use rco::stage::town_world::TownWorld;
use rco::town::compile::lamp_geom_names;
use rco::town::{LightState, Town};
use rco::traffic::Density;
use rco::vehicle::Action;

#[test]
fn lights_cycle_with_their_plan_and_conflicting_approaches_never_share_green() {
    for (name, _) in rco::town::BUILTIN_TOWNS {
        let town = Town::load(name).expect("loads");
        for plan in &town.network.signals {
            let t = plan.timing;
            let slot = t.green_s + t.yellow_s + t.all_red_s;
            assert!((plan.cycle_s() - slot * plan.phases as f64).abs() < 1e-9);
            for a in 0..plan.approaches.len() {
                let (mut green, mut yellow, mut red) = (0, 0, 0);
                let step = 0.1;
                let n = (plan.cycle_s() / step).round() as usize;
                for k in 0..n {
                    match plan.state(a, k as f64 * step + 0.05) {
                        LightState::Green => green += 1,
                        LightState::Yellow => yellow += 1,
                        LightState::Red => red += 1,
                    }
                }
                assert!(
                    ((green as f64 * step) - t.green_s).abs() < 0.2,
                    "{name}: green {green}"
                );
                assert!(
                    ((yellow as f64 * step) - t.yellow_s).abs() < 0.2,
                    "{name}: yellow {yellow}"
                );
                assert!(red > 0);
            }
            for k in 0..(plan.cycle_s() as usize * 4) {
                let time = k as f64 * 0.25;
                let green: Vec<usize> = (0..plan.approaches.len())
                    .filter(|&a| plan.state(a, time) == LightState::Green)
                    .collect();
                for &a in &green {
                    for &b in &green {
                        let (da, db) = (plan.approaches[a].1, plan.approaches[b].1);
                        let dot = da[0] * db[0] + da[1] * db[1];
                        assert!(
                            a == b || dot < -0.9,
                            "{name}: crossing approaches {a} and {b} green at {time}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn lamps_in_the_model_follow_the_light_states() {
    let (route, town) = Route::load("downtown_01").expect("loads");
    let mut world = TownWorld::new(route, Arc::new(town), Some(Density::None), 3).expect("builds");
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..(30.0 / world.sim.timestep_s()) as usize {
        world.step(Action::FULL_BRAKE).expect("steps");
        if world.sim.steps() % 40 != 1 {
            continue;
        }
        let states = world.traffic.light_states().to_vec();
        let model = world.sim.model();
        for (si, heads) in states.iter().enumerate() {
            for (ai, state) in heads.iter().enumerate() {
                let lit: Vec<bool> = lamp_geom_names(si, ai)
                    .iter()
                    .map(|n| {
                        let m = model
                            .name_to_id(rco::mujoco_rs::prelude::MjtObjBase::mjOBJ_MATERIAL, n)
                            .expect("lamp material");
                        model.mat_emission()[m] > 0.5
                    })
                    .collect();
                let want = match state {
                    LightState::Red => [true, false, false],
                    LightState::Yellow => [false, true, false],
                    LightState::Green => [false, false, true],
                };
                assert_eq!(lit, want, "signal {si} approach {ai} shows {state:?}");
                seen.insert(format!("{state:?}"));
            }
        }
    }
    assert_eq!(seen.len(), 3, "all three states were shown: {seen:?}");
}

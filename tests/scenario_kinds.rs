//! The scenario kinds that meet the ego on its way (`red_light_runner`, `pedestrian_at_turn`,
//! `parking_cut_in`, `hard_braking_lead`): on a route of each kind, each fires, its actor comes
//! close to the ego in time for the ego to have to act on it (the expert names it as the reason
//! it slows), and the expert gives way without a collision. The expert is privileged and does
//! not render, so this runs at physics speed. `RCO_SCENARIO_TRACE=1` prints the ego and the
//! scenario actors every half second.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use rco::agent::AgentKind;
use rco::closed_loop::{EpisodeSink, RunConfig, SharedSink, TickEvent, run};
use rco::route::ScenarioKind;
use rco::stage::scenario::ScenarioEvent;

/// What one scenario actor did near the ego.
#[derive(Debug, Default, Clone)]
struct Meeting {
    kind: Option<ScenarioKind>,
    /// Closest approach of the actor's centre to the ego's (m).
    closest_m: f64,
    /// Whether the expert slowed for it at some tick.
    yielded_to: bool,
}

/// Follows the actors that scenarios set in motion.
#[derive(Debug, Default)]
struct ScenarioWatch {
    events: Vec<ScenarioEvent>,
    meetings: BTreeMap<String, Meeting>,
}

impl EpisodeSink for ScenarioWatch {
    fn scenario(&mut self, _time_s: f64, _step: u64, event: &ScenarioEvent) {
        for a in &event.actors {
            self.meetings.entry(a.clone()).or_insert(Meeting {
                kind: Some(event.kind),
                closest_m: f64::INFINITY,
                yielded_to: false,
            });
        }
        self.events.push(event.clone());
    }

    fn tick(&mut self, e: &TickEvent<'_>) {
        let Some(world) = e.observation.privileged else {
            return;
        };
        let ego = e.observation.ego;
        if std::env::var_os("RCO_SCENARIO_TRACE").is_some() && e.step.is_multiple_of(100) {
            let names: Vec<String> = world
                .actors
                .iter()
                .filter(|a| self.meetings.contains_key(&a.name))
                .map(|a| {
                    format!(
                        "{} ({:.1},{:.1}) v{:.1}",
                        a.name, a.position_m[0], a.position_m[1], a.speed_mps
                    )
                })
                .collect();
            eprintln!(
                "t {:.1} ego ({:.1},{:.1}) v {:.1} prog {:.1} | {} | {names:?}",
                world.time_s,
                ego.x_m,
                ego.y_m,
                ego.speed_mps,
                e.observation.navigation.progress_m,
                e.reason
            );
        }
        for a in &world.actors {
            if let Some(m) = self.meetings.get_mut(&a.name) {
                let d = (a.position_m[0] - ego.x_m).hypot(a.position_m[1] - ego.y_m);
                m.closest_m = m.closest_m.min(d);
                if e.reason.starts_with(&format!("{} ", a.name)) {
                    m.yielded_to = true;
                }
            }
        }
    }
}

fn expert_on(route: &str) -> (rco::closed_loop::RunResult, ScenarioWatch) {
    let watch = Arc::new(Mutex::new(ScenarioWatch::default()));
    let config = RunConfig {
        route: route.to_owned(),
        agent: AgentKind::Expert,
        observer: Some(SharedSink(watch.clone())),
        ..Default::default()
    };
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    let w = std::mem::take(&mut *watch.lock().expect("the watch is not poisoned"));
    (r, w)
}

#[test]
fn each_scenario_meets_the_ego_and_the_expert_gives_way() {
    let route = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/scenario_kinds/downtown_kinds.toml"
    );
    let (r, w) = expert_on(route);
    eprintln!("{:#?}\n{:#?}", w.events, w.meetings);
    assert!(
        r.route_completion >= 95.0 && r.infraction_score >= 0.9,
        "RC {:.1} IS {:.3} {:?}",
        r.route_completion,
        r.infraction_score,
        r.infractions
    );
    for kind in [
        ScenarioKind::RedLightRunner,
        ScenarioKind::PedestrianAtTurn,
        ScenarioKind::ParkingCutIn,
        ScenarioKind::HardBrakingLead,
    ] {
        let met: Vec<_> = w
            .meetings
            .iter()
            .filter(|(_, m)| m.kind == Some(kind))
            .collect();
        assert!(
            !met.is_empty(),
            "{kind:?} set no actor in motion: {:?}",
            w.events
        );
        for (name, m) in met {
            assert!(
                m.yielded_to && m.closest_m < 15.0,
                "{kind:?}: {name} did not meet the ego ({m:?})"
            );
        }
    }
}

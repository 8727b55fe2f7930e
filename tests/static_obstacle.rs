//! The `static_obstacle` scenario (a broken-down car standing in the ego's lane on a road with
//! two or more lanes each way), on three routes of `tests/fixtures/static_obstacle/`: two made
//! by `rco make-route` in `arterial` and `downtown`, one written by hand in the middle of the
//! expressway's three lanes at high density. On seeds 0–2 the expert completes each route
//! (RC ≥ 95, IS ≥ 0.9) and goes round the car in the lane beside it without touching it; NPC
//! drivers that come up behind it change lanes round it too, and none ever overlaps it. A
//! route that puts the car where it cannot be passed (a road with one lane each way, the last
//! metres before a junction, or just before a crosswalk) is refused with the reason.

use std::sync::{Arc, Mutex};

use rco::agent::AgentKind;
use rco::closed_loop::{EpisodeSink, RunConfig, SharedSink, TickEvent, run};
use rco::kinds::ObjectClass;
use rco::route::{Route, ScenarioKind};

/// What the ego and the NPCs did around the broken-down car.
#[derive(Debug, Default)]
struct Watch {
    /// The car: where it stands and its heading (from the route).
    car: ([f64; 2], f64),
    /// The car's body name, once found standing there.
    name: Option<String>,
    /// Closest approach of the ego's centre to the car's (m).
    ego_closest_m: f64,
    /// The ego's largest sideways distance from the car's line while abreast of it (m).
    ego_abreast_lateral_m: f64,
    /// NPC vehicles seen close behind the car in its lane, and those of them later ahead of it.
    behind: std::collections::BTreeSet<String>,
    passed: std::collections::BTreeSet<String>,
    /// NPC vehicles whose footprint overlapped the car's.
    overlaps: std::collections::BTreeSet<String>,
}

impl Watch {
    /// `p` in the car's frame: (ahead, left).
    fn local(&self, p: [f64; 2]) -> (f64, f64) {
        let ([cx, cy], h) = self.car;
        let (s, c) = h.sin_cos();
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        (dx * c + dy * s, -dx * s + dy * c)
    }
}

impl EpisodeSink for Watch {
    fn tick(&mut self, e: &TickEvent<'_>) {
        let Some(world) = e.observation.privileged else {
            return;
        };
        if self.name.is_none() {
            self.name = world
                .actors
                .iter()
                .find(|a| {
                    let (ahead, left) = self.local(a.position_m);
                    a.class == ObjectClass::Vehicle && ahead.hypot(left) < 0.3
                })
                .map(|a| a.name.clone());
        }
        let Some(name) = self.name.clone() else {
            return;
        };
        let ego = e.observation.ego;
        let (ahead, left) = self.local([ego.x_m, ego.y_m]);
        self.ego_closest_m = self.ego_closest_m.min(ahead.hypot(left));
        if ahead.abs() < 1.0 && left.abs() < 8.0 {
            self.ego_abreast_lateral_m = self.ego_abreast_lateral_m.max(left.abs());
        }
        for a in world
            .actors
            .iter()
            .filter(|a| a.class == ObjectClass::Vehicle)
        {
            if a.name == name {
                continue;
            }
            let (ahead, left) = self.local(a.position_m);
            // Two 4.5 × 1.8 m cars, about parallel, overlap when their centres are this close.
            if ahead.abs() < 4.4 && left.abs() < 1.75 {
                self.overlaps.insert(a.name.clone());
            }
            if (-40.0..-5.0).contains(&ahead) && left.abs() < 1.0 {
                self.behind.insert(a.name.clone());
            }
            if ahead > 6.0 && self.behind.contains(&a.name) {
                self.passed.insert(a.name.clone());
            }
        }
    }
}

fn fixture(id: &str) -> String {
    format!(
        "{}/tests/fixtures/static_obstacle/{id}.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn the_expert_and_the_npcs_pass_a_broken_down_car_in_the_lane_beside() {
    let mut failures = Vec::new();
    let mut npc_passes = 0;
    for id in [
        "arterial_obstacle",
        "downtown_obstacle",
        "expressway_middle_lane",
    ] {
        let path = fixture(id);
        let (route, _) = Route::load(&path).expect("the fixture loads");
        let at_m = route
            .spec
            .scenarios
            .iter()
            .find(|s| s.kind == ScenarioKind::StaticObstacle)
            .expect("a static obstacle")
            .at_m;
        let car = rco::stage::scenario::route_pose(&route, at_m);
        for seed in 0..3 {
            let watch = Arc::new(Mutex::new(Watch {
                car,
                ego_closest_m: f64::INFINITY,
                ..Watch::default()
            }));
            let config = RunConfig {
                route: path.clone(),
                agent: AgentKind::Expert,
                seed,
                observer: Some(SharedSink(watch.clone())),
                ..Default::default()
            };
            let r = run(&config, |_, _, _| {}).expect("episode runs");
            let w = watch.lock().expect("the watch is not poisoned");
            eprintln!(
                "{id} seed {seed}: RC {:.1} IS {:.3} ({}, {:.0} s) {:?}; car {:?}, ego closest \
                 {:.1} m, abreast {:.1} m to the side; NPCs behind {}, passed {}, overlaps {:?}",
                r.route_completion,
                r.infraction_score,
                r.status,
                r.game_time_s,
                r.infractions,
                w.name,
                w.ego_closest_m,
                w.ego_abreast_lateral_m,
                w.behind.len(),
                w.passed.len(),
                w.overlaps
            );
            if r.route_completion < 95.0 || r.infraction_score < 0.9 {
                failures.push(format!(
                    "{id} seed {seed}: RC {:.1} IS {:.3} {:?}",
                    r.route_completion, r.infraction_score, r.infractions
                ));
            }
            if w.name.is_none() {
                failures.push(format!("{id} seed {seed}: no car stood at {at_m} m"));
            }
            // Abreast of it the ego is in the lane beside (3.5 m over), not squeezing past.
            if w.ego_abreast_lateral_m < 2.5 || w.ego_closest_m < 2.5 {
                failures.push(format!(
                    "{id} seed {seed}: the ego passed {:.1} m to the side, {:.1} m at the closest",
                    w.ego_abreast_lateral_m, w.ego_closest_m
                ));
            }
            if !w.overlaps.is_empty() {
                failures.push(format!(
                    "{id} seed {seed}: NPCs drove into the car: {:?}",
                    w.overlaps
                ));
            }
            npc_passes += w.passed.len();
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(
        npc_passes > 0,
        "no NPC came up behind the car and passed it"
    );
}

/// A route file with a static obstacle added at `at_m`.
fn with_obstacle(text: &str, at_m: f64) -> String {
    format!("{text}\n[[scenarios]]\nkind = \"static_obstacle\"\nat_m = {at_m}\n")
}

#[test]
fn a_car_that_cannot_be_passed_is_refused_with_the_reason() {
    // Near the junction: the route must stay on one road lane 25 m past it.
    let text = std::fs::read_to_string(fixture("expressway_middle_lane")).expect("fixture");
    let town = rco::town::Town::load("expressway").expect("town");
    let err = Route::from_text("near.toml", &with_obstacle(&text, 430.0), &town)
        .expect_err("refused")
        .to_string();
    assert!(err.contains("scenario 1 (static_obstacle)"), "{err}");
    assert!(err.contains("one road lane"), "{err}");
    // Anywhere on a route of roads with one lane each way (meadow).
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/new_towns/meadow_01.toml"
    );
    let text = std::fs::read_to_string(path).expect("fixture");
    let (route, town) = Route::load(path).expect("loads");
    let mut reasons = std::collections::BTreeSet::new();
    let mut at = 50.0;
    while at < route.plan.length_m() - 60.0 {
        let err = Route::from_text("one_lane.toml", &with_obstacle(&text, at), &town)
            .expect_err("no lane beside to pass in")
            .to_string();
        if err.contains("no lane beside it") {
            reasons.insert("no lane beside");
        }
        at += 10.0;
    }
    assert!(reasons.contains("no lane beside"), "{reasons:?}");
    // Just before one of the arterial's mid-block crosswalks, where a standing car may be
    // waiting for people crossing.
    let path = fixture("arterial_obstacle");
    let text = std::fs::read_to_string(&path).expect("fixture");
    let (route, town) = Route::load(&path).expect("loads");
    let mut before_crosswalk = 0;
    let mut at = 50.0;
    while at < route.plan.length_m() - 60.0 {
        if let Err(e) = Route::from_text("crosswalk.toml", &with_obstacle(&text, at), &town)
            && e.to_string().contains("before a crosswalk")
        {
            before_crosswalk += 1;
        }
        at += 5.0;
    }
    assert!(
        before_crosswalk > 0,
        "no place before a crosswalk was refused"
    );
}

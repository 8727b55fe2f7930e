//! Protects the expert as the sanity reference: without deficits it completes every built-in
//! route with RC ≥ 95 and IS ≥ 0.9 (seed 0, each route's own traffic density), and it keeps
//! within 1 m of its lane's centre all the way, out of tight junction turns in hard rain too
//! (the path follower and the tyres' ABS and traction control every agent shares). It does
//! not render (privileged), so this runs at physics speed.

use std::sync::{Arc, Mutex};

use rco::agent::AgentKind;
use rco::closed_loop::{EpisodeSink, RunConfig, SharedSink, TickEvent, run};
use rco::route::BUILTIN_ROUTES;

/// The most the car's centre may stray from the route's lane centre while moving (m): a
/// 3.5 m lane leaves 0.8 m either side of a 1.9 m wide car.
const MAX_LATERAL_M: f64 = 1.0;

/// The largest lateral offset from the route seen while the car moves faster than 0.5 m/s.
#[derive(Debug, Default)]
struct LateralWatch {
    max_m: f64,
    at_s: f64,
}

impl EpisodeSink for LateralWatch {
    fn tick(&mut self, e: &TickEvent<'_>) {
        let obs = e.observation;
        if obs.ego.speed_mps < 0.5 {
            return;
        }
        let nav = obs.navigation;
        if let Some(lateral) = nav.lateral_offset_m(&obs.ego)
            && lateral.abs() > self.max_m
        {
            self.max_m = lateral.abs();
            self.at_s = nav.progress_m;
        }
    }
}

#[test]
fn expert_completes_every_builtin_route_in_its_lane() {
    let mut failures = Vec::new();
    for (id, _) in BUILTIN_ROUTES {
        let watch = Arc::new(Mutex::new(LateralWatch::default()));
        let config = RunConfig {
            route: id.to_owned(),
            agent: AgentKind::Expert,
            observer: Some(SharedSink(watch.clone())),
            ..Default::default()
        };
        let r = run(&config, |_, _, _| {}).expect("episode runs");
        let (max_lat, at) = {
            let w = watch.lock().expect("the watch is not poisoned");
            (w.max_m, w.at_s)
        };
        eprintln!(
            "{id}: RC {:.1} IS {:.3} ({}) {:?}; max lateral {max_lat:.2} m at {at:.0} m",
            r.route_completion, r.infraction_score, r.status, r.infractions
        );
        if r.route_completion < 95.0 || r.infraction_score < 0.9 {
            failures.push(format!(
                "{id}: RC {:.1} IS {:.3} {:?}",
                r.route_completion, r.infraction_score, r.infractions
            ));
        }
        if max_lat > MAX_LATERAL_M {
            failures.push(format!(
                "{id}: {max_lat:.2} m off the lane centre at {at:.0} m"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

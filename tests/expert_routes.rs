//! Protects the expert as the sanity reference: without deficits it completes every built-in
//! route with RC ≥ 95 and IS ≥ 0.9 (seed 0, each route's own traffic density). It does not
//! render (privileged), so this runs at physics speed.

use rco::agent::AgentKind;
use rco::closed_loop::{RunConfig, run};
use rco::route::BUILTIN_ROUTES;

#[test]
fn expert_completes_every_builtin_route() {
    let mut failures = Vec::new();
    for (id, _) in BUILTIN_ROUTES {
        let config = RunConfig {
            route: id.to_owned(),
            agent: AgentKind::Expert,
            ..Default::default()
        };
        let r = run(&config, |_, _, _| {}).expect("episode runs");
        eprintln!(
            "{id}: RC {:.1} IS {:.3} ({}) {:?}",
            r.route_completion, r.infraction_score, r.status, r.infractions
        );
        if r.route_completion < 95.0 || r.infraction_score < 0.9 {
            failures.push(format!(
                "{id}: RC {:.1} IS {:.3} {:?}",
                r.route_completion, r.infraction_score, r.infractions
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

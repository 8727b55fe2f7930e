//! Protects determinism: the same model and control sequence give a bit-identical state, and
//! a two-second scripted drive on the test track ends in a pinned golden digest.
//!
//! To re-make the golden digest after a deliberate change to the physics, the sedan or the
//! test track, run `RCO_BLESS=1 cargo test --release --test determinism_digest -- --nocapture`
//! and copy the printed digest into `GOLDEN_DIGEST`.

use rco::sim::Simulation;
use rco::stage::test_track;
use rco::vehicle::Action;

const GOLDEN_DIGEST: &str = "e7317be9f6146b992625dc5041c5ab012d7e47fece1e8d8c5576a50a1b202f97";

/// Throttle ramp, a steering sine, then braking: 2 s at 200 Hz.
fn scripted_drive() -> (String, Vec<String>) {
    let track = test_track::build(test_track::DRY_MU);
    let mut sim =
        Simulation::new(track.source.load().expect("loads"), track.road_mu).expect("binds");
    let start = track.lane.point_at(0.0);
    sim.place_ego(start[0], start[1], 0.0);
    sim.set_ego_speed(8.0);
    let mut trail = Vec::new();
    for i in 0..400u32 {
        let t = f64::from(i) * sim.timestep_s();
        let action = if t < 1.2 {
            Action::new((t / 1.2).min(1.0), 0.0, 0.6 * (3.0 * t).sin())
        } else {
            Action::new(0.0, 0.7, -0.3)
        };
        sim.step(action).expect("steps");
        if i % 100 == 99 {
            trail.push(sim.state_digest());
        }
    }
    (sim.state_digest(), trail)
}

#[test]
fn same_controls_give_bit_identical_states() {
    let (a, trail_a) = scripted_drive();
    let (b, trail_b) = scripted_drive();
    assert_eq!(trail_a, trail_b);
    assert_eq!(a, b);
}

#[test]
fn scripted_drive_matches_the_golden_digest() {
    let (digest, _) = scripted_drive();
    if std::env::var_os("RCO_BLESS").is_some() {
        println!("golden digest: {digest}");
        return;
    }
    assert_eq!(
        digest, GOLDEN_DIGEST,
        "the physics changed; see the module doc to re-make the digest"
    );
}

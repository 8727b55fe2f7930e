//! A walker steps onto a crossing only on a decision that allows it: one that reaches the kerb
//! between two decisions waits for the next, and a refusal keeps it at the kerb.

use super::*;
use crate::traffic::sidewalks::WalkEdge;
use rand::SeedableRng;

struct Signal {
    may_cross: bool,
}

impl CrossingView for Signal {
    fn may_cross(&self, _crosswalk: usize, _duration_s: f64) -> bool {
        self.may_cross
    }
    fn vehicle_at(&self, _at: [f64; 2]) -> bool {
        false
    }
}

/// A sidewalk edge (0) from (0, 0) to (10, 0), then a crossing (2) from there to (10, 12);
/// edges 1 and 3 are their reverses.
fn kerb() -> SidewalkGraph {
    let edge = |from, to, kind| WalkEdge { from, to, kind };
    SidewalkGraph {
        points: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 12.0]],
        edges: vec![
            edge(0, 1, WalkKind::Sidewalk),
            edge(1, 0, WalkKind::Sidewalk),
            edge(1, 2, WalkKind::Crossing { crosswalk: 0 }),
            edge(2, 1, WalkKind::Crossing { crosswalk: 0 }),
        ],
        out: vec![vec![0], vec![1, 2], vec![3]],
    }
}

fn arriving() -> Walker {
    Walker {
        edge: 0,
        s_m: 9.999,
        pace_mps: 1.4,
        speed_mps: 1.4,
        blocked: false,
        blocked_for_s: 0.0,
    }
}

#[test]
fn a_walker_reaching_the_kerb_between_decisions_waits_for_one() {
    let g = kerb();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let red = Signal { may_cross: false };
    let mut w = arriving();
    // Reaching the kerb: on to the crossing edge, at its start.
    w.step(&g, &red, 0.002, false, &mut rng);
    assert_eq!((w.edge, w.s_m), (2, 0.0));
    // Steps between decisions: it does not step off, although it was walking.
    for _ in 0..24 {
        w.step(&g, &red, 0.002, false, &mut rng);
    }
    assert!(
        !w.on_crossing(&g),
        "walked onto the crossing at {:.3} m",
        w.s_m
    );
    assert_eq!(w.speed_mps, 0.0);
    // A decision that refuses keeps it there; one that allows lets it go.
    w.step(&g, &red, 0.002, true, &mut rng);
    assert!(!w.on_crossing(&g));
    let green = Signal { may_cross: true };
    w.step(&g, &green, 0.002, true, &mut rng);
    assert!(w.on_crossing(&g));
    // Once on the crossing it goes on between decisions.
    for _ in 0..100 {
        w.step(&g, &red, 0.002, false, &mut rng);
    }
    assert!(w.s_m > 0.25, "{:.3} m", w.s_m);
}

//! Pedestrians: they walk the sidewalk network at their own pace, turn at random (seeded),
//! and cross at crosswalks on their signal (when the crossed road has red long enough to
//! cross) or, where there is none, when no vehicle is close.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::sidewalks::{SidewalkGraph, WalkKind};
use crate::town::network::v2;

/// One pedestrian.
#[derive(Debug, Clone)]
pub struct Walker {
    /// The edge being walked.
    pub edge: usize,
    /// Distance along it (m).
    pub s_m: f64,
    /// Walking speed (m/s).
    pub pace_mps: f64,
    /// Current speed (m/s): zero while waiting at a kerb.
    pub speed_mps: f64,
    /// Something stands right ahead (checked at the decision rate): wait.
    pub blocked: bool,
    /// How long the walker has been blocked (s); after 2 s it turns back.
    pub blocked_for_s: f64,
}

/// What the world tells a pedestrian about crossing.
pub trait CrossingView {
    /// Whether crossing on `crosswalk` may start now, taking `duration_s` to cross.
    fn may_cross(&self, crosswalk: usize, duration_s: f64) -> bool;
    /// Whether a vehicle stands within reach of `at`.
    fn vehicle_at(&self, at: [f64; 2]) -> bool;
}

impl Walker {
    /// Position and heading.
    pub fn pose(&self, g: &SidewalkGraph) -> ([f64; 2], f64) {
        let e = g.edges[self.edge];
        let (a, b) = (g.points[e.from], g.points[e.to]);
        let len = v2::dist(a, b).max(1e-9);
        let t = (self.s_m / len).clamp(0.0, 1.0);
        let d = v2::sub(b, a);
        (v2::add(a, v2::scale(d, t)), d[1].atan2(d[0]))
    }

    /// Whether the walker is on a crossing.
    pub fn on_crossing(&self, g: &SidewalkGraph) -> bool {
        matches!(g.edges[self.edge].kind, WalkKind::Crossing { .. }) && self.s_m > 0.0
    }

    /// One step of `dt_s`. At a kerb the walker asks whether to cross only when `decide` is
    /// set (the decision rate); otherwise it keeps waiting.
    pub fn step(
        &mut self,
        g: &SidewalkGraph,
        view: &dyn CrossingView,
        dt_s: f64,
        decide: bool,
        rng: &mut ChaCha8Rng,
    ) {
        let e = g.edges[self.edge];
        let len = v2::dist(g.points[e.from], g.points[e.to]);
        // At the kerb of a crossing: wait for the signal or a gap. Only a decision lets a
        // walker step off, also one that has just arrived at the kerb between two decisions.
        if let WalkKind::Crossing { crosswalk } = e.kind
            && self.s_m <= 0.0
            && (!decide || !view.may_cross(crosswalk, len / self.pace_mps + 2.0))
        {
            self.speed_mps = 0.0;
            return;
        }
        // On a crossing, never walk into a vehicle standing across it.
        if decide {
            self.blocked = matches!(e.kind, WalkKind::Crossing { .. }) && {
                let (p, h) = self.pose(g);
                view.vehicle_at(v2::add(p, [0.9 * h.cos(), 0.9 * h.sin()]))
            };
        }
        if self.blocked {
            self.speed_mps = 0.0;
            self.blocked_for_s += dt_s;
            // A car stands across the crossing and waits for us: turn back to the kerb we came
            // from (edges come in pairs, each followed by its reverse).
            if self.blocked_for_s > 2.0 {
                self.edge ^= 1;
                self.s_m = (len - self.s_m).max(0.0);
                self.blocked = false;
                self.blocked_for_s = 0.0;
            }
            return;
        }
        self.blocked_for_s = 0.0;
        self.speed_mps = self.pace_mps;
        self.s_m += self.pace_mps * dt_s;
        if self.s_m >= len {
            let at = e.to;
            let back = e.from;
            let options: Vec<usize> = g.out[at]
                .iter()
                .copied()
                .filter(|&o| g.edges[o].to != back)
                .collect();
            let options = if options.is_empty() {
                g.out[at].clone()
            } else {
                options
            };
            if options.is_empty() {
                self.s_m = len;
                self.speed_mps = 0.0;
                return;
            }
            self.edge = options[rng.random_range(0..options.len())];
            self.s_m = 0.0;
        }
    }
}

#[cfg(test)]
#[path = "walker_tests.rs"]
mod tests;

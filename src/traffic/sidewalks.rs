//! The pedestrian network: points on the sidewalks at the ends of every road side, joined
//! along the sidewalks, around junction corners and across the crosswalks.

use crate::town::network::{Network, sidewalk_corner, v2};

/// What an edge of the pedestrian network is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WalkKind {
    /// Along a sidewalk.
    Sidewalk,
    /// Across a road on crosswalk `crosswalk`.
    Crossing {
        /// Index into the network's crosswalks.
        crosswalk: usize,
    },
}

/// An edge.
#[derive(Debug, Clone, Copy)]
pub struct WalkEdge {
    /// Start node.
    pub from: usize,
    /// End node.
    pub to: usize,
    /// Kind.
    pub kind: WalkKind,
}

/// The pedestrian network.
#[derive(Debug, Clone, Default)]
pub struct SidewalkGraph {
    /// Node positions.
    pub points: Vec<[f64; 2]>,
    /// Directed edges (both directions present).
    pub edges: Vec<WalkEdge>,
    /// Outgoing edge ids per node.
    pub out: Vec<Vec<usize>>,
}

impl SidewalkGraph {
    fn node(&mut self, p: [f64; 2]) -> usize {
        if let Some(i) = self.points.iter().position(|q| v2::dist(*q, p) < 0.3) {
            return i;
        }
        self.points.push(p);
        self.out.push(vec![]);
        self.points.len() - 1
    }

    fn link(&mut self, a: usize, b: usize, kind: WalkKind) {
        if a == b {
            return;
        }
        for (f, t) in [(a, b), (b, a)] {
            self.out[f].push(self.edges.len());
            self.edges.push(WalkEdge {
                from: f,
                to: t,
                kind,
            });
        }
    }

    /// Builds the graph of a network's sidewalks and crosswalks.
    pub fn build(net: &Network) -> Self {
        let mut g = Self::default();
        // Per road side: the chain of stations along it (ends and crosswalks).
        for (ri, r) in net.roads.iter().enumerate() {
            if r.spec.sidewalk_m <= 0.0 {
                continue;
            }
            let a = net.nodes[r.spec.from].spec.at;
            let off = r.half_width_m + r.spec.sidewalk_m / 2.0;
            let right = v2::right(r.dir);
            // Stations along the road: its ends and every crosswalk on it.
            let mut stations: Vec<(f64, Option<usize>)> =
                vec![(r.clear_from_m, None), (r.length_m - r.clear_to_m, None)];
            for (ci, cw) in net.crosswalks.iter().enumerate() {
                if cw.road == ri {
                    let s = v2::dot(v2::sub(cw.centre, a), r.dir);
                    stations.push((s, Some(ci)));
                }
            }
            stations.sort_by(|x, y| x.0.total_cmp(&y.0));
            for side in [1.0, -1.0] {
                let mut prev: Option<usize> = None;
                for (s, _) in &stations {
                    let p = v2::add(
                        v2::add(a, v2::scale(r.dir, *s)),
                        v2::scale(right, side * off),
                    );
                    let n = g.node(p);
                    if let Some(q) = prev {
                        g.link(q, n, WalkKind::Sidewalk);
                    }
                    prev = Some(n);
                }
            }
            for (s, cw) in &stations {
                if let Some(ci) = cw {
                    let base = v2::add(a, v2::scale(r.dir, *s));
                    let l = g.node(v2::add(base, v2::scale(right, -off)));
                    let rn = g.node(v2::add(base, v2::scale(right, off)));
                    g.link(l, rn, WalkKind::Crossing { crosswalk: *ci });
                }
            }
        }
        // Around the corners of junctions: the left side of each arm to the right side of
        // the next arm counter-clockwise, around the outside of an outside corner or of a
        // roundabout.
        for ni in 0..net.nodes.len() {
            for i in 0..net.nodes[ni].arms.len() {
                let Some((pa, pb, between)) = sidewalk_corner(net, ni, i) else {
                    continue;
                };
                let mut prev = g.node(pa);
                for x in between.into_iter().chain(std::iter::once(pb)) {
                    let next = g.node(x);
                    g.link(prev, next, WalkKind::Sidewalk);
                    prev = next;
                }
            }
        }
        g
    }
}

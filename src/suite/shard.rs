//! Shards: a deterministic partition of a suite's episodes into N parts of about equal
//! expected cost (longest first, each to the lightest shard so far; ties by position), so
//! every episode is in exactly one shard and the same suite splits alike on every node.

use super::SuiteError;
use super::expand::Episode;
use crate::agent::AgentChoice;
use crate::agent::AgentKind;

/// `--shard I/N`: this process's part and the number of parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// I (from 0).
    pub index: u32,
    /// N.
    pub count: u32,
}

impl Shard {
    /// The whole suite.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// A shard, checked.
    ///
    /// # Errors
    /// [`SuiteError::Shard`] unless 0 ≤ I < N.
    pub fn new(index: u32, count: u32) -> Result<Self, SuiteError> {
        if count == 0 || index >= count {
            return Err(SuiteError::Shard { index, count });
        }
        Ok(Self { index, count })
    }

    /// Reads `I/N`.
    ///
    /// # Errors
    /// [`SuiteError::Invalid`] when it is not two numbers; [`SuiteError::Shard`] when out of
    /// range.
    pub fn parse(text: &str) -> Result<Self, SuiteError> {
        let bad = || SuiteError::Invalid {
            origin: "--shard".into(),
            field: text.to_owned(),
            message: "expected I/N, e.g. 0/4".into(),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Self::new(i, n)
    }
}

/// The expected wall cost of an episode, in arbitrary units: the route's length over the
/// agent's usual speed (the cautious agent drives at most 5 m/s), more with LLM-RCO, capped by
/// the game-time limit.
pub fn expected_cost(e: &Episode) -> f64 {
    let length_m = e.route_length_m.unwrap_or(1000.0);
    let speed_mps = match e.agent {
        AgentChoice::Builtin(AgentKind::Aggressive) => 8.0,
        AgentChoice::Builtin(AgentKind::Cautious) => 3.5,
        AgentChoice::Builtin(AgentKind::Expert) => 7.0,
        // A user's agent: unknown; as the expert.
        AgentChoice::Python { .. } => 7.0,
    };
    let mut game_s = length_m / speed_mps;
    if let Some(cap) = e.settings.max_game_s {
        game_s = game_s.min(cap);
    }
    if e.rco.is_some() && e.deficit.class != crate::deficit::DeficitClass::None {
        game_s *= 1.3;
    }
    game_s
}

/// The positions (into `costs`) that shard `shard` runs, in ascending order.
pub fn partition(costs: &[f64], shard: Shard) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0.0_f64; shard.count as usize];
    let mut mine = Vec::new();
    for k in order {
        let mut lightest = 0;
        for (s, l) in load.iter().enumerate() {
            if *l < load[lightest] {
                lightest = s;
            }
        }
        load[lightest] += costs[k].max(0.0);
        if lightest == shard.index as usize {
            mine.push(k);
        }
    }
    mine.sort_unstable();
    mine
}

//! The cost and latency ledger of an episode's LLM calls — the `llm` object of
//! `rco run --json`: calls, cache hits, failures by kind, repairs, fallbacks, latency p50/p95,
//! tokens in and out, and the estimated cost from a price table.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Why a call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// No reply within the timeout.
    Timeout,
    /// The server could not be reached.
    Connect,
    /// 429.
    RateLimited,
    /// 5xx.
    Server,
    /// Another 4xx (bad request, authentication, unknown model).
    Client,
    /// The body or the content was not JSON.
    InvalidJson,
    /// The JSON did not match the reply type or failed its checks.
    SchemaViolation,
    /// The reply had no content.
    EmptyReply,
    /// Replaying offline and the cache has no entry.
    ReplayMiss,
}

impl FailureKind {
    /// All kinds.
    pub const ALL: [FailureKind; 9] = [
        Self::Timeout,
        Self::Connect,
        Self::RateLimited,
        Self::Server,
        Self::Client,
        Self::InvalidJson,
        Self::SchemaViolation,
        Self::EmptyReply,
        Self::ReplayMiss,
    ];

    /// The name.
    pub fn key(self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::Connect => "connect",
            Self::RateLimited => "rate_limited",
            Self::Server => "server",
            Self::Client => "client",
            Self::InvalidJson => "invalid_json",
            Self::SchemaViolation => "schema_violation",
            Self::EmptyReply => "empty_reply",
            Self::ReplayMiss => "replay_miss",
        }
    }

    /// Whether a retry may help.
    pub fn retryable(self) -> bool {
        matches!(
            self,
            Self::Timeout | Self::Connect | Self::RateLimited | Self::Server
        )
    }
}

/// Price of a model (US dollars per million tokens).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Price {
    /// Input (prompt) tokens.
    pub input_per_mtok: f64,
    /// Output (completion) tokens.
    pub output_per_mtok: f64,
}

/// Default prices (list prices of late 2025; configurable with `[llm.prices]`). Models not
/// listed cost nothing (local servers).
pub fn default_prices() -> BTreeMap<String, Price> {
    [
        ("gpt-4o-mini", 0.15, 0.60),
        ("gpt-4o", 2.50, 10.0),
        ("gpt-4.1-mini", 0.40, 1.60),
        ("gemini-2.0-flash", 0.10, 0.40),
        ("gemini-2.5-flash", 0.30, 2.50),
    ]
    .into_iter()
    .map(|(m, i, o)| {
        (
            m.to_owned(),
            Price {
                input_per_mtok: i,
                output_per_mtok: o,
            },
        )
    })
    .collect()
}

/// The ledger.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LlmStats {
    /// Calls made by module (`hazard_inference`, `motion_planning`, `safety_constraints`),
    /// each answered from the cache or the server.
    pub calls: BTreeMap<&'static str, u64>,
    /// HTTP requests sent (retries and repairs included).
    pub requests: u64,
    /// Answers taken from the cache.
    pub cache_hits: u64,
    /// Failures by kind (every failed request, retried or not).
    pub failures: BTreeMap<&'static str, u64>,
    /// Repair attempts after an invalid reply.
    pub repairs: u64,
    /// Calls that gave up: the controller brakes and replans.
    pub fallbacks: u64,
    /// Median latency of answered requests (s).
    pub latency_p50_s: f64,
    /// 95th-percentile latency (s).
    pub latency_p95_s: f64,
    /// Total time spent waiting for the servers (s).
    pub latency_total_s: f64,
    /// Prompt tokens.
    pub tokens_in: u64,
    /// Completion tokens.
    pub tokens_out: u64,
    /// Estimated cost (US dollars).
    pub cost_usd: f64,
    /// Models used.
    pub models: Vec<String>,
    #[serde(skip)]
    latencies: Vec<f64>,
}

impl LlmStats {
    /// A ledger with every key at zero.
    pub fn new() -> Self {
        let mut s = Self::default();
        for k in FailureKind::ALL {
            s.failures.insert(k.key(), 0);
        }
        for m in ["hazard_inference", "motion_planning", "safety_constraints"] {
            s.calls.insert(m, 0);
        }
        s
    }

    /// Counts a failure.
    pub fn fail(&mut self, kind: FailureKind) {
        *self.failures.entry(kind.key()).or_default() += 1;
    }

    /// Counts an answered request.
    pub fn answered(
        &mut self,
        model: &str,
        latency_s: f64,
        tokens_in: u64,
        tokens_out: u64,
        prices: &BTreeMap<String, Price>,
    ) {
        self.latencies.push(latency_s);
        self.latency_total_s += latency_s;
        self.tokens_in += tokens_in;
        self.tokens_out += tokens_out;
        if let Some(p) = prices.get(model) {
            self.cost_usd +=
                (tokens_in as f64 * p.input_per_mtok + tokens_out as f64 * p.output_per_mtok) / 1e6;
        }
        if !self.models.iter().any(|m| m == model) {
            self.models.push(model.to_owned());
        }
        self.latency_p50_s = percentile(&self.latencies, 0.50);
        self.latency_p95_s = percentile(&self.latencies, 0.95);
    }
}

/// The `q` quantile (nearest rank) of `values`.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 10.0);
        assert_eq!(percentile(&v, 0.95), 19.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }

    #[test]
    fn cost_follows_the_price_table() {
        let mut s = LlmStats::new();
        s.answered("gpt-4o-mini", 0.5, 1_000_000, 500_000, &default_prices());
        assert!((s.cost_usd - (0.15 + 0.30)).abs() < 1e-9);
        s.answered("local-qwen", 0.1, 1_000, 10, &default_prices());
        assert!((s.cost_usd - 0.45).abs() < 1e-9);
        assert_eq!(s.models, ["gpt-4o-mini", "local-qwen"]);
        assert_eq!(s.latency_p50_s, 0.1);
    }
}

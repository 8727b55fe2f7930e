//! The results file, laid out like the CARLA Leaderboard's (`_checkpoint.records[]` with
//! `scores`, `infractions`, `status`, `meta`) so existing parsers read it, with rco's own fields
//! beside them.

use serde::Serialize;
use serde_json::{Value, json};

use super::scoring::{Infraction, InfractionKind, RouteScores};

/// One route's record, with the plain and the variant scores.
#[derive(Debug, Clone, Serialize)]
pub struct RouteRecord {
    /// Route id.
    pub route_id: String,
    /// Leaderboard status string.
    pub status: String,
    /// Plain Leaderboard 1.0 scores.
    pub scores: RouteScores,
    /// Longest6 scores (stop signs carry no penalty).
    pub scores_longest6: RouteScores,
    /// Scores with red lights and stop signs excluded (the paper's deficit runs).
    pub scores_deficit_excluded: RouteScores,
    /// Infractions.
    pub infractions: Vec<Infraction>,
    /// Route length (m).
    pub route_length_m: f64,
    /// Game time (s).
    pub game_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
}

impl RouteRecord {
    /// The leaderboard-shaped record.
    pub fn leaderboard(&self, index: usize) -> Value {
        let mut infractions = serde_json::Map::new();
        for k in InfractionKind::ALL {
            let list: Vec<Value> = self
                .infractions
                .iter()
                .filter(|i| i.kind == k)
                .map(|i| Value::String(i.describe()))
                .collect();
            infractions.insert(k.key().to_owned(), Value::Array(list));
        }
        json!({
            "index": index,
            "route_id": self.route_id,
            "status": self.status,
            "infractions": infractions,
            "scores": {
                "score_route": self.scores.route_completion,
                "score_penalty": self.scores.infraction_score,
                "score_composed": self.scores.driving_score,
            },
            "meta": {
                "route_length": self.route_length_m,
                "duration_game": self.game_time_s,
                "duration_system": self.wall_time_s,
            },
        })
    }
}

/// The leaderboard results file of some records.
pub fn results_file(records: &[RouteRecord], extra: Value) -> Value {
    let n = records.len();
    let mean = |f: &dyn Fn(&RouteRecord) -> f64| {
        if n == 0 {
            0.0
        } else {
            records.iter().map(f).sum::<f64>() / n as f64
        }
    };
    json!({
        "_checkpoint": {
            "global_record": {
                "scores": {
                    "score_route": mean(&|r| r.scores.route_completion),
                    "score_penalty": mean(&|r| r.scores.infraction_score),
                    "score_composed": mean(&|r| r.scores.driving_score),
                },
            },
            "progress": [n, n],
            "records": records.iter().enumerate().map(|(i, r)| r.leaderboard(i)).collect::<Vec<_>>(),
        },
        "entry_status": "Finished",
        "eligible": true,
        "rco": extra,
    })
}

//! The results file, written as the CARLA Leaderboard 1.0 writes its checkpoint (the shapes of
//! its `save_record` and `save_global_record`, as its late official version computes them), so
//! its scripts (`merge_statistics.py`, `generate_evalai_results.py`,
//! `generate_evalai_stdout.py`) and TransFuser's `tools/result_parser.py` read it unchanged:
//! top-level `sensors`, `values`, `labels`, `entry_status`, `eligible`;
//! `_checkpoint.{global_record, progress, records}`; route records with `RouteScenario_<n>` ids
//! and infractions as the leaderboard's message strings; rco's own fields under `rco` (in the
//! file and in each record).

use serde::Serialize;
use serde_json::{Value, json};

use super::leaderboard_text::describe;
use super::monitor::EndReason;
use super::scoring::{Infraction, InfractionKind, RouteScores};

/// The leaderboard's infraction keys in the order of its `values` and `labels`.
pub const INFRACTION_KEYS: [InfractionKind; 9] = [
    InfractionKind::CollisionsPedestrian,
    InfractionKind::CollisionsVehicle,
    InfractionKind::CollisionsLayout,
    InfractionKind::RedLight,
    InfractionKind::StopInfraction,
    InfractionKind::OutsideRouteLanes,
    InfractionKind::RouteDev,
    InfractionKind::RouteTimeout,
    InfractionKind::VehicleBlocked,
];

/// The leaderboard's `labels`, in order.
pub const LABELS: [&str; 12] = [
    "Avg. driving score",
    "Avg. route completion",
    "Avg. infraction penalty",
    "Collisions with pedestrians",
    "Collisions with vehicles",
    "Collisions with layout",
    "Red lights infractions",
    "Stop sign infractions",
    "Off-road infractions",
    "Route deviations",
    "Route timeouts",
    "Agent blocked",
];

/// The status the leaderboard gives a run stopped by something other than the agent.
const CRASHED: &str = "Failed - Simulation crashed";

/// One route's record, with the plain and the variant scores.
#[derive(Debug, Clone, Serialize)]
pub struct RouteRecord {
    /// rco's route id (`doc_short`, `downtown_05`).
    pub route_id: String,
    /// The number in the leaderboard's id `RouteScenario_<n>`.
    pub scenario_index: u32,
    /// Leaderboard status string.
    pub status: String,
    /// Why the episode ended, in rco's words.
    pub end_reason: EndReason,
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
    /// The leaderboard's icons of the sensors the agent used.
    pub sensors: Vec<&'static str>,
}

impl RouteRecord {
    /// The leaderboard's id of the route.
    pub fn leaderboard_id(&self) -> String {
        format!("RouteScenario_{}", self.scenario_index)
    }

    /// The record as the leaderboard's `save_record` writes it, rco's extras under `rco`.
    pub fn leaderboard(&self, index: usize) -> Value {
        let mut infractions = serde_json::Map::new();
        for k in INFRACTION_KEYS {
            let list: Vec<Value> = self
                .infractions
                .iter()
                .filter(|i| i.kind == k)
                .map(|i| Value::String(describe(i)))
                .collect();
            infractions.insert(k.key().to_owned(), Value::Array(list));
        }
        json!({
            "index": index,
            "route_id": self.leaderboard_id(),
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
            "rco": {
                "route_id": self.route_id,
                "end_reason": self.end_reason,
                "scores_longest6": self.scores_longest6,
                "scores_deficit_excluded": self.scores_deficit_excluded,
                "infractions": self.infractions,
            },
        })
    }
}

/// The three score keys of a record, in the leaderboard's order.
const SCORE_KEYS: [&str; 3] = ["score_route", "score_penalty", "score_composed"];

/// The global record as the leaderboard's `compute_global_statistics(total)` makes it: scores
/// summed and divided by the total, their sample standard deviations (`"NaN"` for one route),
/// infractions as the sum over routes of each route's count per km driven on it, and the
/// non-completed routes under `meta.exceptions`.
pub fn global_record(records: &[RouteRecord]) -> Value {
    let shaped: Vec<Value> = records
        .iter()
        .enumerate()
        .map(|(i, r)| r.leaderboard(i))
        .collect();
    global_record_of(&shaped)
}

/// [`global_record`] of records already in the leaderboard's shape (as
/// [`RouteRecord::leaderboard`] writes them, or read back from a results file): what the
/// leaderboard itself reads of them — `route_id`, `status`, `scores`, the length of each
/// `infractions` list and `meta.route_length`.
pub fn global_record_of(records: &[Value]) -> Value {
    let total = records.len();
    let mut scores = serde_json::Map::new();
    let mut std_dev = serde_json::Map::new();
    let mut infractions = serde_json::Map::new();
    for k in INFRACTION_KEYS {
        // With no record the leaderboard leaves its list defaults.
        infractions.insert(k.key().to_owned(), json!([]));
    }
    let status = |r: &Value| r["status"].as_str().unwrap_or_default().to_owned();
    let exceptions: Vec<Value> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| status(r) != "Completed")
        .map(|(i, r)| json!([r["route_id"], i, status(r)]))
        .collect();
    let score = |r: &Value, key: &str| r["scores"][key].as_f64().unwrap_or(0.0);
    if total > 0 {
        for key in SCORE_KEYS {
            let values: Vec<f64> = records.iter().map(|r| score(r, key)).collect();
            let mean = values.iter().sum::<f64>() / total as f64;
            scores.insert(key.to_owned(), json!(mean));
            let sd = if total == 1 {
                json!("NaN")
            } else {
                let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
                json!((ss / (total - 1) as f64).sqrt())
            };
            std_dev.insert(key.to_owned(), sd);
        }
        for k in INFRACTION_KEYS {
            let rate: f64 = records
                .iter()
                .map(|r| {
                    // The late official version's `/ 100` (score_route is a percentage).
                    let length = r["meta"]["route_length"].as_f64().unwrap_or(0.0);
                    let km = (score(r, "score_route") / 100.0 * length / 1000.0).max(0.001);
                    let count = r["infractions"][k.key()].as_array().map_or(0, Vec::len);
                    count as f64 / km
                })
                .sum();
            infractions.insert(k.key().to_owned(), json!(rate));
        }
    } else {
        for key in SCORE_KEYS {
            scores.insert(key.to_owned(), json!(0));
        }
    }
    let mut global = json!({
        "index": -1,
        "route_id": -1,
        "status": if records.iter().all(|r| status(r) == "Completed") { "Completed" } else { "Failed" },
        "infractions": infractions,
        "scores": scores,
        "meta": {"exceptions": exceptions},
    });
    if total > 0 {
        global["scores_std_dev"] = Value::Object(std_dev);
    }
    global
}

/// The twelve `values` of `save_global_record`: `'{:.3f}'` of the global scores and
/// infractions in the order of [`LABELS`]; `"NaN"` each when there are no records.
fn values_of(global: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["score_composed", "score_route", "score_penalty"] {
        out.push(global["scores"][key].as_f64());
    }
    for k in INFRACTION_KEYS {
        out.push(global["infractions"][k.key()].as_f64());
    }
    if out.iter().any(Option::is_none) {
        return vec!["NaN".to_owned(); LABELS.len()];
    }
    out.into_iter()
        .map(|v| format!("{:.3}", v.unwrap_or(f64::NAN)))
        .collect()
}

/// The entry status and eligibility: `Crashed` (not eligible) when a route was stopped by
/// something other than the agent, as the leaderboard leaves a crashed run; else `Finished`,
/// or `Finished with agent errors` when a status names the agent.
fn entry_status(statuses: &[&str]) -> (&'static str, bool) {
    if statuses.contains(&CRASHED) {
        ("Crashed", false)
    } else if statuses.iter().any(|s| s.contains("Agent")) {
        ("Finished with agent errors", true)
    } else {
        ("Finished", true)
    }
}

/// The leaderboard results file of some records, with `extra` (rco's result) under `rco`.
pub fn results_file(records: &[RouteRecord], extra: Value) -> Value {
    let shaped: Vec<Value> = records
        .iter()
        .enumerate()
        .map(|(i, r)| r.leaderboard(i))
        .collect();
    let sensors = records
        .first()
        .map(|r| r.sensors.clone())
        .unwrap_or_default();
    results_file_of(shaped, json!(sensors), extra)
}

/// [`results_file`] of records already in the leaderboard's shape (their `index` as given),
/// with the `sensors` icons and `extra` under `rco`: how `rco suite report` merges the
/// episodes of a suite into one file.
pub fn results_file_of(records: Vec<Value>, sensors: Value, extra: Value) -> Value {
    let n = records.len();
    let global = global_record_of(&records);
    let statuses: Vec<&str> = records
        .iter()
        .map(|r| r["status"].as_str().unwrap_or_default())
        .collect();
    let (status, eligible) = entry_status(&statuses);
    json!({
        "_checkpoint": {
            "records": records,
            "progress": [n, n],
            "global_record": global,
        },
        "sensors": sensors,
        "values": values_of(&global),
        "labels": LABELS,
        "entry_status": status,
        "eligible": eligible,
        "rco": extra,
    })
}

/// The file's text as the leaderboard's `save_dict` writes it: keys sorted, indented by 4.
pub fn results_text(file: &Value) -> String {
    let mut out = Vec::new();
    let formatter = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    let mut ser = serde_json::Serializer::with_formatter(&mut out, formatter);
    // A `Value` of plain data always serialises.
    let _ = file.serialize(&mut ser);
    String::from_utf8(out).unwrap_or_default()
}

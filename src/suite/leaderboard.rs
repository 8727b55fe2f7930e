//! `results.json`: the suite's episodes merged into one file of the CARLA leaderboard's shape
//! (its statistics manager's checkpoint, as `rco run --results` writes one route's), so the
//! leaderboard's tools read a whole suite: `_checkpoint.records` — each finished episode's
//! record in the suite's order, `index` its place there, `rco` extended with the episode's id,
//! hash, route set, agent, configuration, deficit and seed — and `_checkpoint.global_record`
//! over all of them (`crate::metrics::results::global_record_of`). Failed episodes have no
//! record (they never drove); they are listed under the top-level `rco` with the missing ones.

use serde_json::{Value, json};

use super::store::{EpisodeRecord, Manifest, RecordOutcome};
use crate::metrics::results::results_file_of;

/// The merged file of a suite's records (by hash) in the manifest's order.
pub fn results_file(
    manifest: &Manifest,
    records: &std::collections::BTreeMap<String, EpisodeRecord>,
) -> Value {
    let mut shaped = Vec::new();
    let mut sensors = Value::Array(Vec::new());
    let (mut failed, mut missing, mut unrecorded) = (Vec::new(), Vec::new(), Vec::new());
    for x in &manifest.episodes {
        let Some(r) = records.get(&x.hash) else {
            missing.push(json!(x.id));
            continue;
        };
        if r.outcome == RecordOutcome::Failed {
            failed.push(json!({"id": x.id, "error": r.error}));
            continue;
        }
        let Some(lb) = r.result.as_ref().and_then(|v| v.get("leaderboard")) else {
            // A record of a runner that keeps no leaderboard record.
            unrecorded.push(json!(x.id));
            continue;
        };
        let mut record = lb["record"].clone();
        if sensors.as_array().is_some_and(Vec::is_empty) {
            sensors = lb["sensors"].clone();
        }
        record["index"] = json!(shaped.len());
        if let Some(rco) = record.get_mut("rco").and_then(Value::as_object_mut) {
            for (k, v) in [
                ("episode_id", json!(x.id)),
                ("episode_hash", json!(x.hash)),
                ("route_set", json!(x.route_set)),
                ("agent", json!(x.agent)),
                ("configuration", json!(x.configuration)),
                ("deficit", json!(x.deficit)),
                ("seed", json!(x.seed)),
            ] {
                rco.insert(k.into(), v);
            }
        }
        shaped.push(record);
    }
    let extra = json!({
        "suite": manifest.suite,
        "rco_version": manifest.rco_version,
        "episodes": manifest.episodes.len(),
        "failed": failed,
        "missing": missing,
        "without_leaderboard_record": unrecorded,
    });
    results_file_of(shaped, sensors, extra)
}

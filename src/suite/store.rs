//! The results folder of `rco suite run --out DIR`: `suite.json` (the manifest: the suite's
//! name, the rco version, every episode's id and hash) and `episodes/<hash>.json`, one record
//! per finished or failed episode, each written atomically (a temporary file, synced, then
//! renamed), so a process killed at any moment leaves whole records or none: a rerun skips the
//! episodes that have one and runs the rest. Shards may share a folder (each writes only its
//! own episodes' records; the manifest is the same for all).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::expand::Episode;
use super::{RCO_VERSION, SuiteError};

/// `suite.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The suite's name.
    pub suite: String,
    /// The rco version that wrote the folder.
    pub rco_version: String,
    /// Where the suite came from (a file or `builtin:<name>`).
    pub origin: String,
    /// Every episode: position, id and hash.
    pub episodes: Vec<ManifestEntry>,
}

/// One episode in the manifest: enough to place it in the report's tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Position.
    pub index: usize,
    /// Readable id.
    pub id: String,
    /// Hash (the record's file name).
    pub hash: String,
    /// The route set.
    pub route_set: String,
    /// The route's id.
    pub route: String,
    /// The agent.
    pub agent: String,
    /// The configuration.
    pub configuration: String,
    /// The deficit's label (`none`, a class, or `class-pattern-fill`).
    pub deficit: String,
    /// The seed.
    pub seed: u64,
}

impl Manifest {
    /// The manifest of a suite's episodes.
    pub fn of(suite: &str, origin: &str, episodes: &[Episode]) -> Self {
        Self {
            suite: suite.to_owned(),
            rco_version: RCO_VERSION.to_owned(),
            origin: origin.to_owned(),
            episodes: episodes
                .iter()
                .map(|e| ManifestEntry {
                    index: e.index,
                    id: e.id.clone(),
                    hash: e.hash.clone(),
                    route_set: e.route_set.clone(),
                    route: e.route.clone(),
                    agent: super::expand::agent_key(&e.agent),
                    configuration: e.configuration.clone(),
                    deficit: e.deficit_label(),
                    seed: e.seed,
                })
                .collect(),
        }
    }
}

/// What became of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordOutcome {
    /// It ran to its end and was scored.
    Finished,
    /// It could not start, or it panicked: `error` says why.
    Failed,
}

/// `episodes/<hash>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The suite's name.
    pub suite: String,
    /// The rco version that ran it.
    pub rco_version: String,
    /// The episode.
    pub episode: Episode,
    /// Finished or failed.
    pub outcome: RecordOutcome,
    /// Why it failed.
    pub error: Option<String>,
    /// The result as `rco run --json` prints it (LLM-RCO's per-tick trace left out).
    pub result: Option<serde_json::Value>,
    /// Wall time of the episode, setup included (s).
    pub wall_s: f64,
}

/// A results folder.
#[derive(Debug, Clone)]
pub struct ResultsDir {
    root: PathBuf,
}

fn json_error(path: &Path, e: impl std::fmt::Display) -> SuiteError {
    SuiteError::Results {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

impl ResultsDir {
    /// A folder to read.
    pub fn at(root: &Path) -> Self {
        Self {
            root: root.to_owned(),
        }
    }

    /// The folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Where an episode's record goes.
    pub fn record_path(&self, hash: &str) -> PathBuf {
        self.root.join("episodes").join(format!("{hash}.json"))
    }

    /// Makes the folder for `manifest`'s suite, or checks that the one there holds the same
    /// suite from the same rco version, and writes the manifest (the episode list may have
    /// grown: records are by hash and stay valid).
    ///
    /// # Errors
    /// [`SuiteError::Mixed`] for another suite or version; [`SuiteError::File`] or
    /// [`SuiteError::Results`] for files that cannot be made or read.
    pub fn prepare(root: &Path, manifest: &Manifest) -> Result<Self, SuiteError> {
        let dir = Self::at(root);
        let episodes = root.join("episodes");
        std::fs::create_dir_all(&episodes).map_err(|e| crate::files::FileError {
            action: "creating directory",
            path: episodes.clone(),
            error: e,
        })?;
        if let Some(found) = dir.manifest()? {
            check_same(root, &found, &manifest.suite)?;
        }
        let text = serde_json::to_string_pretty(manifest).map_err(|e| json_error(root, e))?;
        crate::files::write_atomic(&root.join("suite.json"), text.as_bytes())?;
        Ok(dir)
    }

    /// The manifest, if the folder has one.
    ///
    /// # Errors
    /// [`SuiteError::Results`] when it does not read.
    pub fn manifest(&self) -> Result<Option<Manifest>, SuiteError> {
        let path = self.root.join("suite.json");
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| json_error(&path, e)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(json_error(&path, e)),
        }
    }

    /// Every record in the folder, by hash. A file that does not read as a record of this
    /// suite is an error naming it.
    ///
    /// # Errors
    /// [`SuiteError::Results`].
    pub fn records(&self) -> Result<BTreeMap<String, EpisodeRecord>, SuiteError> {
        let mut out = BTreeMap::new();
        for path in self.record_files()? {
            let text = std::fs::read_to_string(&path).map_err(|e| json_error(&path, e))?;
            let record: EpisodeRecord =
                serde_json::from_str(&text).map_err(|e| json_error(&path, e))?;
            out.insert(record.episode.hash.clone(), record);
        }
        Ok(out)
    }

    /// The hashes that have a readable record, and whether each finished; files that do not
    /// read are left out (their episodes run again and replace them).
    ///
    /// # Errors
    /// [`SuiteError::Results`] when the folder cannot be listed.
    pub fn done(&self) -> Result<BTreeMap<String, RecordOutcome>, SuiteError> {
        let mut out = BTreeMap::new();
        for path in self.record_files()? {
            let parsed = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| serde_json::from_str::<EpisodeRecord>(&t).ok());
            match parsed {
                Some(r) => {
                    out.insert(r.episode.hash, r.outcome);
                }
                None => log::warn!("{}: not a record; its episode runs again", path.display()),
            }
        }
        Ok(out)
    }

    fn record_files(&self) -> Result<Vec<PathBuf>, SuiteError> {
        let dir = self.root.join("episodes");
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
            Err(e) => return Err(json_error(&dir, e)),
        };
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "json")
                    && p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| !n.starts_with('.'))
            })
            .collect();
        files.sort();
        Ok(files)
    }

    /// Writes an episode's record atomically.
    ///
    /// # Errors
    /// [`SuiteError::File`]; an earlier record of the episode is then unchanged.
    pub fn write(&self, record: &EpisodeRecord) -> Result<(), SuiteError> {
        let path = self.record_path(&record.episode.hash);
        let text = serde_json::to_string_pretty(record).map_err(|e| json_error(&path, e))?;
        crate::files::write_atomic(&path, text.as_bytes())?;
        Ok(())
    }
}

/// Where `--record` keeps an episode's recording, relative to the results folder.
pub fn recording_path(hash: &str) -> String {
    format!("recordings/{hash}.rrd")
}

/// Whether a record is a failure for `--record failures`: it failed, or it finished with an
/// infraction (a route timeout aside) or a route deviation.
pub fn is_failure(outcome: RecordOutcome, result: Option<&serde_json::Value>) -> bool {
    if outcome == RecordOutcome::Failed {
        return true;
    }
    result
        .and_then(|r| r.get("infractions"))
        .and_then(serde_json::Value::as_array)
        .is_some_and(|list| {
            list.iter().any(|i| {
                i.get("kind")
                    .and_then(serde_json::Value::as_str)
                    .is_some_and(|k| k != "route_timeout")
            })
        })
}

/// Refuses a folder of another suite or rco version.
fn check_same(root: &Path, found: &Manifest, suite: &str) -> Result<(), SuiteError> {
    if found.suite != suite || found.rco_version != RCO_VERSION {
        return Err(SuiteError::Mixed {
            dir: root.to_owned(),
            found: found.suite.clone(),
            found_version: found.rco_version.clone(),
            expected: suite.to_owned(),
            expected_version: RCO_VERSION.to_owned(),
        });
    }
    Ok(())
}

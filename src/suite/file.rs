//! The suite file: its shape (serde with unknown keys refused; the JSON schema `rco suite
//! schema` prints is generated from the same types), the checks the types cannot say (empty
//! lists, duplicates, ranges, LLM-RCO settings on a configuration without LLM-RCO), and the
//! built-in suites (`suites/*.toml`, compiled in). Expansion into episodes is `expand`'s.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use schemars::JsonSchema;

use crate::agent::AgentChoice;
use serde::{Deserialize, Serialize};

use super::SuiteError;
use crate::closed_loop::ReasonerKind;
use crate::deficit::{DeficitClass, DeficitFill, DeficitPattern};
use crate::metrics::monitor::RouteTimeout;
use crate::render::{LodBudget, Renderer};
use crate::traffic::Density;

/// The built-in suites: name and text (`suites/<name>.toml`).
pub const BUILTIN_SUITES: [(&str, &str); 6] = [
    ("smoke", include_str!("../../suites/smoke.toml")),
    ("table1", include_str!("../../suites/table1.toml")),
    ("ablation", include_str!("../../suites/ablation.toml")),
    ("step_limit", include_str!("../../suites/step_limit.toml")),
    (
        "speed_control",
        include_str!("../../suites/speed_control.toml"),
    ),
    (
        "plan_vs_tick",
        include_str!("../../suites/plan_vs_tick.toml"),
    ),
];

/// A suite file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The suite's name: letters, digits, `_` and `-` (results are tagged with it).
    pub name: String,
    /// What the suite is for.
    #[serde(default)]
    pub description: String,
    /// The route sets (a report row per route set).
    pub route_sets: Vec<RouteSet>,
    /// The agents that drive: `aggressive`, `cautious`, `expert`, or a user's Python agent
    /// `python:FILE[:Class]` (FILE relative to the suite file; see docs/agents.md).
    pub agents: Vec<AgentChoice>,
    /// The deficit settings crossed with every configuration that has `deficit = true`.
    #[serde(default)]
    pub deficits: Deficits,
    /// The configurations (no deficit, deficit, deficit with LLM-RCO, …).
    pub configurations: Vec<Configuration>,
    /// Seeds of the traffic, the deficit and the perception noise (the report's mean ± std is
    /// over them).
    pub seeds: Vec<u64>,
    /// Settings every episode shares.
    #[serde(default)]
    pub run: RunSettings,
}

/// A named set of routes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RouteSet {
    /// The set's name (letters, digits, `_`, `-`).
    pub name: String,
    /// A named benchmark whose routes come first.
    #[serde(default)]
    pub benchmark: Option<Benchmark>,
    /// Route ids (see `rco routes`) or route `.toml` files (relative to the suite file).
    #[serde(default)]
    pub routes: Vec<String>,
}

/// A named benchmark of routes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Benchmark {
    /// The thirteen built-in routes (`rco routes`), in their order.
    Builtin,
    /// The 36 routes of `bench36` (`rco routes --benchmark bench36`), in their order.
    Bench36,
}

impl Benchmark {
    /// The route ids.
    pub fn routes(self) -> Vec<String> {
        match self {
            Self::Builtin => crate::route::BUILTIN_ROUTES
                .iter()
                .map(|(id, _)| (*id).to_owned())
                .collect(),
            Self::Bench36 => crate::route::benchmark::BENCH36
                .iter()
                .map(|(id, _)| (*id).to_owned())
                .collect(),
        }
    }
}

fn default_classes() -> Vec<DeficitClass> {
    vec![
        DeficitClass::TrafficLight,
        DeficitClass::StopSign,
        DeficitClass::Pedestrian,
        DeficitClass::Bicycle,
    ]
}

fn default_patterns() -> Vec<DeficitPattern> {
    vec![DeficitPattern::Consistent]
}

fn default_fills() -> Vec<DeficitFill> {
    vec![DeficitFill::Black]
}

fn default_margin_px() -> u32 {
    3
}

/// Deficit settings: every class × pattern × fill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Deficits {
    /// Classes masked (default: the four of the paper).
    #[serde(default = "default_classes")]
    pub classes: Vec<DeficitClass>,
    /// Patterns (default: `consistent`).
    #[serde(default = "default_patterns")]
    pub patterns: Vec<DeficitPattern>,
    /// Fills (default: `black`).
    #[serde(default = "default_fills")]
    pub fills: Vec<DeficitFill>,
    /// Margin around each object's box (px, default 3).
    #[serde(default = "default_margin_px")]
    pub margin_px: u32,
}

impl Default for Deficits {
    fn default() -> Self {
        Self {
            classes: default_classes(),
            patterns: default_patterns(),
            fills: default_fills(),
            margin_px: default_margin_px(),
        }
    }
}

/// An LLM-RCO module, for ablations.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Module {
    /// Hazard inference.
    Hi,
    /// The short-term motion planner.
    St,
    /// The action condition verifier.
    Av,
    /// The safety constraints.
    Sc,
}

impl Module {
    /// The name `--rco-ablate` takes.
    pub fn key(self) -> &'static str {
        match self {
            Self::Hi => "hi",
            Self::St => "st",
            Self::Av => "av",
            Self::Sc => "sc",
        }
    }
}

/// One configuration: a column group of the paper's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Configuration {
    /// The configuration's name (letters, digits, `_`, `-`).
    pub name: String,
    /// Whether the deficit settings apply (crossed with every class × pattern × fill); off:
    /// one episode without a deficit.
    #[serde(default)]
    pub deficit: bool,
    /// LLM-RCO on (`rco run --rco on`).
    #[serde(default)]
    pub rco: bool,
    /// The reasoner (`rules` unless said; `llm` needs `rco_config` naming the endpoint).
    #[serde(default)]
    pub reasoner: Option<ReasonerKind>,
    /// An `--rco-config` file (relative to the suite file): LLM-RCO's settings and endpoints.
    #[serde(default)]
    pub rco_config: Option<PathBuf>,
    /// Modules switched off (the paper's ablation).
    #[serde(default)]
    pub ablate: Vec<Module>,
    /// Most condition-action pairs in one plan (`--rco-step-limit`).
    #[serde(default)]
    pub step_limit: Option<usize>,
}

/// Which clock limits the route (`rco run --clock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Clock {
    /// Game time: inference excluded, no wall-clock limit (the paper's Table 1).
    #[default]
    Game,
    /// System time: a wall-clock limit counting inference (30 minutes unless `wall_limit_s`).
    System,
}

/// Settings every episode of the suite shares.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// `game` or `system` (`rco run --clock`).
    #[serde(default)]
    pub clock: Clock,
    /// The wall-clock limit (s; `rco run --wall-limit-s`).
    #[serde(default)]
    pub wall_limit_s: Option<f64>,
    /// Whether game time ends the route: `none` or `leaderboard`.
    #[serde(default)]
    pub route_timeout: RouteTimeout,
    /// Traffic density (default: each route's own).
    #[serde(default)]
    pub density: Option<Density>,
    /// Stop each episode after this much game time (s): short smoke runs.
    #[serde(default)]
    pub max_game_s: Option<f64>,
    /// Perception noise: probability that a detection is missed in a frame.
    #[serde(default)]
    pub miss_probability: f64,
    /// Perception noise: box jitter (px).
    #[serde(default)]
    pub box_jitter_px: u32,
    /// The Python that runs the suite's Python agents (`rco run --agent-python`; default:
    /// `RCO_AGENT_PYTHON`, else `python3`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent_python: Option<PathBuf>,
    /// Levels of detail: draw far people and tree crowns with coarse meshes where that moves
    /// their outline by at most this many pixels (`rco run --lod-px`; default: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lod_px: Option<f32>,
    /// Which renderer draws the cameras: `mujoco` (the default) or `own` (`rco run
    /// --renderer`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub renderer: Option<Renderer>,
}

/// A suite file read and checked, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// The file's contents.
    pub file: SuiteFile,
    /// The file's path, or `builtin:<name>`.
    pub origin: String,
    /// The directory relative paths are read from (none for a built-in suite).
    pub base_dir: Option<PathBuf>,
}

impl Suite {
    /// A built-in suite by name, or a suite `.toml` file.
    ///
    /// # Errors
    /// [`SuiteError`]: unknown, unreadable, not the suite's shape, or a value out of range.
    pub fn load(name_or_path: &str) -> Result<Self, SuiteError> {
        if let Some((name, text)) = BUILTIN_SUITES.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, &format!("builtin:{name}"), None);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(path).map_err(|source| SuiteError::Read {
                path: path.to_owned(),
                source,
            })?;
            let base = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
                _ => PathBuf::from("."),
            };
            return Self::parse(&text, name_or_path, Some(base));
        }
        let known: Vec<&str> = BUILTIN_SUITES.iter().map(|(n, _)| *n).collect();
        Err(SuiteError::Unknown {
            name: name_or_path.to_owned(),
            known: known.join(", "),
        })
    }

    /// A suite from its text.
    ///
    /// # Errors
    /// [`SuiteError::Parse`] (the message names the key and line) or [`SuiteError::Invalid`].
    pub fn parse(text: &str, origin: &str, base_dir: Option<PathBuf>) -> Result<Self, SuiteError> {
        let file: SuiteFile = toml::from_str(text).map_err(|e| SuiteError::Parse {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let suite = Self {
            file,
            origin: origin.to_owned(),
            base_dir,
        };
        suite.check()?;
        Ok(suite)
    }

    /// Whether this is a built-in suite (its name then stands for it on a command line).
    pub fn is_builtin(&self) -> bool {
        self.origin.starts_with("builtin:")
    }

    /// A path of the suite file resolved against its directory.
    pub fn resolve(&self, path: &Path) -> PathBuf {
        match &self.base_dir {
            Some(dir) if path.is_relative() => dir.join(path),
            _ => path.to_owned(),
        }
    }

    fn invalid(&self, field: impl Into<String>, message: impl Into<String>) -> SuiteError {
        SuiteError::Invalid {
            origin: self.origin.clone(),
            field: field.into(),
            message: message.into(),
        }
    }

    fn check_name(&self, field: &str, name: &str) -> Result<(), SuiteError> {
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if ok {
            Ok(())
        } else {
            Err(self.invalid(
                field,
                format!("{name:?}: a name is letters, digits, '_' and '-'"),
            ))
        }
    }

    fn check_unique<T: Ord + std::fmt::Debug>(
        &self,
        field: &str,
        items: impl IntoIterator<Item = T>,
    ) -> Result<(), SuiteError> {
        let mut seen = BTreeSet::new();
        let mut any = false;
        for item in items {
            any = true;
            let text = format!("{item:?}");
            if !seen.insert(item) {
                return Err(self.invalid(field, format!("{text} appears twice")));
            }
        }
        if any {
            Ok(())
        } else {
            Err(self.invalid(field, "must not be empty"))
        }
    }

    fn check(&self) -> Result<(), SuiteError> {
        let f = &self.file;
        self.check_name("name", &f.name)?;
        self.check_unique("route_sets", f.route_sets.iter().map(|s| s.name.as_str()))?;
        for set in &f.route_sets {
            let field = format!("route_sets.{}", set.name);
            self.check_name(&field, &set.name)?;
            let routes: Vec<String> = set
                .benchmark
                .map(Benchmark::routes)
                .unwrap_or_default()
                .into_iter()
                .chain(set.routes.iter().cloned())
                .collect();
            self.check_unique(&format!("{field}.routes"), routes)?;
        }
        self.check_unique("agents", f.agents.iter().map(|a| format!("{a:?}")))?;
        self.check_unique("seeds", f.seeds.iter().copied())?;
        self.check_unique("configurations", f.configurations.iter().map(|c| &c.name))?;
        for c in &f.configurations {
            self.check_configuration(c)?;
        }
        if f.configurations.iter().any(|c| c.deficit) {
            let d = &f.deficits;
            self.check_unique("deficits.classes", d.classes.iter().map(|c| c.label()))?;
            if d.classes.contains(&DeficitClass::None) {
                return Err(self.invalid(
                    "deficits.classes",
                    "\"none\" is not a deficit: a configuration with deficit = false runs without",
                ));
            }
            self.check_unique(
                "deficits.patterns",
                d.patterns.iter().map(|p| format!("{p:?}")),
            )?;
            self.check_unique("deficits.fills", d.fills.iter().map(|p| format!("{p:?}")))?;
        }
        self.check_run(&f.run)
    }

    fn check_configuration(&self, c: &Configuration) -> Result<(), SuiteError> {
        let field = format!("configurations.{}", c.name);
        self.check_name(&field, &c.name)?;
        if !c.rco {
            let set = [
                ("reasoner", c.reasoner.is_some()),
                ("rco_config", c.rco_config.is_some()),
                ("ablate", !c.ablate.is_empty()),
                ("step_limit", c.step_limit.is_some()),
            ];
            if let Some((key, _)) = set.iter().find(|(_, on)| *on) {
                return Err(self.invalid(
                    format!("{field}.{key}"),
                    "an LLM-RCO setting on a configuration with rco = false",
                ));
            }
        }
        if c.step_limit == Some(0) {
            return Err(self.invalid(format!("{field}.step_limit"), "must be at least 1"));
        }
        let mut ablate = c.ablate.clone();
        ablate.sort();
        ablate.dedup();
        if ablate.len() != c.ablate.len() {
            return Err(self.invalid(format!("{field}.ablate"), "a module appears twice"));
        }
        Ok(())
    }

    fn check_run(&self, r: &RunSettings) -> Result<(), SuiteError> {
        let positive = |v: Option<f64>| v.is_none_or(|v| v.is_finite() && v > 0.0);
        if !positive(r.wall_limit_s) {
            return Err(self.invalid("run.wall_limit_s", "must be a positive number of seconds"));
        }
        if !positive(r.max_game_s) {
            return Err(self.invalid("run.max_game_s", "must be a positive number of seconds"));
        }
        if !(0.0..=1.0).contains(&r.miss_probability) {
            return Err(self.invalid("run.miss_probability", "must be in 0..=1"));
        }
        if let Some(px) = r.lod_px {
            LodBudget::new(px).map_err(|m| self.invalid("run.lod_px", m))?;
        }
        Ok(())
    }
}

/// The JSON schema of a suite file (`rco suite schema`).
pub fn schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(SuiteFile)).unwrap_or(serde_json::Value::Null)
}

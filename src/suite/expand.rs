//! A suite expanded into episodes: seeds × route sets × agents × configurations (each
//! configuration with `deficit = true` × classes × patterns × fills) × routes, in that order.
//! Each episode has a readable id (`set/route/agent/configuration/deficit/seedN`) and a hash
//! of its full configuration and the rco version (the route file's and the `--rco-config`
//! file's contents, not their paths, so the same suite hashes alike wherever it is run); the
//! hash names its result file. Each episode becomes the [`RunConfig`] `rco run` would make
//! from the same flags.

use serde::{Deserialize, Serialize};
use sha2::Digest as _;

use std::path::PathBuf;

use super::file::{Clock, Configuration, Module, RunSettings, Suite};
use super::{RCO_VERSION, SuiteError};
use crate::agent::AgentChoice;
use crate::agent::AgentKind;
use crate::agent::python::PythonAgentSpec;
use crate::closed_loop::{RcoSetup, ReasonerKind, RunConfig};
use crate::deficit::{DeficitClass, DeficitConfig};
use crate::perception::PerceptionNoise;
use crate::render::{LodBudget, RenderConfig};

/// LLM-RCO as one episode runs it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RcoChoice {
    /// The reasoner.
    pub reasoner: ReasonerKind,
    /// Modules switched off.
    pub ablate: Vec<Module>,
    /// The step limit (the settings' own when none).
    pub step_limit: Option<usize>,
    /// The `--rco-config` file, resolved (not hashed: its contents are).
    #[serde(skip)]
    pub rco_config: Option<std::path::PathBuf>,
    /// SHA-256 of the `--rco-config` file's contents.
    pub rco_config_sha256: Option<String>,
}

/// One episode of a suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Position in the suite's list.
    pub index: usize,
    /// `set/route/agent/configuration/deficit/seedN`.
    pub id: String,
    /// 16 hex digits of the SHA-256 of the episode's configuration and the rco version.
    pub hash: String,
    /// The route set.
    pub route_set: String,
    /// The route's id.
    pub route: String,
    /// What `rco run --route` is given: a built-in id or the route file's path.
    pub route_source: String,
    /// SHA-256 of the route file's text.
    pub route_sha256: String,
    /// The route's length (m), for the expected cost; none if the route does not load.
    pub route_length_m: Option<f64>,
    /// The agent.
    pub agent: AgentChoice,
    /// A Python agent's file, resolved, with the SHA-256 of its text (in the hash, so that a
    /// changed agent runs again); none for a built-in agent.
    pub agent_script: Option<(PathBuf, String)>,
    /// The configuration's name.
    pub configuration: String,
    /// The deficit (class `none` without one).
    pub deficit: DeficitConfig,
    /// LLM-RCO; none when off.
    pub rco: Option<RcoChoice>,
    /// The seed.
    pub seed: u64,
    /// The shared settings.
    pub settings: RunSettings,
}

impl Episode {
    /// The deficit's label in ids and tables: `none`, or `class` (with `-pattern-fill` when
    /// not the paper's consistent black).
    pub fn deficit_label(&self) -> String {
        deficit_label(&self.deficit)
    }

    /// The settings `rco run` would make from the same flags.
    ///
    /// # Errors
    /// [`SuiteError::Invalid`] when the `--rco-config` file does not read or the LLM-RCO
    /// settings do not validate.
    pub fn run_config(&self) -> Result<RunConfig, SuiteError> {
        let s = &self.settings;
        let wall_limit_s = match s.clock {
            Clock::System => Some(s.wall_limit_s.unwrap_or(1800.0)),
            Clock::Game => s.wall_limit_s,
        };
        let rco = match &self.rco {
            Some(choice) => Some(rco_setup(choice).map_err(|message| SuiteError::Invalid {
                origin: self.id.clone(),
                field: format!("configurations.{}", self.configuration),
                message,
            })?),
            None => None,
        };
        let (agent, python_agent) = match (&self.agent, &self.agent_script) {
            (AgentChoice::Builtin(kind), _) => (*kind, None),
            (AgentChoice::Python { class, .. }, Some((script, _))) => {
                let mut spec = PythonAgentSpec::new(script.clone(), class.clone());
                if let Some(py) = &s.agent_python {
                    spec.python.clone_from(py);
                }
                (AgentKind::Aggressive, Some(spec))
            }
            (AgentChoice::Python { .. }, None) => {
                return Err(SuiteError::Invalid {
                    origin: self.id.clone(),
                    field: "agents".into(),
                    message: "a Python agent without its file".into(),
                });
            }
        };
        let lod = s
            .lod_px
            .map(LodBudget::new)
            .transpose()
            .map_err(|message| SuiteError::Invalid {
                origin: self.id.clone(),
                field: "run.lod_px".into(),
                message,
            })?;
        Ok(RunConfig {
            route: self.route_source.clone(),
            agent,
            python_agent,
            deficit: self.deficit,
            seed: self.seed,
            density: s.density,
            noise: PerceptionNoise {
                miss_probability: s.miss_probability,
                box_jitter_px: s.box_jitter_px,
                seed: self.seed,
            },
            wall_limit_s,
            max_game_s: s.max_game_s,
            rco,
            route_timeout: s.route_timeout,
            render: RenderConfig {
                lod,
                renderer: s.renderer.unwrap_or_default(),
                ..RenderConfig::default()
            },
            ..Default::default()
        })
    }
}

fn rco_setup(choice: &RcoChoice) -> Result<RcoSetup, String> {
    let mut setup = match &choice.rco_config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("reading {}: {e}", path.display()))?;
            RcoSetup::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => RcoSetup::default(),
    };
    setup.reasoner = choice.reasoner;
    let ablate: Vec<&str> = choice.ablate.iter().map(|m| m.key()).collect();
    setup.config.modules = setup.config.modules.without(&ablate.join(","))?;
    if let Some(n) = choice.step_limit {
        setup.config.step_limit = n;
    }
    setup.validate()?;
    Ok(setup)
}

/// The deficit's label: `none`, `class`, or `class-pattern-fill` off the paper's default.
pub(crate) fn deficit_label(d: &DeficitConfig) -> String {
    if d.class == DeficitClass::None {
        return "none".into();
    }
    let default = DeficitConfig::default();
    if d.pattern == default.pattern && d.fill == default.fill {
        d.class.label().to_owned()
    } else {
        let word = |v: serde_json::Value| v.as_str().unwrap_or("?").to_owned();
        format!(
            "{}-{}-{}",
            d.class.label(),
            word(serde_json::json!(d.pattern)),
            word(serde_json::json!(d.fill))
        )
    }
}

fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A route as the suite names it: its source for `rco run`, id, text hash and length.
struct RouteInfo {
    source: String,
    id: String,
    sha256: String,
    length_m: Option<f64>,
}

fn route_info(suite: &Suite, route: &str) -> Result<RouteInfo, SuiteError> {
    let source = if route.ends_with(".toml") {
        suite
            .resolve(std::path::Path::new(route))
            .display()
            .to_string()
    } else {
        route.to_owned()
    };
    let err = |message: String| SuiteError::Route {
        origin: suite.origin.clone(),
        route: route.to_owned(),
        message,
    };
    let (_, text) = crate::route::Route::source(&source).map_err(|e| err(e.to_string()))?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
    let id = match table.get("id") {
        Some(toml::Value::String(id)) => id.clone(),
        _ => return Err(err("the route file has no string `id`".into())),
    };
    let length_m = crate::route::Route::load(&source)
        .ok()
        .map(|(r, _)| r.plan.length_m());
    Ok(RouteInfo {
        source,
        id,
        sha256: sha256_hex(text.as_bytes()),
        length_m,
    })
}

fn rco_choice(suite: &Suite, c: &Configuration) -> Result<Option<RcoChoice>, SuiteError> {
    if !c.rco {
        return Ok(None);
    }
    let (rco_config, rco_config_sha256) = match &c.rco_config {
        Some(p) => {
            let path = suite.resolve(p);
            let text = std::fs::read(&path).map_err(|source| SuiteError::Read {
                path: path.clone(),
                source,
            })?;
            (Some(path), Some(sha256_hex(&text)))
        }
        None => (None, None),
    };
    Ok(Some(RcoChoice {
        reasoner: c.reasoner.unwrap_or_default(),
        ablate: c.ablate.clone(),
        step_limit: c.step_limit,
        rco_config,
        rco_config_sha256,
    }))
}

/// The suite's episodes, in their order, with ids and hashes.
///
/// # Errors
/// [`SuiteError::Route`] when a route cannot be read; [`SuiteError::Read`] for a missing
/// `rco_config` file; [`SuiteError::Invalid`] when two episodes would share an id.
pub fn expand(suite: &Suite) -> Result<Vec<Episode>, SuiteError> {
    let f = &suite.file;
    let mut sets = Vec::new();
    for set in &f.route_sets {
        let mut routes = Vec::new();
        let names = set.benchmark.map(|b| b.routes()).unwrap_or_default();
        for r in names.iter().chain(&set.routes) {
            routes.push(route_info(suite, r)?);
        }
        sets.push((set.name.clone(), routes));
    }
    let mut configs = Vec::new();
    for c in &f.configurations {
        let deficits: Vec<DeficitConfig> = if c.deficit {
            let d = &f.deficits;
            let mut out = Vec::new();
            for &class in &d.classes {
                for &pattern in &d.patterns {
                    for &fill in &d.fills {
                        out.push(DeficitConfig {
                            class,
                            pattern,
                            fill,
                            margin_px: d.margin_px,
                            seed: 0,
                        });
                    }
                }
            }
            out
        } else {
            vec![DeficitConfig::default()]
        };
        configs.push((c.name.clone(), rco_choice(suite, c)?, deficits));
    }
    let mut episodes = Vec::new();
    let mut ids = std::collections::BTreeSet::new();
    for &seed in &f.seeds {
        for (set, routes) in &sets {
            for agent in &f.agents {
                let agent_script = agent_script(suite, agent)?;
                for (name, rco, deficits) in &configs {
                    for deficit in deficits {
                        for route in routes {
                            let mut e = Episode {
                                index: episodes.len(),
                                id: String::new(),
                                hash: String::new(),
                                route_set: set.clone(),
                                route: route.id.clone(),
                                route_source: route.source.clone(),
                                route_sha256: route.sha256.clone(),
                                route_length_m: route.length_m,
                                agent: agent.clone(),
                                agent_script: agent_script.clone(),
                                configuration: name.clone(),
                                deficit: DeficitConfig { seed, ..*deficit },
                                rco: rco.clone(),
                                seed,
                                settings: f.run.clone(),
                            };
                            e.id = format!(
                                "{set}/{}/{}/{name}/{}/seed{seed}",
                                route.id,
                                agent_key(agent),
                                e.deficit_label()
                            );
                            e.hash = hash(&f.name, &e);
                            if !ids.insert(e.id.clone()) {
                                return Err(SuiteError::Invalid {
                                    origin: suite.origin.clone(),
                                    field: "route_sets".into(),
                                    message: format!("two episodes would be {}", e.id),
                                });
                            }
                            episodes.push(e);
                        }
                    }
                }
            }
        }
    }
    Ok(episodes)
}

/// The agent's name in ids and tables: a built-in agent's name, `python-STEM-Class` for a
/// Python agent (no `/` or `:`, so the id stays a path).
pub(crate) fn agent_key(agent: &AgentChoice) -> String {
    match agent {
        AgentChoice::Builtin(k) => k.key().to_owned(),
        AgentChoice::Python { script, class } => {
            let stem = script
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            let clean = |t: &str| -> String {
                t.chars()
                    .map(|c| {
                        if c.is_alphanumeric() || c == '_' {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect()
            };
            if class.is_empty() {
                format!("python-{}", clean(&stem))
            } else {
                format!("python-{}-{}", clean(&stem), clean(class))
            }
        }
    }
}

/// A Python agent's file resolved beside the suite file, with its text's hash.
fn agent_script(
    suite: &Suite,
    agent: &AgentChoice,
) -> Result<Option<(PathBuf, String)>, SuiteError> {
    let AgentChoice::Python { script, .. } = agent else {
        return Ok(None);
    };
    let path = suite.resolve(script);
    let text = std::fs::read(&path).map_err(|e| SuiteError::Invalid {
        origin: suite.origin.clone(),
        field: "agents".into(),
        message: format!("the Python agent {}: {e}", path.display()),
    })?;
    Ok(Some((path, sha256_hex(&text))))
}

/// The hash of everything that decides an episode's result, and the rco version.
fn hash(suite: &str, e: &Episode) -> String {
    let mut input = serde_json::json!({
        "rco_version": RCO_VERSION,
        "suite": suite,
        "route_set": e.route_set,
        "route": e.route,
        "route_sha256": e.route_sha256,
        "agent": e.agent,
        "configuration": e.configuration,
        "deficit": e.deficit,
        "rco": e.rco,
        "seed": e.seed,
        "settings": e.settings,
    });
    // A Python agent's code decides its results; built-in agents' hashes stay as they were.
    if let Some((_, sha)) = &e.agent_script {
        input["agent_sha256"] = serde_json::json!(sha);
    }
    sha256_hex(input.to_string().as_bytes())[..16].to_owned()
}

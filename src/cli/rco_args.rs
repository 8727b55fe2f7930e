//! LLM-RCO's flags (`--rco`, `--reasoner`, `--rco-*`, `--llm-*`, `--map-priors`), shared by
//! `rco run`, `rco gym-serve`, `rco bench-loop` and the Python extension.

use std::path::PathBuf;

use anyhow::Context as _;

use crate::closed_loop::{RcoSetup, ReasonerKind};

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

/// LLM-RCO flags of `rco run` and `rco bench-loop`.
#[derive(clap::Args, Debug, Clone)]
pub struct RcoArgs {
    /// LLM-RCO: take over from the base agent while a deficit is seen in the frames.
    #[arg(long = "rco", value_enum, default_value = "on")]
    pub rco: Switch,
    /// The reasoner answering LLM-RCO's hazard, planning and constraint calls.
    #[arg(long, value_enum)]
    pub reasoner: Option<ReasonerKind>,
    /// Modules to switch off (the paper's ablation): any of hi, st, av, sc, comma separated.
    #[arg(long, default_value = "")]
    pub rco_ablate: String,
    /// Most condition-action pairs in one plan.
    #[arg(long)]
    pub rco_step_limit: Option<usize>,
    /// LLM-RCO settings file (TOML, the fields of `RcoConfig`); flags given win.
    #[arg(long)]
    pub rco_config: Option<PathBuf>,
    /// LLM server family (with `--reasoner llm`): openai, gemini, ollama, vllm.
    #[arg(long, value_enum)]
    pub llm_preset: Option<crate::llm::Preset>,
    /// LLM base URL (default: the preset's).
    #[arg(long)]
    pub llm_base_url: Option<String>,
    /// LLM model (default: the preset's; a vLLM LoRA adapter by its name).
    #[arg(long)]
    pub llm_model: Option<String>,
    /// Environment variable holding the API key (default: the preset's, e.g. OPENAI_API_KEY).
    #[arg(long)]
    pub llm_api_key_env: Option<String>,
    /// Structured-output mode (default: the preset's).
    #[arg(long, value_enum)]
    pub llm_schema_mode: Option<crate::llm::SchemaMode>,
    /// Per-request timeout (s).
    #[arg(long)]
    pub llm_timeout_s: Option<f64>,
    /// Record LLM replies in this directory (and answer from it when already there).
    #[arg(long)]
    pub llm_cache: Option<PathBuf>,
    /// Replay offline from `--llm-cache`: no network; a missing reply is a fault.
    #[arg(long)]
    pub llm_replay: bool,
    /// What the map tells the base agents and LLM-RCO about junctions: `none` (the paper's
    /// setting: a signal or stop sign must be seen) or `junction_control` (the map's control on
    /// the route's approach; a labelled variant).
    #[arg(long, value_enum, default_value = "none")]
    pub map_priors: crate::agent::MapPriors,
}

impl RcoArgs {
    /// LLM-RCO's setup from the settings file and the flags, checked by the one validation
    /// both go through; none with `--rco off` (the file and the flags are still checked: a
    /// broken file is an error, not silently ignored).
    pub fn setup(&self) -> anyhow::Result<Option<RcoSetup>> {
        let mut s = match &self.rco_config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                RcoSetup::from_toml(&text).with_context(|| format!("parsing {}", path.display()))?
            }
            None => RcoSetup::default(),
        };
        if let Some(r) = self.reasoner {
            s.reasoner = r;
        }
        let c = &mut s.config;
        c.modules = c
            .modules
            .without(&self.rco_ablate)
            .map_err(anyhow::Error::msg)?;
        if let Some(n) = self.rco_step_limit {
            c.step_limit = n;
        }
        self.apply_llm_flags(&mut s.llm);
        s.validate().map_err(|e| {
            anyhow::anyhow!("LLM-RCO settings (--rco-config and the --rco-*/--llm-* flags): {e}")
        })?;
        if self.rco == Switch::Off {
            return Ok(None);
        }
        Ok(Some(s))
    }

    /// The `--llm-*` flags apply to the shared endpoint and to every per-module one.
    fn apply_llm_flags(&self, llm: &mut crate::llm::LlmConfig) {
        let mut endpoints = vec![&mut llm.endpoint];
        endpoints.extend(llm.hazard_inference.as_mut());
        endpoints.extend(llm.motion_planning.as_mut());
        endpoints.extend(llm.safety_constraints.as_mut());
        for e in endpoints {
            if let Some(p) = self.llm_preset {
                e.preset = p;
            }
            if let Some(u) = &self.llm_base_url {
                e.base_url = Some(u.clone());
            }
            if let Some(m) = &self.llm_model {
                e.model = Some(m.clone());
            }
            if let Some(v) = &self.llm_api_key_env {
                e.api_key_env = Some(v.clone());
            }
            if let Some(m) = self.llm_schema_mode {
                e.schema_mode = Some(m);
            }
            if let Some(t) = self.llm_timeout_s {
                e.timeout_s = t;
            }
        }
        if let Some(dir) = &self.llm_cache {
            llm.cache_dir = Some(dir.clone());
        }
        if self.llm_replay {
            llm.replay = true;
        }
    }
}

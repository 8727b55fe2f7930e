//! Which agent drives: a built-in agent by name or a user's Python agent by file and class,
//! parsed from the one spelling the command line (`--agent`) and suite files (`agents`) share.

use std::path::PathBuf;
use std::str::FromStr;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::AgentKind;

/// Which agent drives, as `--agent` and a suite's `agents` name it: a built-in one, or a
/// Python agent written for the leaderboard's API (`python:FILE[:Class]`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum AgentChoice {
    /// `aggressive`, `cautious`, `expert`.
    Builtin(AgentKind),
    /// `python:FILE[:Class]`.
    Python {
        /// The agent's file as the suite names it.
        script: PathBuf,
        /// The class (empty: the module's `get_entry_point()`).
        class: String,
    },
}

impl TryFrom<String> for AgentChoice {
    type Error = String;

    fn try_from(s: String) -> Result<Self, String> {
        if let Some((script, class)) = super::python::split_python_arg(&s) {
            return Ok(Self::Python { script, class });
        }
        <AgentKind as clap::ValueEnum>::from_str(&s, false)
            .map(Self::Builtin)
            .map_err(|_| format!("{s:?} is not an agent: aggressive, cautious, expert or python:FILE.py:ClassName"))
    }
}

impl From<AgentChoice> for String {
    fn from(a: AgentChoice) -> Self {
        match a {
            AgentChoice::Builtin(k) => k.key().to_owned(),
            AgentChoice::Python { script, class } if class.is_empty() => {
                format!("python:{}", script.display())
            }
            AgentChoice::Python { script, class } => format!("python:{}:{class}", script.display()),
        }
    }
}

impl JsonSchema for AgentChoice {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "AgentChoice".into()
    }

    fn json_schema(_generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "string",
            "description": "`aggressive`, `cautious`, `expert`, or `python:FILE[:Class]` (a Python agent written for the CARLA leaderboard's agent API; FILE relative to the suite file)",
            "pattern": "^(aggressive|cautious|expert|python:.+)$"
        })
    }
}

impl FromStr for AgentChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::try_from(s.to_owned())
    }
}

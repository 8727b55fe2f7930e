//! A driving agent written in Python for the CARLA leaderboard's agent API
//! (`rco run --agent python:PATH/agent.py:ClassName`): rco starts the user's Python with its
//! host script (`python/rco_host/host.py`, carried inside the binary), which loads the class,
//! calls `setup`, `sensors`, `set_global_plan`, then `run_step(input_data, timestamp)` each
//! control tick, and `destroy` at the end. Messages are JSON lines over the child's stdin and
//! stdout, camera images raw bytes after them; a reader thread bounds every wait
//! (`--agent-timeout-s`). An exception in the agent, a reply that is not the protocol, a
//! child that exits or hangs: each ends the episode with the leaderboard's
//! `Failed - Agent crashed` and the reason (the traceback) in the result, never a panic.

pub mod frames;
pub mod plan;
pub mod sensors;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::Duration;

use serde_json::{Value, json};

use super::{Agent, Observation};
use crate::vehicle::Action;
use plan::PlanPoint;
use sensors::{RigCamera, Sensor};

/// The host script and the shims it puts on `sys.path` (a minimal `leaderboard`, `carla`
/// and `agents.navigation.local_planner`, used only where the real ones are not installed).
const HOST_FILES: &[(&str, &str)] = &[
    (
        "rco_host/host.py",
        include_str!("../../../python/rco_host/host.py"),
    ),
    (
        "shims/carla_types.py",
        include_str!("../../../python/rco/carla_types.py"),
    ),
    (
        "shims/carla/__init__.py",
        include_str!("../../../python/shims/carla/__init__.py"),
    ),
    (
        "shims/leaderboard/__init__.py",
        include_str!("../../../python/shims/leaderboard/__init__.py"),
    ),
    (
        "shims/leaderboard/autonomous_agent.py",
        include_str!("../../../python/shims/leaderboard/autonomous_agent.py"),
    ),
    (
        "shims/agents/__init__.py",
        include_str!("../../../python/shims/agents/__init__.py"),
    ),
    (
        "shims/agents/navigation/__init__.py",
        include_str!("../../../python/shims/agents/navigation/__init__.py"),
    ),
    (
        "shims/agents/navigation/local_planner.py",
        include_str!("../../../python/shims/agents/navigation/local_planner.py"),
    ),
];

/// The default wait for one reply of the agent (s): a first `run_step` may load a model.
pub const DEFAULT_TIMEOUT_S: f64 = 300.0;

/// Which Python agent, from `python:PATH[:Class]` and the flags beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct PythonAgentSpec {
    /// The agent's file.
    pub script: PathBuf,
    /// The class; empty to ask the module's `get_entry_point()`, as the leaderboard does.
    pub class: String,
    /// Handed to `setup(path_to_conf_file)` (empty when none).
    pub config: Option<PathBuf>,
    /// The interpreter (`--agent-python`; else `RCO_AGENT_PYTHON`; else `python3`).
    pub python: PathBuf,
    /// Longest wait for one reply (s).
    pub timeout_s: f64,
}

impl PythonAgentSpec {
    /// The agent in `script`, class `class` (empty: the module's `get_entry_point()`), with
    /// the default interpreter (`RCO_AGENT_PYTHON`, else `python3`), no config and the
    /// default timeout.
    pub fn new(script: PathBuf, class: String) -> Self {
        Self {
            script,
            class,
            config: None,
            python: std::env::var_os("RCO_AGENT_PYTHON")
                .map_or_else(|| PathBuf::from("python3"), PathBuf::from),
            timeout_s: DEFAULT_TIMEOUT_S,
        }
    }

    /// Parses `python:PATH[:Class]`; none when `arg` does not start with `python:`.
    pub fn parse(arg: &str) -> Option<Self> {
        split_python_arg(arg).map(|(script, class)| Self::new(script, class))
    }

    /// The label results carry: `python:FILE:Class` (`python:FILE` when the module's
    /// `get_entry_point()` names the class).
    pub fn label(&self) -> String {
        let file = self.script.file_name().map_or_else(
            || self.script.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        if self.class.is_empty() {
            format!("python:{file}")
        } else {
            format!("python:{file}:{}", self.class)
        }
    }
}

/// `python:PATH[:Class]` as (PATH, Class); the class is empty when left out, and a colon
/// inside the path (`C:/…`) stays in the path. None without the `python:` prefix.
pub fn split_python_arg(arg: &str) -> Option<(PathBuf, String)> {
    let rest = arg.strip_prefix("python:")?;
    let (script, class) = match rest.rsplit_once(':') {
        Some((path, class))
            if !class.is_empty() && class.chars().all(|c| c.is_alphanumeric() || c == '_') =>
        {
            (path, class)
        }
        _ => (rest, ""),
    };
    Some((PathBuf::from(script), class.to_owned()))
}

/// Why the Python agent could not start.
#[derive(Debug, thiserror::Error)]
pub enum PythonAgentError {
    /// The agent file is missing.
    #[error("the Python agent {0} does not exist")]
    NoScript(PathBuf),
    /// The host files could not be written.
    #[error("writing the agent host's files: {0}")]
    HostFiles(#[source] std::io::Error),
    /// The interpreter did not start.
    #[error("starting {python} for the Python agent (set --agent-python or RCO_AGENT_PYTHON)")]
    Spawn {
        /// The interpreter.
        python: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The agent failed while being set up (import, `__init__`, `setup`, `sensors`).
    #[error("the Python agent failed during set-up:\n{0}")]
    Setup(String),
    /// The agent asked for sensors rco cannot give.
    #[error("the Python agent's sensors(): {0}")]
    Sensors(#[from] sensors::SensorError),
}

/// A leaderboard agent in a Python child process.
pub struct PythonAgent {
    spec: PythonAgentSpec,
    child: Child,
    stdin: Option<ChildStdin>,
    replies: Receiver<Result<Value, String>>,
    sensors: Vec<Sensor>,
    notes: Vec<String>,
    plan: Vec<PlanPoint>,
    plan_sent: bool,
    failure: Option<String>,
    reason: String,
    steps: u64,
    files: tempfile::TempDir,
}

impl std::fmt::Debug for PythonAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PythonAgent")
            .field("spec", &self.spec)
            .field("sensors", &self.sensors)
            .finish_non_exhaustive()
    }
}

impl PythonAgent {
    /// Starts the agent: the child, `setup`, `sensors()` resolved against `rig`. The plan
    /// ([`Agent::set_global_plan`]) is handed over before the first `run_step`.
    ///
    /// # Errors
    /// [`PythonAgentError`] when the child does not start or the agent fails its set-up.
    pub fn start(spec: &PythonAgentSpec, rig: &[RigCamera]) -> Result<Self, PythonAgentError> {
        if !spec.script.is_file() {
            return Err(PythonAgentError::NoScript(spec.script.clone()));
        }
        let files = write_host_files().map_err(PythonAgentError::HostFiles)?;
        let mut child = Command::new(&spec.python)
            .arg("-u")
            .arg(files.path().join("rco_host/host.py"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .spawn()
            .map_err(|source| PythonAgentError::Spawn {
                python: spec.python.clone(),
                source,
            })?;
        let stdin = child.stdin.take();
        let stdout = child.stdout.take();
        let (tx, replies) = channel();
        if let Some(out) = stdout {
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines() {
                    let msg = match line {
                        Ok(l) => serde_json::from_str::<Value>(&l).map_err(|e| {
                            format!("the agent host sent a line that is not JSON ({e}): {l:.200}")
                        }),
                        Err(e) => Err(format!("reading the agent host: {e}")),
                    };
                    if tx.send(msg).is_err() {
                        return;
                    }
                }
            });
        }
        let mut agent = Self {
            spec: spec.clone(),
            child,
            stdin,
            replies,
            sensors: Vec::new(),
            notes: Vec::new(),
            plan: Vec::new(),
            plan_sent: false,
            failure: None,
            reason: String::new(),
            steps: 0,
            files,
        };
        let script = std::path::absolute(&spec.script).unwrap_or_else(|_| spec.script.clone());
        let config = spec
            .config
            .as_ref()
            .map(|c| std::path::absolute(c).unwrap_or_else(|_| c.clone()));
        let reply = agent
            .call(
                &json!({
                    "op": "setup",
                    "path": script,
                    "class": spec.class,
                    "config": config,
                    "shims": agent.files.path().join("shims"),
                }),
                &[],
            )
            .map_err(PythonAgentError::Setup)?;
        let specs = reply
            .get("sensors")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let (sensors, notes) = sensors::resolve(&specs, rig)?;
        for n in &notes {
            log::info!("python agent: {n}");
        }
        agent.sensors = sensors;
        agent.notes = notes;
        Ok(agent)
    }

    /// What rco serves differently from what the agent asked for.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Sends one message and waits for its reply; the agent's traceback or the protocol's
    /// failure as the error.
    fn call(&mut self, msg: &Value, blobs: &[Vec<u8>]) -> Result<Value, String> {
        let mut msg = msg.clone();
        msg["blobs"] = json!(blobs.iter().map(Vec::len).collect::<Vec<_>>());
        let Some(stdin) = self.stdin.as_mut() else {
            return Err("the agent host's input is closed".into());
        };
        let write = (|| -> std::io::Result<()> {
            let mut line = serde_json::to_vec(&msg)?;
            line.push(b'\n');
            stdin.write_all(&line)?;
            for b in blobs {
                stdin.write_all(b)?;
            }
            stdin.flush()
        })();
        if let Err(e) = write {
            return Err(self.died(&format!("writing to the agent host: {e}")));
        }
        match self
            .replies
            .recv_timeout(Duration::from_secs_f64(self.spec.timeout_s.max(0.001)))
        {
            Ok(Ok(reply)) if reply.get("ok").and_then(Value::as_bool) == Some(true) => Ok(reply),
            Ok(Ok(reply)) => Err(reply
                .get("error")
                .and_then(Value::as_str)
                .map_or_else(|| format!("the agent host answered {reply}"), str::to_owned)),
            Ok(Err(e)) => Err(e),
            Err(RecvTimeoutError::Timeout) => {
                let _ = self.child.kill();
                Err(format!(
                    "the Python agent did not answer {} within {} s (--agent-timeout-s); it was stopped",
                    msg["op"], self.spec.timeout_s
                ))
            }
            Err(RecvTimeoutError::Disconnected) => {
                Err(self.died("the agent host closed its output"))
            }
        }
    }

    fn died(&mut self, what: &str) -> String {
        let status = self
            .child
            .wait_timeout_or_kill()
            .map_or_else(|| "still running; stopped".to_owned(), |s| s.to_string());
        format!("{what}; the Python process {status}")
    }

    fn send_plan(&mut self) -> Result<(), String> {
        let mut msg = plan::plan_json(&self.plan);
        msg["op"] = json!("set_global_plan");
        self.call(&msg, &[]).map(|_| ())
    }

    fn step(&mut self, obs: &Observation<'_>) -> Result<Action, String> {
        if !self.plan_sent {
            self.send_plan()?;
            self.plan_sent = true;
        }
        let (list, blobs) = sensors::input_data(&self.sensors, obs.views, &obs.ego);
        let reply = self.call(
            &json!({"op": "run_step", "timestamp": obs.time_s, "frame": self.steps, "sensors": list}),
            &blobs,
        )?;
        self.steps += 1;
        let c = reply.get("control").cloned().unwrap_or(Value::Null);
        let get = |k: &str| c.get(k).and_then(Value::as_f64).unwrap_or(0.0);
        let (throttle, brake, steer) = (get("throttle"), get("brake"), get("steer"));
        if ![throttle, brake, steer].iter().all(|v| v.is_finite()) {
            return Err(format!(
                "run_step returned a control that is not finite: {c}"
            ));
        }
        let hand_brake = c
            .get("hand_brake")
            .and_then(Value::as_bool)
            .unwrap_or(false);
        self.reason =
            format!("python agent: throttle {throttle:.2} brake {brake:.2} steer {steer:.2}");
        Ok(Action {
            throttle: throttle.clamp(0.0, 1.0),
            brake: if hand_brake {
                1.0
            } else {
                brake.clamp(0.0, 1.0)
            },
            steer: steer.clamp(-1.0, 1.0),
        })
    }
}

impl Agent for PythonAgent {
    fn name(&self) -> &'static str {
        "python"
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        if self.failure.is_some() {
            return Action::FULL_BRAKE;
        }
        match self.step(obs) {
            Ok(a) => a,
            Err(e) => {
                self.reason = "python agent failed".into();
                self.failure = Some(e);
                Action::FULL_BRAKE
            }
        }
    }

    fn last_reason(&self) -> &str {
        &self.reason
    }

    fn set_global_plan(&mut self, plan: &[PlanPoint]) {
        self.plan = plan.to_vec();
    }

    fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}

impl Drop for PythonAgent {
    fn drop(&mut self) {
        if self.failure.is_none() && self.stdin.is_some() {
            let timeout = self.spec.timeout_s;
            self.spec.timeout_s = timeout.min(10.0);
            if let Err(e) = self.call(&json!({"op": "destroy"}), &[]) {
                log::warn!("python agent: destroy() failed: {e}");
            }
        }
        self.stdin = None;
        let _ = self.child.wait_timeout_or_kill();
    }
}

/// Waits a little for a child to exit, then kills it.
trait WaitOrKill {
    fn wait_timeout_or_kill(&mut self) -> Option<std::process::ExitStatus>;
}

impl WaitOrKill for Child {
    fn wait_timeout_or_kill(&mut self) -> Option<std::process::ExitStatus> {
        for _ in 0..50 {
            if let Ok(Some(s)) = self.try_wait() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.kill();
        self.wait().ok()
    }
}

fn write_host_files() -> std::io::Result<tempfile::TempDir> {
    let dir = tempfile::Builder::new()
        .prefix("rco-agent-host-")
        .tempdir()?;
    for (rel, text) in HOST_FILES {
        let path: &Path = Path::new(rel);
        let full = dir.path().join(path);
        if let Some(parent) = full.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(full, text)?;
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_agent_argument_names_a_file_and_perhaps_a_class() {
        let s = PythonAgentSpec::parse("python:examples/lane_follower.py:LaneFollower").unwrap();
        assert_eq!(s.script, PathBuf::from("examples/lane_follower.py"));
        assert_eq!(s.class, "LaneFollower");
        assert_eq!(s.label(), "python:lane_follower.py:LaneFollower");
        let s = PythonAgentSpec::parse("python:/tmp/a.py").unwrap();
        assert_eq!(
            (s.script, s.class.as_str()),
            (PathBuf::from("/tmp/a.py"), "")
        );
        // A colon inside the path stays in the path.
        let s = PythonAgentSpec::parse("python:C:/agents/x.py:Agent").unwrap();
        assert_eq!(s.script, PathBuf::from("C:/agents/x.py"));
        assert!(PythonAgentSpec::parse("aggressive").is_none());
    }
}

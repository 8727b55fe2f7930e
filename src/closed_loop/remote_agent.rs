//! An agent driven from outside over a pipe: the Gym environment's side of `rco gym-serve`.
//! Each control tick it writes what an agent may see (the three painted camera frames as raw
//! RGB after a JSON line, speed, IMU, GNSS, the route's next target point and high-level
//! command) with the running scores the environment's reward and `info` need (route
//! completion, the infractions so far and the driving score they make), then reads the
//! action. A closed pipe or `{"op": "close"}` stops the episode after the tick (scored as
//! interrupted); a line that is not an action brakes and is reported in `failure`.

use std::borrow::Cow;
use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use serde_json::{Value, json};

use super::{EpisodeSink, InfractionLine, RunResult};
use crate::agent::python::frames::{carla_xy, gnss, imu};
use crate::agent::python::plan::{PlanPoint, RoadOption, plan_json};
use crate::agent::{Agent, Observation};
use crate::metrics::{Infraction, ScoringRules, route_completion, score_route};
use crate::vehicle::Action;

/// How far ahead along the route the target point lies (m).
pub const TARGET_AHEAD_M: f64 = 10.0;

/// How far before a junction its turn becomes the command (m).
pub const COMMAND_AHEAD_M: f64 = 25.0;

/// The infractions so far, as the monitor reports them (an [`EpisodeSink`]).
#[derive(Debug, Default)]
pub struct RunningScore {
    /// The infractions so far.
    pub infractions: Vec<Infraction>,
}

impl EpisodeSink for RunningScore {
    fn infraction(&mut self, _time_s: f64, _step: u64, infraction: &Infraction) {
        self.infractions.push(infraction.clone());
    }
}

/// The agent at the far end of a pipe.
pub struct RemoteAgent<R, W> {
    input: R,
    output: W,
    score: Arc<Mutex<RunningScore>>,
    stop: Arc<AtomicBool>,
    privileged: bool,
    plan: Option<serde_json::Value>,
    steps: u64,
    failure: Option<String>,
    reason: String,
}

impl<R, W> std::fmt::Debug for RemoteAgent<R, W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteAgent")
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl<R: BufRead, W: Write> RemoteAgent<R, W> {
    /// An agent reading actions from `input`, writing observations to `output`; `stop` is
    /// the episode's interrupt flag, raised when the far end closes.
    pub fn new(
        input: R,
        output: W,
        score: Arc<Mutex<RunningScore>>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Self {
            input,
            output,
            score,
            stop,
            privileged: false,
            plan: None,
            steps: 0,
            failure: None,
            reason: String::new(),
        }
    }

    /// Also sends each camera's depth and segmentation (privileged sensors, which the
    /// environment's user asked for; rco's own agents never see them).
    #[must_use]
    pub fn with_privileged_sensors(mut self, on: bool) -> Self {
        self.privileged = on;
        self
    }

    fn observation<'o>(&self, obs: &'o Observation<'o>) -> (Value, Vec<Cow<'o, [u8]>>) {
        let ego = &obs.ego;
        let nav = obs.navigation;
        let target = nav.path_ahead_car(ego, TARGET_AHEAD_M, 1)[1];
        let command = nav
            .junctions
            .iter()
            .find(|j| {
                j.s_m - nav.progress_m < COMMAND_AHEAD_M
                    && j.s_m + 2.0 * j.radius_m > nav.progress_m
            })
            .map_or(RoadOption::LaneFollow, |j| RoadOption::of_turn(j.turn));
        let length = nav.path.length_m();
        let rc = route_completion(nav.progress_m, length, length - nav.progress_m);
        let (ds, is, infractions) = match self.score.lock() {
            Ok(s) => {
                let scores = score_route(&s.infractions, rc, ScoringRules::default());
                let lines: Vec<InfractionLine> =
                    s.infractions.iter().map(InfractionLine::of).collect();
                (scores.driving_score, scores.infraction_score, lines)
            }
            Err(_) => (0.0, 0.0, Vec::new()),
        };
        let mut cameras = Vec::with_capacity(obs.views.len());
        let mut blobs: Vec<Cow<'o, [u8]>> = Vec::with_capacity(obs.views.len());
        for v in obs.views {
            let mut cam = json!({"camera": v.camera, "width": v.frame.width, "height": v.frame.height, "blob": blobs.len()});
            blobs.push(Cow::Borrowed(v.frame.rgb.as_slice()));
            if self.privileged {
                // Little-endian f32 metres along the optical axis; i32 object index, −1 sky.
                cam["depth_blob"] = json!(blobs.len());
                blobs.push(Cow::Owned(
                    v.frame
                        .depth_m
                        .iter()
                        .flat_map(|d| d.to_le_bytes())
                        .collect(),
                ));
                cam["segmentation_blob"] = json!(blobs.len());
                blobs.push(Cow::Owned(
                    v.frame
                        .segmentation
                        .iter()
                        .flat_map(|d| d.to_le_bytes())
                        .collect(),
                ));
            }
            cameras.push(cam);
        }
        let mut msg = json!({
            "op": "obs",
            "step": self.steps,
            "time_s": obs.time_s,
            "speed_mps": ego.speed_mps,
            "imu": imu(ego),
            "gnss": gnss(ego),
            "position": carla_xy(ego.x_m, ego.y_m),
            // The car frame as CARLA's agents use it: x forward, y right.
            "target_point": [target[0], -target[1]],
            "command": command as i32,
            "route_completion": rc,
            "infraction_score": is,
            "driving_score": ds,
            "infractions": infractions,
            "cameras": cameras,
            "blobs": blobs.iter().map(|b| b.len()).collect::<Vec<_>>(),
        });
        if let (0, Some(plan)) = (self.steps, &self.plan) {
            msg["global_plan"] = plan.clone();
        }
        (msg, blobs)
    }

    fn exchange<'o>(&mut self, obs: &'o Observation<'o>) -> Result<Option<Action>, String> {
        let (msg, blobs) = self.observation(obs);
        let write = (|| -> std::io::Result<()> {
            writeln!(self.output, "{msg}")?;
            for b in &blobs {
                self.output.write_all(b)?;
            }
            self.output.flush()
        })();
        if write.is_err() {
            return Ok(None);
        }
        let mut line = String::new();
        match self.input.read_line(&mut line) {
            Ok(0) | Err(_) => return Ok(None),
            Ok(_) => {}
        }
        let reply: Value = serde_json::from_str(&line)
            .map_err(|e| format!("the environment sent a line that is not JSON ({e})"))?;
        match reply.get("op").and_then(Value::as_str) {
            Some("close") => Ok(None),
            Some("act") => {
                let a = reply
                    .get("action")
                    .and_then(Value::as_array)
                    .cloned()
                    .unwrap_or_default();
                let v: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
                if v.len() != 3 || !v.iter().all(|x| x.is_finite()) {
                    return Err(format!(
                        "an action is [throttle, brake, steer], finite: {reply}"
                    ));
                }
                Ok(Some(Action {
                    throttle: v[0].clamp(0.0, 1.0),
                    brake: v[1].clamp(0.0, 1.0),
                    steer: v[2].clamp(-1.0, 1.0),
                }))
            }
            _ => Err(format!(
                "the environment sent neither an action nor close: {reply}"
            )),
        }
    }
}

impl<R: BufRead, W: Write> Agent for RemoteAgent<R, W> {
    fn name(&self) -> &'static str {
        "gym"
    }

    fn act(&mut self, obs: &Observation<'_>) -> Action {
        if self.failure.is_some() || self.stop.load(Ordering::Relaxed) {
            return Action::FULL_BRAKE;
        }
        let action = match self.exchange(obs) {
            Ok(Some(a)) => a,
            Ok(None) => {
                self.stop.store(true, Ordering::Relaxed);
                Action::FULL_BRAKE
            }
            Err(e) => {
                self.failure = Some(e);
                Action::FULL_BRAKE
            }
        };
        self.steps += 1;
        self.reason = format!(
            "gym: throttle {:.2} brake {:.2} steer {:.2}",
            action.throttle, action.brake, action.steer
        );
        action
    }

    fn last_reason(&self) -> &str {
        &self.reason
    }

    fn set_global_plan(&mut self, plan: &[PlanPoint]) {
        self.plan = Some(plan_json(plan));
    }

    fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}

/// Writes the episode's end, `{"op": "end", "result": …}`, the result saying whether the
/// driver had privileged sensors.
///
/// # Errors
/// The pipe's error.
pub fn send_end(out: &mut impl Write, result: &RunResult, privileged: bool) -> std::io::Result<()> {
    let mut result = serde_json::to_value(result)?;
    result["privileged_sensors"] = json!(privileged);
    writeln!(out, "{}", json!({"op": "end", "result": result}))?;
    out.flush()
}

//! The base agents' junction controls, as they see them: reading the next signal's light from
//! the frames, stopping for a red (or an unread signal the cautious agent takes for red), and
//! the full stop at a stop sign they see, then waiting for the cross traffic they see.

use super::*;
use crate::agent::{JunctionAhead, JunctionControl};

/// Speed near a signal whose colour is not read yet (m/s).
const APPROACH_SPEED_MPS: f64 = 8.5;

/// The deceleration a stop at a light is planned with, at most (m/s²): below the 3.5 m/s² by
/// which a yellow is judged stoppable, so that a car planning to stop stays able to.
const LIGHT_STOP_DECEL_MPS2: f64 = 2.8;

/// How long a full stop at a stop sign lasts before the car may go (s).
const STOP_SIGN_HOLD_S: f64 = 1.5;

/// The gap to a vehicle arriving at the junction that a car waiting at a stop sign accepts
/// (s); after [`GAP_SHRINKS_AFTER_S`] of waiting, [`SHORT_GAP_S`].
const GAP_S: f64 = 3.0;
const SHORT_GAP_S: f64 = 1.5;
const GAP_SHRINKS_AFTER_S: f64 = 20.0;

impl PerceivedAgent {
    /// The light of the next signal, as read from the frames: the head for the route's approach
    /// hangs beyond the junction's centre, over the route's lanes (the route says where the
    /// junction is); of those, the one showing the most lit lamp pixels. A reading lasts 1.5 s:
    /// a missed frame does not turn a red light green. Also whether any head is seen over the
    /// approach, read or not.
    pub(super) fn read_light(
        &mut self,
        obs: &Observation<'_>,
        j: Option<&JunctionAhead>,
    ) -> (Option<LightState>, bool) {
        let nav = obs.navigation;
        let ego = obs.ego;
        let t = obs.time_s;
        let heads: Vec<&crate::perception::Detection> = j.map_or(vec![], |j| {
            let a = nav.path.point_at(j.stop_line_s_m);
            let b = nav.path.point_at(j.stop_line_s_m + 2.0);
            let n = ((b[0] - a[0]).hypot(b[1] - a[1])).max(1e-9);
            let dir = [(b[0] - a[0]) / n, (b[1] - a[1]) / n];
            let (sy, cy) = ego.yaw_rad.sin_cos();
            obs.detections
                .iter()
                .filter(|d| d.class == ObjectClass::TrafficLight)
                .filter(|d| {
                    let w = [
                        ego.x_m + cy * d.car_xy_m[0] - sy * d.car_xy_m[1],
                        ego.y_m + sy * d.car_xy_m[0] + cy * d.car_xy_m[1],
                    ];
                    let along = (w[0] - j.centre[0]) * dir[0] + (w[1] - j.centre[1]) * dir[1];
                    let across =
                        (-(w[0] - j.centre[0]) * dir[1] + (w[1] - j.centre[1]) * dir[0]).abs();
                    along > 2.0 && across < j.radius_m
                })
                .collect()
        });
        let light = heads
            .iter()
            .filter(|d| d.light.is_some())
            .max_by_key(|d| d.lamp_pixels)
            .and_then(|d| d.light);
        let light = match light {
            Some(l) => {
                self.last_light = Some((l, t));
                Some(l)
            }
            None => self
                .last_light
                .filter(|(_, at)| t - at < 1.5)
                .map(|(l, _)| l),
        };
        (light, !heads.is_empty())
    }

    /// The next signal: slow while its colour is unread, stop (or hold) at a red.
    pub(super) fn signal(&mut self, obs: &Observation<'_>, decel: f64, plan: &mut Plan) {
        let nav = obs.navigation;
        let v = obs.ego.speed_mps.max(0.0);
        let t = obs.time_s;
        // With map priors the next signalised junction; without, the next junction, which is
        // known to be signalised only once a head is seen over its approach.
        let next_signal = nav.junctions.iter().find(|j| {
            j.control.is_none_or(|c| c == JunctionControl::Signal)
                && j.stop_line_s_m > nav.progress_m - 1.0
        });
        let (light, head_seen) = self.read_light(obs, next_signal);
        let Some(j) = next_signal else {
            return;
        };
        let key = (j.s_m * 10.0).round() as i64;
        if head_seen {
            self.heads_seen_at = Some(key);
        }
        if j.control.is_none() && self.heads_seen_at != Some(key) {
            // Nothing says this junction has a signal.
            self.hold_since_s = None;
            return;
        }
        let to_line = j.stop_line_s_m - nav.progress_m - FRONT_BUMPER_M;
        // Approaching a signal whose colour it cannot read yet, the agent covers the brake.
        if light.is_none() && to_line > 0.0 && to_line < 45.0 && plan.target > APPROACH_SPEED_MPS {
            plan.target = APPROACH_SPEED_MPS;
            plan.why = "approaching a signal".into();
        }
        let believes_red = match (light, self.style) {
            (Some(LightState::Red), _) => true,
            (Some(LightState::Yellow), _) => to_line > v * v / (2.0 * 3.5),
            (Some(LightState::Green), _) => false,
            // The cautious agent takes a signal it cannot read for red.
            (None, Style::Cautious) => to_line < 30.0,
            (None, Style::Aggressive) => false,
        };
        if self.released_at == Some(key) {
            plan.why = "forced release after a 40 s hold".into();
            return;
        }
        if believes_red && to_line > -1.0 && to_line < 70.0 {
            let hold = self.style == Style::Cautious && v < 0.1 && to_line < 4.0;
            if hold {
                let since = *self.hold_since_s.get_or_insert(t);
                if t - since > 40.0 {
                    self.released_at = Some(key);
                    self.hold_since_s = None;
                    plan.why = "forced release after a 40 s hold".into();
                } else {
                    plan.target = 0.0;
                    plan.why = "holding at a red light".into();
                }
            } else {
                plan.stop_within = plan.stop_within.min(to_line - 0.3);
                // Plan the stop gentler than the yellow rule's 3.5 m/s², so that speeding up
                // toward the light never carries the car into the distance where it can no
                // longer stop (and the yellow it read turns into a red run).
                let vt = stopping_speed(to_line, 0.3, decel.min(LIGHT_STOP_DECEL_MPS2));
                plan.cap(vt, || format!("red light, line {to_line:.1} m"));
            }
        } else if !believes_red {
            self.hold_since_s = None;
        }
    }

    /// Stop signs seen ahead require a full stop at the next stop-controlled junction.
    pub(super) fn stop_sign(&mut self, obs: &Observation<'_>, decel: f64, plan: &mut Plan) {
        let nav = obs.navigation;
        let v = obs.ego.speed_mps.max(0.0);
        let t = obs.time_s;
        let Some(j) = nav.junctions.iter().find(|j| {
            j.control.is_none_or(|c| c == JunctionControl::Stop)
                && j.stop_line_s_m > nav.progress_m - 1.0
        }) else {
            return;
        };
        let sign_seen = obs.detections.iter().any(|d| {
            d.class == ObjectClass::StopSign
                && d.bearing_rad.abs() < 0.8
                && d.distance_m < 35.0
                && d.car_xy_m[0] > 0.0
                // Without map priors, only a sign that stands at this junction's approach.
                && (j.control.is_some()
                    || on_route(nav, &obs.ego, d.car_xy_m).is_some_and(|(s, _)| {
                        (j.stop_line_s_m - 12.0..j.stop_line_s_m + 6.0).contains(&s)
                    }))
        });
        let key = (j.s_m * 10.0).round() as i64;
        if sign_seen && !self.stops_done.contains(&key) {
            self.stop_required_at_s.get_or_insert(j.stop_line_s_m);
        }
        let Some(line) = self.stop_required_at_s else {
            return;
        };
        if self.stops_done.contains(&key) {
            return;
        }
        let to_line = line - nav.progress_m - FRONT_BUMPER_M;
        if v < 0.1 && to_line < 3.0 {
            let since = *self.stopped_at_line_since_s.get_or_insert(t);
            // After the full stop, go once no vehicle is moving in the junction or arriving
            // within the accepted gap (the right of way of those already there).
            let gap = if t - since > GAP_SHRINKS_AFTER_S {
                SHORT_GAP_S
            } else {
                GAP_S
            };
            if t - since <= STOP_SIGN_HOLD_S {
                plan.target = 0.0;
                plan.why = "stopped at a stop sign".into();
            } else if let Some(why) =
                blocking_vehicle(&self.tracks.tracks(), j.centre, j.radius_m, gap)
            {
                plan.target = 0.0;
                plan.why = format!("yielding at a stop sign: {why}");
            } else {
                self.stops_done.push(key);
                self.stop_required_at_s = None;
                self.stopped_at_line_since_s = None;
            }
        } else {
            plan.stop_within = plan.stop_within.min(to_line - 0.3);
            let vt = stopping_speed(to_line, 0.3, decel);
            plan.cap(vt, || format!("stop sign, line {to_line:.1} m"));
        }
    }
}

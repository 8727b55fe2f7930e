//! What the rules reasoner makes of the junction ahead: which signal head governs the route's
//! approach and what it shows, whether a stop sign stands at the approach, whether a stop line
//! is seen across the lane, and — only with map priors — what the map says controls it. Without
//! map priors (the paper's setting) the control is inferred from these alone.

use crate::agent::JunctionControl;
use crate::kinds::ObjectClass;
use crate::rco::scene::{FRONT_OVERHANG_M, FrameView, JunctionBrief, NavigationBrief};
use crate::rco::signal_heads::{RED_MEMORY_S, governing_heads};
use crate::town::LightState;

/// The evidence about the control of the approach to a junction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Approach {
    /// The map's control (map priors only).
    pub map: Option<JunctionControl>,
    /// The state the governing head shows, read from its lamps in this frame or, with the
    /// head out of view, remembered from the approach (a red for at most [`RED_MEMORY_S`]).
    pub light: Option<LightState>,
    /// Whether `light` is remembered rather than seen.
    pub light_remembered: bool,
    /// A governing head is seen, read or not, or one was read on the approach.
    pub head_seen: bool,
    /// A red was read on the approach longer than [`RED_MEMORY_S`] ago and the head has not
    /// been read since: the junction is treated as an all-way stop.
    pub stale_red: bool,
    /// A stop sign is seen at the approach.
    pub sign_seen: bool,
    /// A stop line is seen painted across the lane at the junction.
    pub stop_line_seen: bool,
}

impl Approach {
    /// The evidence in `frame` about the approach to `j`.
    pub fn of(frame: &FrameView, nav: &NavigationBrief, j: &JunctionBrief) -> Self {
        let heads = governing_heads(frame, nav, j);
        let line_s = j.stop_line_m + FRONT_OVERHANG_M;
        let seen = heads.iter().find_map(|(_, d)| d.light);
        let memory = j.light_last_read.filter(|_| seen.is_none());
        let stale_red =
            memory.is_some_and(|m| m.state != LightState::Green && m.age_s >= RED_MEMORY_S);
        Self {
            map: j.control,
            light: seen.or(memory.filter(|_| !stale_red).map(|m| m.state)),
            light_remembered: seen.is_none() && memory.is_some() && !stale_red,
            head_seen: !heads.is_empty() || j.light_last_read.is_some(),
            stale_red,
            sign_seen: stop_sign_at(frame, nav, line_s),
            stop_line_seen: frame.stop_line_m.is_some_and(|s| (s - line_s).abs() < 3.0),
        }
    }

    /// Whether a signal controls the approach: the map says so, or (without map priors) a
    /// governing head is seen.
    pub fn signalised(&self) -> bool {
        match self.map {
            Some(c) => c == JunctionControl::Signal,
            None => self.head_seen,
        }
    }

    /// Whether the approach is stopped at as at a stop sign: the map says a sign controls it,
    /// or (without map priors) a sign is seen at it; or a red remembered from the approach
    /// has gone stale (an all-way stop).
    pub fn stop_controlled(&self) -> bool {
        self.stale_red
            || match self.map {
                Some(c) => c == JunctionControl::Stop,
                None => self.sign_seen,
            }
    }
}

/// The state of the nearest governing head whose lamps can be read (see
/// [`governing_heads`]).
#[cfg(test)]
pub(super) fn governing_light(
    frame: &FrameView,
    nav: &NavigationBrief,
    j: &JunctionBrief,
) -> Option<LightState> {
    governing_heads(frame, nav, j)
        .iter()
        .find_map(|(_, d)| d.light)
}

/// Whether a stop sign is seen at the right of the route within 12 m before and 6 m past the
/// point `line_s` metres along it.
fn stop_sign_at(frame: &FrameView, nav: &NavigationBrief, line_s: f64) -> bool {
    frame.detections.iter().any(|d| {
        if d.class != ObjectClass::StopSign {
            return false;
        }
        let (lateral, along) = nav.signed_offset_from_path(d.car_xy_m);
        (-7.0..-1.0).contains(&lateral) && (line_s - 12.0..line_s + 6.0).contains(&along)
    })
}

//! The signal heads that govern the route's approach to the next junction, found in a frame by
//! geometry alone (a head hangs over the lanes it governs, beyond the stop line), and LLM-RCO's
//! memory of the last state it read on one: a head leaves the cameras' view as the car nears
//! or stands at the line, and a red seen on the approach still holds there.

use crate::kinds::ObjectClass;
use crate::rco::scene::{
    DetectionBrief, FRONT_OVERHANG_M, FrameView, JunctionBrief, LightSighting, NavigationBrief,
};
use crate::town::LightState;

/// How long a green read on the governing head is trusted once the head is out of view (s):
/// less than a yellow lasts, so that the light cannot have turned red meanwhile.
pub const GREEN_MEMORY_S: f64 = 2.0;

/// How long a red (or yellow) read on the governing head is believed once the head is out of view (s);
/// past it the reasoners treat the junction as an all-way stop (stop, see it clear, go), the
/// risk-averse way out of a wait that could otherwise last for ever. Longer than the red phase
/// of the built-in towns' signal plans (about 25 s).
pub const RED_MEMORY_S: f64 = 45.0;

/// The last state LLM-RCO read on a head governing the approach to one junction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SignalMemory {
    last: Option<Reading>,
    /// The last frame taken in.
    fed: Option<u64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Reading {
    /// Route distance of the junction's entry (m).
    junction_s: f64,
    state: LightState,
    at_s: f64,
    /// The frame it was read in.
    frame: u64,
}

impl SignalMemory {
    /// Takes in `frame` at time `t`: a state read on a head governing the approach to `j`
    /// (whose entry is `junction_s` metres along the route) replaces what was remembered; a
    /// memory of another junction is dropped.
    pub fn observe(
        &mut self,
        frame: &FrameView,
        nav: &NavigationBrief,
        j: &JunctionBrief,
        junction_s: f64,
        t: f64,
    ) {
        self.fed = Some(frame.index);
        if self
            .last
            .is_some_and(|r| (r.junction_s - junction_s).abs() > 1.0)
        {
            self.last = None;
        }
        let read = governing_heads(frame, nav, j)
            .iter()
            .find_map(|(_, d)| d.light);
        if let Some(state) = read {
            self.last = Some(Reading {
                junction_s,
                state,
                at_s: t,
                frame: frame.index,
            });
        }
    }

    /// Whether frame `index` is new to the memory.
    pub fn is_new(&self, index: u64) -> bool {
        self.fed != Some(index)
    }

    /// What is remembered of the junction whose entry is `junction_s` metres along the route,
    /// at time `t` with frame `frame` the latest (nothing while that frame reads the head): a red or a yellow (a red follows it) until a green is read or the junction
    /// is passed, with its age (the reasoners stop believing it at [`RED_MEMORY_S`]); a green
    /// for [`GREEN_MEMORY_S`].
    pub fn recall(&self, junction_s: f64, t: f64, frame: u64) -> Option<LightSighting> {
        let r = self
            .last
            .filter(|r| (r.junction_s - junction_s).abs() <= 1.0 && r.frame != frame)?;
        let age_s = (t - r.at_s).max(0.0);
        (r.state != LightState::Green || age_s < GREEN_MEMORY_S).then_some(LightSighting {
            state: r.state,
            age_s,
        })
    }
}

/// The approach's axis: the point where the route meets the stop line (car frame) and the
/// unit direction of the approach extended straight through the junction.
fn approach_axis(nav: &NavigationBrief, j: &JunctionBrief) -> Option<([f64; 2], [f64; 2])> {
    // The approach is straight up to the line; inside the junction the route may turn.
    let line_s = (j.stop_line_m + FRONT_OVERHANG_M).max(0.0);
    let a = point_along(&nav.path_ahead_car_m, line_s)?;
    let back = point_along(&nav.path_ahead_car_m, (line_s - 5.0).max(0.0))?;
    let (back, a) = if (a[0] - back[0]).hypot(a[1] - back[1]) < 1.0 {
        (a, point_along(&nav.path_ahead_car_m, line_s + 5.0)?)
    } else {
        (back, a)
    };
    let b = [2.0 * a[0] - back[0], 2.0 * a[1] - back[1]];
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if len < 1e-6 {
        return None;
    }
    Some((a, [(b[0] - a[0]) / len, (b[1] - a[1]) / len]))
}

/// The signal heads the front camera sees that govern the route's approach to junction `j`,
/// nearest first: beyond the stop line and within 4 m of the approach extended straight
/// through the junction (heads hang over the lanes they govern; the heads of the crossing roads
/// stand off to the sides; the route may turn inside the junction, the head does not move with
/// it).
pub(crate) fn governing_heads<'a>(
    frame: &'a FrameView,
    nav: &NavigationBrief,
    j: &JunctionBrief,
) -> Vec<(f64, &'a DetectionBrief)> {
    let Some((a, dir)) = approach_axis(nav, j) else {
        return vec![];
    };
    let mut heads: Vec<(f64, &DetectionBrief)> = frame
        .detections
        .iter()
        .filter(|d| d.class == ObjectClass::TrafficLight && d.camera == 1)
        .filter_map(|d| {
            let rel = [d.car_xy_m[0] - a[0], d.car_xy_m[1] - a[1]];
            let along = rel[0] * dir[0] + rel[1] * dir[1];
            let across = (rel[1] * dir[0] - rel[0] * dir[1]).abs();
            (along > 2.0 && across < 4.0).then_some((along, d))
        })
        .collect();
    heads.sort_by(|x, y| x.0.total_cmp(&y.0));
    heads
}

/// The point `s` metres along a polyline (clamped to its ends); the last segment is extended
/// past the end.
pub(crate) fn point_along(points: &[[f64; 2]], s: f64) -> Option<[f64; 2]> {
    let mut left = s.max(0.0);
    for w in points.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if left <= len || len < 1e-9 {
            let t = if len < 1e-9 { 0.0 } else { left / len };
            return Some([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
        }
        left -= len;
    }
    // Past the end: along the last segment.
    let [p, q] = points.windows(2).last().map(|w| [w[0], w[1]])?;
    let len = (q[0] - p[0]).hypot(q[1] - p[1]).max(1e-9);
    Some([
        q[0] + left * (q[0] - p[0]) / len,
        q[1] + left * (q[1] - p[1]) / len,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rco::scene::{EgoBrief, JunctionBrief};
    use crate::town::network::Turn;

    fn nav() -> NavigationBrief {
        NavigationBrief {
            speed_limit_mps: 13.9,
            curve_speed_mps: 40.0,
            target_point_car_m: [8.9, 0.0],
            path_ahead_car_m: (0..=12).map(|i| [5.0 * f64::from(i), 0.0]).collect(),
            next_junction: Some(junction()),
            progress_m: 100.0,
            remaining_m: 300.0,
        }
    }

    fn junction() -> JunctionBrief {
        JunctionBrief {
            stop_line_m: 20.0,
            entry_m: 24.0,
            turn: Turn::Straight,
            control: None,
            stopped_and_observed: false,
            light_last_read: None,
        }
    }

    /// Frame `index` at time `t`, with the governing head (40 m ahead over the lane) showing
    /// `state`, or out of view.
    fn frame(index: u64, t: f64, state: Option<LightState>) -> FrameView {
        let ego = EgoBrief {
            speed_mps: 5.0,
            ..Default::default()
        };
        FrameView {
            index,
            time_s: t,
            ego,
            regions: vec![],
            detections: state
                .map(|s| DetectionBrief::test_head(40.0, -1.0, Some(s)))
                .into_iter()
                .collect(),
            free_distance_m: None,
            stop_line_m: None,
            calibrations: vec![],
            images: vec![],
        }
    }

    #[test]
    fn a_red_is_remembered_until_a_green_is_read_and_a_green_only_for_a_moment() {
        let (nav, j) = (nav(), junction());
        let mut m = SignalMemory::default();
        m.observe(&frame(1, 1.0, Some(LightState::Red)), &nav, &j, 124.0, 1.0);
        // While the frame that read it is the latest, nothing is recalled: the head is seen.
        assert_eq!(m.recall(124.0, 1.05, 1), None);
        m.observe(&frame(2, 1.1, None), &nav, &j, 124.0, 1.1);
        let r = m.recall(124.0, 61.0, 2).expect("a red is kept");
        assert_eq!(r.state, LightState::Red);
        assert!((r.age_s - 60.0).abs() < 1e-9);
        // Another junction's memory is not this one's.
        assert_eq!(m.recall(200.0, 61.0, 2), None);
        // A green replaces it and lasts a moment.
        m.observe(
            &frame(3, 62.0, Some(LightState::Green)),
            &nav,
            &j,
            124.0,
            62.0,
        );
        m.observe(&frame(4, 62.1, None), &nav, &j, 124.0, 62.1);
        assert_eq!(
            m.recall(124.0, 62.5, 4).map(|r| r.state),
            Some(LightState::Green)
        );
        assert_eq!(m.recall(124.0, 62.0 + GREEN_MEMORY_S + 0.1, 4), None);
        // Past the junction, the next one starts with nothing.
        m.observe(&frame(5, 70.0, None), &nav, &j, 300.0, 70.0);
        assert_eq!(m.recall(124.0, 70.0, 5), None);
        assert_eq!(m.recall(300.0, 70.0, 5), None);
    }

    #[test]
    fn a_crossing_roads_head_is_not_remembered() {
        let (nav, j) = (nav(), junction());
        let mut f = frame(1, 1.0, Some(LightState::Red));
        f.detections[0] = DetectionBrief::test_head(30.0, 11.0, Some(LightState::Red));
        let mut m = SignalMemory::default();
        m.observe(&f, &nav, &j, 124.0, 1.0);
        assert_eq!(m.recall(124.0, 2.0, 2), None);
    }
}

//! Passing a car that stands in the route's lane for good (a broken-down car: the
//! `static_obstacle` scenario) in a lane beside it in the route's direction, and coming back:
//! the manoeuvre the expert and the base agents share. Each agent says what it sees of the
//! vehicles around it (the expert from the world state, the base agents from their tracks);
//! this module decides, from that and the road geometry of [`Navigation::lanes_beside`]:
//!
//! - which standing vehicle ahead is a candidate: the first road user in the route's lane ahead,
//!   standing, not the tail of a queue (nothing standing within 15 m past it) and not
//!   within 15 m before a junction or a crosswalk (a car waiting at a light, a sign or
//!   for people crossing is not passed: it may hide them);
//! - that a candidate is passed once it has been seen standing for [`STOOD_S`], longer than any
//!   scenario's designed hold (a hard-braking lead's 5 s). Until then the agent holds [`HOLD_M`]
//!   short of it: room to pull out from a standstill. For speeds measured from detections
//!   ([`Passing::measured`]) a vehicle watched standing stays a candidate through a few frames of
//!   jittered speed ([`STILL_STANDING_MPS`]);
//! - that the lane beside has room: no vehicle in it from 8 m (and 3 s of its speed)
//!   behind the car to 25 m past the standing one;
//! - the lateral profile: across over a smooth ramp, past it at [`PASS_MPS`] at most, and back.
//!
//! While a pass lasts the agent drives the navigation returned here: the route's centre line
//! moved across, so that its steering, its speed and its hazards all read from the lane it is
//! in. Without a lane beside, the agent waits behind the car (and the leaderboard's blocked
//! rule ends the route if it never moves).

use super::Navigation;
use crate::vehicle::{EgoState, FRONT_BUMPER_M};

/// A candidate is passed once seen standing this long (s).
pub const STOOD_S: f64 = 6.0;
/// How far short of a candidate the agent holds until it passes (m, from its front bumper).
pub const HOLD_M: f64 = 10.0;
/// A vehicle standing within this far past the candidate makes it a queue's tail (m).
const QUEUE_M: f64 = 15.0;
/// A candidate within this far before a junction or a crosswalk is waiting at it (m): at its
/// stop line, turning in it, or for people crossing (a queue's other cars stand behind another).
const JUNCTION_M: f64 = crate::route::WAITING_AT_M;
/// How far ahead candidates are looked for (m).
const LOOK_M: f64 = 60.0;
/// A vehicle whose centre is within this of the route's centre line is in its lane (m).
const IN_LANE_M: f64 = 1.2;
/// Below this a vehicle stands (m/s).
const STANDING_MPS: f64 = 0.3;
/// For an agent that measures speeds from its own detections ([`Passing::measured`]), a
/// vehicle already watched standing stays a candidate while its measured speed is below this
/// (m/s). A perceived track's speed jumps to 1.5–1.8 m/s for a few frames when a detection
/// jitters (a broken-down car 12–35 m ahead on `bench36_arterial_04`); a hold that lapses for
/// them lets the car run up closer than it can pull out from. A pass starts only on a frame
/// where the vehicle measures as standing.
pub const STILL_STANDING_MPS: f64 = 2.5;
/// The lane beside must be free this far behind the car (m), and 3 s of a vehicle's speed more.
const ROOM_BEHIND_M: f64 = 8.0;
const ROOM_BEHIND_S: f64 = 3.0;
/// ... and this far past the standing vehicle (m).
const ROOM_AHEAD_M: f64 = 25.0;
/// A vehicle whose centre is within this of the lane beside's centre is in it (m): half a
/// lane and a little, so that one straddling its line counts and one parked at the kerb beyond
/// it (seen by its near side, a metre closer than its centre) does not.
const IN_LANE_BESIDE_M: f64 = 1.9;
/// The most speed while beside the standing vehicle (m/s).
pub const PASS_MPS: f64 = 6.0;
/// The ramp across: 2.5 s of the car's speed, within these (m).
const RAMP_IN_M: [f64; 2] = [12.0, 25.0];
/// The tightest ramp across, from a standstill (m): a car standing closer than 0.6 of it to the
/// standing one (4.2 m) does not pull out.
const TIGHT_RAMP_M: f64 = 7.0;
/// The ramp back (m).
const RAMP_BACK_M: f64 = 15.0;
/// How far past the standing vehicle's front the car's centre is before it comes back (m): its
/// rear overhang and a margin.
const CLEAR_M: f64 = 5.5;

/// A vehicle or bicycle as the agent sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadUser {
    /// Position in the world (m).
    pub at: [f64; 2],
    /// Velocity in the world (m/s).
    pub velocity_mps: [f64; 2],
    /// Length and width (m).
    pub size_m: [f64; 2],
}

/// What passing asks of the agent this tick.
#[derive(Debug, Clone, Default)]
pub struct Advice {
    /// The navigation to drive while a pass lasts (the route's, moved across).
    pub navigation: Option<Navigation>,
    /// Hold short of a standing vehicle: where it is, and the gap from the front bumper to its
    /// rear (m); stand [`HOLD_M`] short of it.
    pub hold: Option<([f64; 2], f64)>,
    /// The most speed while beside it (m/s).
    pub speed_cap_mps: Option<f64>,
}

/// A pass under way.
#[derive(Debug, Clone)]
struct Pass {
    /// How far across (m, left positive).
    offset_m: f64,
    /// Route distance where the ramp across starts (m).
    start_s_m: f64,
    /// Length of the ramp across (m).
    in_m: f64,
    /// Route distance where the ramp back starts (m).
    back_s_m: f64,
    /// The route's centre line moved across.
    path: crate::control::LanePath,
}

impl Pass {
    fn offset_at(&self, s_m: f64) -> f64 {
        let smooth = |u: f64| {
            let u = u.clamp(0.0, 1.0);
            u * u * (3.0 - 2.0 * u)
        };
        self.offset_m
            * (smooth((s_m - self.start_s_m) / self.in_m)
                - smooth((s_m - self.back_s_m) / RAMP_BACK_M))
    }

    fn end_s_m(&self) -> f64 {
        self.back_s_m + RAMP_BACK_M
    }
}

/// A standing vehicle watched: where, since when, last seen.
#[derive(Debug, Clone, Copy)]
struct Watched {
    at: [f64; 2],
    since_s: f64,
    seen_s: f64,
}

impl Watched {
    /// Seen within the last second (one unseen longer is forgotten).
    fn recent(&self, t_s: f64) -> bool {
        t_s - self.seen_s < 1.0
    }

    /// Whether a vehicle at `at` is this one.
    fn is_at(&self, at: [f64; 2]) -> bool {
        (self.at[0] - at[0]).hypot(self.at[1] - at[1]) < 1.5
    }
}

/// One agent's passing: the standing vehicles it watches and the pass under way.
#[derive(Debug, Clone)]
pub struct Passing {
    watched: Vec<Watched>,
    pass: Option<Pass>,
    /// Below this a vehicle already watched standing still stands (m/s).
    still_standing_mps: f64,
}

impl Default for Passing {
    /// For exact speeds (the expert's): a vehicle stands below 0.3 m/s only.
    fn default() -> Self {
        Self {
            watched: Vec::new(),
            pass: None,
            still_standing_mps: STANDING_MPS,
        }
    }
}

/// The candidate ahead: where it is, the route distances of its rear and front, and its speed
/// as measured this tick.
struct Candidate {
    at: [f64; 2],
    rear_s_m: f64,
    front_s_m: f64,
    speed_mps: f64,
}

impl Passing {
    /// For speeds measured from detections (the base agents'): a vehicle watched standing stays
    /// a candidate through [`STILL_STANDING_MPS`] of jitter.
    pub fn measured() -> Self {
        Self {
            still_standing_mps: STILL_STANDING_MPS,
            ..Self::default()
        }
    }

    /// What passing asks this tick, from the navigation, the car's pose and the road users seen.
    pub fn advise(
        &mut self,
        nav: &Navigation,
        ego: &EgoState,
        t_s: f64,
        users: &[RoadUser],
    ) -> Advice {
        if let Some(p) = &self.pass {
            if nav.progress_m <= p.end_s_m() {
                return driving(nav, ego, p);
            }
            self.pass = None;
        }
        let Some(c) = candidate(nav, users, |at, speed| self.stands(at, speed, t_s)) else {
            return Advice::default();
        };
        let since = self.watch(c.at, t_s);
        let Some(offset) = nav.lane_beside(nav.progress_m, c.front_s_m + CLEAR_M + RAMP_BACK_M)
        else {
            return Advice::default();
        };
        let gap = c.rear_s_m - nav.progress_m - FRONT_BUMPER_M;
        let hold = Advice {
            hold: Some((c.at, gap)),
            ..Advice::default()
        };
        let v = ego.speed_mps.max(0.0);
        let mut in_m = (v * 2.5).clamp(RAMP_IN_M[0], RAMP_IN_M[1]);
        if v < 1.0 {
            // Standing closer than the hold (it braked late for the car): a tighter ramp from a
            // standstill, at walking pace.
            in_m = in_m.min(gap / 0.65).max(TIGHT_RAMP_M);
        }
        if t_s - since < STOOD_S
            || c.speed_mps >= STANDING_MPS
            || gap < 0.6 * in_m
            || !room(nav, users, offset, c.front_s_m)
        {
            return hold;
        }
        let mut pass = Pass {
            offset_m: offset,
            start_s_m: nav.progress_m,
            in_m,
            back_s_m: c.front_s_m + CLEAR_M,
            // Drawn below from the profile the fields above make.
            path: crate::control::LanePath::new(Vec::new(), false),
        };
        pass.path = nav
            .path
            .with_offset(pass.start_s_m - 1.0, pass.end_s_m() + 1.0, 1.0, |s| {
                pass.offset_at(s)
            });
        self.watched.clear();
        let advice = driving(nav, ego, &pass);
        self.pass = Some(pass);
        advice
    }

    /// Whether a pass is under way.
    pub fn passing(&self) -> bool {
        self.pass.is_some()
    }

    /// Whether a vehicle at `at` measuring `speed_mps` stands: below [`STANDING_MPS`], or below
    /// this agent's allowance if it is one already watched standing.
    fn stands(&self, at: [f64; 2], speed_mps: f64, t_s: f64) -> bool {
        speed_mps < STANDING_MPS
            || (speed_mps < self.still_standing_mps
                && self.watched.iter().any(|w| w.recent(t_s) && w.is_at(at)))
    }

    /// Since when the standing vehicle at `at` has been seen standing (a vehicle not seen for
    /// a second is forgotten).
    fn watch(&mut self, at: [f64; 2], t_s: f64) -> f64 {
        self.watched.retain(|w| w.recent(t_s));
        match self.watched.iter_mut().find(|w| w.is_at(at)) {
            Some(w) => {
                w.seen_s = t_s;
                w.since_s
            }
            None => {
                self.watched.push(Watched {
                    at,
                    since_s: t_s,
                    seen_s: t_s,
                });
                t_s
            }
        }
    }
}

/// The navigation of a pass under way, and its speed cap while beside the standing vehicle.
fn driving(nav: &Navigation, ego: &EgoState, pass: &Pass) -> Advice {
    let progress_m = pass
        .path
        .project_between(
            [ego.x_m, ego.y_m],
            nav.progress_m - 10.0,
            nav.progress_m + 10.0,
        )
        .map_or(nav.progress_m, |p| p.s_m);
    let beside = nav.progress_m < pass.back_s_m;
    Advice {
        navigation: Some(Navigation {
            path: pass.path.clone(),
            progress_m,
            speed_limit_mps: nav.speed_limit_mps,
            junctions: nav.junctions.clone(),
            lanes_beside: vec![],
            crosswalks_s_m: nav.crosswalks_s_m.clone(),
            lane_width_m: nav.lane_width_m,
        }),
        hold: None,
        speed_cap_mps: beside.then_some(PASS_MPS),
    }
}

/// Where a road user lies on the route: (route distance, lateral offset, speed along it).
fn on_route(nav: &Navigation, u: &RoadUser, from_s_m: f64, to_s_m: f64) -> Option<(f64, f64, f64)> {
    let p = nav.path.project_between(u.at, from_s_m, to_s_m)?;
    let (s, c) = p.heading_rad.sin_cos();
    Some((
        p.s_m,
        p.lateral_m,
        u.velocity_mps[0] * c + u.velocity_mps[1] * s,
    ))
}

/// The first road user in the route's lane ahead, if it `stands` (given where it is and its
/// speed), is not a queue's tail and is not waiting at a junction or a crosswalk.
fn candidate(
    nav: &Navigation,
    users: &[RoadUser],
    stands: impl Fn([f64; 2], f64) -> bool,
) -> Option<Candidate> {
    let ahead = nav.progress_m..nav.progress_m + LOOK_M;
    let in_lane: Vec<(f64, f64, &RoadUser)> = users
        .iter()
        .filter_map(|u| {
            let (s, lat, along) = on_route(nav, u, nav.progress_m - 2.0, ahead.end + QUEUE_M)?;
            (lat.abs() < IN_LANE_M && s > nav.progress_m).then_some((s, along, u))
        })
        .collect();
    let &(s, _, first) = in_lane
        .iter()
        .filter(|(s, _, _)| ahead.contains(s))
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    let speed = first.velocity_mps[0].hypot(first.velocity_mps[1]);
    let half = first.size_m[0] / 2.0;
    let queue = in_lane.iter().any(|&(o, along, _)| {
        o > s + 0.5 && o < s + half + QUEUE_M && along.abs() < 2.0 * STANDING_MPS
    });
    // A car that stands before a junction or a crosswalk waits at it (and hides who crosses).
    let at_junction = nav
        .junctions
        .iter()
        .map(|j| j.s_m)
        .chain(nav.crosswalks_s_m.iter().copied())
        .any(|j| j > s - 5.0 && j < s + JUNCTION_M);
    (stands(first.at, speed) && !queue && !at_junction).then_some(Candidate {
        at: first.at,
        rear_s_m: s - half,
        front_s_m: s + half,
        speed_mps: speed,
    })
}

/// Whether the lane `offset_m` beside the route is free from behind the car to past the
/// standing vehicle's front at `front_s_m`.
fn room(nav: &Navigation, users: &[RoadUser], offset_m: f64, front_s_m: f64) -> bool {
    let to = front_s_m + ROOM_AHEAD_M;
    users.iter().all(|u| {
        let Some((s, lat, along)) = on_route(nav, u, nav.progress_m - 80.0, to) else {
            return true;
        };
        if (lat - offset_m).abs() > IN_LANE_BESIDE_M {
            return true;
        }
        let rel = s - nav.progress_m;
        if rel >= 0.0 {
            s > to
        } else {
            -rel > ROOM_BEHIND_M + ROOM_BEHIND_S * along.max(0.0) + u.size_m[0] / 2.0
        }
    })
}

/// The vehicles and bicycles among a base agent's tracks, at their classes' usual sizes.
pub fn road_users(tracks: &[super::tracks::Track]) -> Vec<RoadUser> {
    use crate::kinds::ObjectClass;
    tracks
        .iter()
        .filter_map(|t| {
            let size_m = match t.class {
                ObjectClass::Vehicle => [4.5, 1.8],
                ObjectClass::Bicycle => [1.8, 0.6],
                _ => return None,
            };
            Some(RoadUser {
                at: t.at,
                velocity_mps: t.velocity_mps,
                size_m,
            })
        })
        .collect()
}

#[cfg(test)]
#[path = "passing_tests.rs"]
mod tests;

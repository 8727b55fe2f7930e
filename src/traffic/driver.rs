//! NPC vehicles and bicycles: they follow the lane graph (random turns at junctions, seeded),
//! keep their distance with the intelligent driver model (IDM), stop at red and yellow
//! lights, make full stops at stop signs, and enter a junction only when no conflicting
//! connector is occupied and their exit has room (a reservation), which keeps junctions
//! collision-free among themselves.
//!
//! Toward the ego they drive as people with the right of way do: they expect it to obey the
//! signals and signs, so an ego that entered its junction against them (on red, past a stop
//! sign without stopping: `ego_conduct`) and cuts into their path is reacted to only after a
//! reaction time (`REACTION_S`); an ego that obeyed, or that they follow in their lane, is an
//! obstacle at once. Braking is bounded (`MAX_BRAKE_MPS2`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::orders::ScenarioOrders;
use crate::town::network::{EndControl, LaneKind, LightState, Network, v2};

/// How long an NPC takes to react to the ego cutting into its path (s).
pub const REACTION_S: f64 = 1.0;

/// The hardest an NPC brakes (m/s²): a car's emergency stop on dry asphalt; a bicycle's.
pub const MAX_BRAKE_MPS2: [f64; 2] = [7.0, 5.0];

/// The ego's actor index in obstacle lists.
pub const EGO: usize = usize::MAX;

/// IDM parameters.
#[derive(Debug, Clone, Copy)]
pub struct Idm {
    /// Desired time gap (s).
    pub time_gap_s: f64,
    /// Maximum acceleration (m/s²).
    pub accel_mps2: f64,
    /// Comfortable deceleration (m/s²).
    pub decel_mps2: f64,
    /// Standstill gap (m).
    pub min_gap_m: f64,
    /// Share of the speed limit the driver aims for.
    pub speed_factor: f64,
}

impl Idm {
    /// IDM acceleration at speed `v` toward `v0`, with an obstacle `gap` ahead moving at `v_lead`.
    pub fn accel(&self, v: f64, v0: f64, gap: Option<(f64, f64)>) -> f64 {
        let free = self.accel_mps2 * (1.0 - (v / v0.max(0.1)).powi(4));
        let Some((gap, v_lead)) = gap else {
            return free;
        };
        let dv = v - v_lead;
        let s_star = self.min_gap_m
            + (v * self.time_gap_s + v * dv / (2.0 * (self.accel_mps2 * self.decel_mps2).sqrt()))
                .max(0.0);
        let gap = gap.max(0.05);
        free - self.accel_mps2 * (s_star / gap).powi(2)
    }
}

/// What a driver is doing about the stop sign at the end of its lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopProgress {
    /// Not there yet.
    Approaching,
    /// Standing at the line since `since_s`.
    Waiting {
        /// When it stopped.
        since_s: f64,
    },
    /// Has stopped; may go when the junction is clear.
    Done {
        /// When it stopped at the line.
        arrived_s: f64,
    },
}

/// One NPC driver (a car or a bicycle).
#[derive(Debug, Clone)]
pub struct Driver {
    /// Lanes ahead: the current lane first.
    pub route: Vec<usize>,
    /// Arc length on the current lane (m).
    pub s_m: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Length (m).
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// A bicycle (rides bike lanes where there are any).
    pub bicycle: bool,
    /// IDM parameters.
    pub idm: Idm,
    /// Stop-sign progress for the current lane.
    pub stop: StopProgress,
    /// Connector reserved (entered or about to).
    pub reservation: Option<usize>,
    /// Fixed speed override (scripted slow leads), m/s.
    pub speed_cap_mps: Option<f64>,
    /// Acceleration chosen at the last decision (m/s²).
    pub accel_mps2: f64,
    /// Since when the ego has been cutting into the driver's path (s), while it is.
    pub ego_cut_in_since_s: Option<f64>,
    /// What a scenario asks of it beyond the rules (none for background drivers).
    pub orders: ScenarioOrders,
    /// Where to stop short of a parked car it waits to pass (m ahead), set before each decision
    /// (`lane_change::pass_parked`).
    pub hold_short_m: Option<f64>,
    /// What the driver remembers between lane changes of its own choosing (overtaking).
    pub lane_changes: LaneChangeMemory,
}

/// A driver's memory for overtaking (`lane_change::overtake_slow`): whom it has been stuck
/// behind and since when, when it may next change lanes, and whether it moves back to the
/// right once past.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LaneChangeMemory {
    /// The slow road user ahead and since when the driver has followed it (s).
    pub slow_lead: Option<(usize, f64)>,
    /// No lane change of its own before this time (s): one settles before the next.
    pub next_change_s: f64,
    /// It overtook on the left and moves back right when there is room.
    pub keep_right: bool,
}

/// Something on or near a driver's path.
#[derive(Debug, Clone, Copy)]
pub struct Obstacle {
    /// Position.
    pub at: [f64; 2],
    /// Speed along its heading (m/s).
    pub speed_mps: f64,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Radius of its footprint (m).
    pub radius_m: f64,
    /// Who it is (actor index or [`EGO`]).
    pub who: usize,
}

impl Driver {
    /// The current lane.
    pub fn lane(&self) -> usize {
        self.route[0]
    }

    /// Extends the route so it covers at least `ahead_m` past the current position.
    pub fn extend_route(&mut self, net: &Network, ahead_m: f64, rng: &mut ChaCha8Rng) {
        let mut covered = net.lanes[self.lane()].path.length_m() - self.s_m;
        for &l in &self.route[1..] {
            covered += net.lanes[l].path.length_m();
        }
        while covered < ahead_m {
            let Some(&last) = self.route.last() else {
                return;
            };
            let succ = &net.lanes[last].successors;
            if succ.is_empty() {
                return;
            }
            // Bicycles prefer bike lanes; cars never take them.
            let allowed: Vec<usize> = succ
                .iter()
                .copied()
                .filter(|&l| {
                    let next = &net.lanes[l];
                    let target = next
                        .successors
                        .first()
                        .map_or(next.kind, |&t| net.lanes[t].kind);
                    !matches!(
                        (self.bicycle, next.kind, target),
                        (false, LaneKind::Bike, _) | (false, LaneKind::Connector, LaneKind::Bike)
                    )
                })
                .collect();
            let pick_from = if allowed.is_empty() {
                succ.clone()
            } else {
                allowed
            };
            let bike_first: Vec<usize> = pick_from
                .iter()
                .copied()
                .filter(|&l| {
                    let next = &net.lanes[l];
                    next.kind == LaneKind::Bike
                        || next
                            .successors
                            .first()
                            .is_some_and(|&t| net.lanes[t].kind == LaneKind::Bike)
                })
                .collect();
            let options = if self.bicycle && !bike_first.is_empty() {
                bike_first
            } else {
                pick_from
            };
            let next = options[rng.random_range(0..options.len())];
            covered += net.lanes[next].path.length_m();
            self.route.push(next);
        }
    }

    /// Position and heading.
    pub fn pose(&self, net: &Network) -> ([f64; 2], f64) {
        let path = &net.lanes[self.lane()].path;
        let p = path.point_at(self.s_m);
        let q = path.point_at(self.s_m + 0.5);
        let h = if (q[0] - p[0]).abs() + (q[1] - p[1]).abs() > 1e-6 {
            (q[1] - p[1]).atan2(q[0] - p[0])
        } else {
            let r = path.point_at(self.s_m - 0.5);
            (p[1] - r[1]).atan2(p[0] - r[0])
        };
        match self.orders.pull_out {
            Some(out) => {
                let (offset, slope) = out.offset_at(self.s_m);
                let at = v2::add(p, v2::scale(v2::right([h.cos(), h.sin()]), offset));
                (at, h - slope.atan())
            }
            None => (p, h),
        }
    }

    /// Points ahead along the route every `step_m` up to `ahead_m`, with their distance.
    pub fn path_ahead(&self, net: &Network, ahead_m: f64, step_m: f64) -> Vec<(f64, [f64; 2])> {
        let mut out = Vec::new();
        let mut offset = -self.s_m;
        let mut d = step_m;
        for &l in &self.route {
            let path = &net.lanes[l].path;
            let len = path.length_m();
            let mut along = path.cursor();
            while d <= ahead_m && d - offset <= len + 1e-9 {
                out.push((d, along.point_at(d - offset)));
                d += step_m;
            }
            offset += len;
            if d > ahead_m {
                break;
            }
        }
        out
    }

    /// Distance from the driver to the end of route lane `k` (m).
    pub fn distance_to_end_of(&self, net: &Network, k: usize) -> f64 {
        let mut d = -self.s_m;
        for &l in &self.route[..=k.min(self.route.len() - 1)] {
            d += net.lanes[l].path.length_m();
        }
        d
    }
}

/// What the world tells a driver about signals and occupancy.
pub trait TrafficView {
    /// State of a signal approach.
    fn light(&self, signal: usize, approach: usize) -> LightState;
    /// Whether connector `lane` may be reserved by `who` (no conflicting connector occupied or
    /// reserved by someone else).
    fn junction_free(&self, lane: usize, who: usize) -> bool;
    /// Whether a pedestrian is on crosswalk `crosswalk`.
    fn crosswalk_busy(&self, crosswalk: usize) -> bool;
    /// Whether the ego is in a junction it entered against the signal or a stop sign.
    fn ego_violating(&self) -> bool;
    /// Whether a driver that stopped at its all-way stop line at `arrived_s`, about to take
    /// `connector`, must leave the ego its turn at `t_s` (`EgoConduct::has_turn_before`).
    fn ego_has_turn(&self, connector: usize, arrived_s: f64, t_s: f64) -> bool;
    /// Whether actor `who` is parked (stands for good: a car left in a lane is passed).
    fn parked(&self, who: usize) -> bool;
}

/// The gap (distance, speed) to the nearest obstacle on the path ahead, if any.
pub fn nearest_on_path<'a>(
    driver: &Driver,
    path: &[(f64, [f64; 2])],
    obstacles: impl IntoIterator<Item = &'a Obstacle>,
    me: usize,
    my_heading: f64,
) -> Option<(f64, f64)> {
    nearest_obstacle_on_path(driver, path, obstacles, me, my_heading).map(|(g, v, _)| (g, v))
}

/// The gap (distance, speed) to the nearest obstacle on the path ahead and who it is, if any.
pub fn nearest_obstacle_on_path<'a>(
    driver: &Driver,
    path: &[(f64, [f64; 2])],
    obstacles: impl IntoIterator<Item = &'a Obstacle>,
    me: usize,
    my_heading: f64,
) -> Option<(f64, f64, usize)> {
    let reach = path.last().map_or(0.0, |p| p.0) + 5.0;
    let &(_, first) = path.first()?;
    // The box around the path's points: an obstacle farther than its lateral reach outside
    // it cannot come within that reach of any point (most obstacles, every tick), so the
    // points are not walked for it. The margin keeps rounding from ever deciding it.
    let (lo, hi) = path.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), &(_, p)| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    );
    let mut best: Option<(f64, f64, usize)> = None;
    for o in obstacles {
        if o.who == me {
            continue;
        }
        if (o.at[0] - first[0]).abs() > reach || (o.at[1] - first[1]).abs() > reach {
            continue;
        }
        let lateral = driver.width_m / 2.0 + o.radius_m + 0.6;
        let outside = lateral + 1e-6;
        if o.at[0] < lo[0] - outside
            || o.at[0] > hi[0] + outside
            || o.at[1] < lo[1] - outside
            || o.at[1] > hi[1] + outside
        {
            continue;
        }
        for &(d, p) in path {
            let dist = ((o.at[0] - p[0]).powi(2) + (o.at[1] - p[1]).powi(2)).sqrt();
            if dist < lateral {
                let gap = d - driver.length_m / 2.0 - o.radius_m;
                let along = o.speed_mps * (o.heading_rad - my_heading).cos();
                if best.is_none_or(|b| gap < b.0) {
                    best = Some((gap, along.max(0.0), o.who));
                }
                break;
            }
        }
    }
    best
}

/// One decision for a driver: route, reservations, stop-sign progress and acceleration.
pub fn decide(
    driver: &mut Driver,
    me: usize,
    net: &Network,
    view: &dyn TrafficView,
    obstacles: &[Obstacle],
    t_s: f64,
    rng: &mut ChaCha8Rng,
) {
    driver.extend_route(net, 90.0, rng);
    let (_, heading) = driver.pose(net);
    let lane = &net.lanes[driver.lane()];
    let v0 = driver
        .speed_cap_mps
        .unwrap_or(lane.speed_limit_mps * driver.idm.speed_factor);
    let path = driver.path_ahead(net, 50.0, 2.0);
    let others = obstacles.iter().filter(|o| o.who != EGO);
    let mut gap = nearest_on_path(driver, &path, others, me, heading);
    let runs_controls = driver.orders.runs_controls;
    if let Some(g) = ego_gap(
        driver,
        &path,
        obstacles,
        me,
        heading,
        view.ego_violating() || runs_controls,
        t_s,
    ) && gap.is_none_or(|(d, _)| g.0 < d)
    {
        gap = Some(g);
    }
    let mut consider = |g: f64| {
        if gap.is_none_or(|(d, _)| g < d) {
            gap = Some((g, 0.0));
        }
    };
    if let Some(h) = driver.hold_short_m {
        consider(h);
    }
    let v = driver.speed_mps;
    // Yield to pedestrians on crosswalks ahead: wait before the crosswalk.
    let mut offset = -driver.s_m;
    for &l in &driver.route {
        for &(cw, s_near) in &net.lanes[l].crosswalks {
            let d = offset + s_near;
            if d > -1.0 && d < 45.0 && view.crosswalk_busy(cw) {
                consider(d - driver.length_m / 2.0 + driver.idm.min_gap_m - 0.5);
            }
        }
        offset += net.lanes[l].path.length_m();
        if offset > 45.0 {
            break;
        }
    }
    // Controls at the end of the lanes ahead, and junction entry (not for a driver that runs
    // them).
    let controls_ahead = if runs_controls {
        0
    } else {
        driver.route.len().saturating_sub(1)
    };
    for k in 0..controls_ahead {
        let l = &net.lanes[driver.route[k]];
        if l.kind == LaneKind::Connector {
            continue;
        }
        let to_end = driver.distance_to_end_of(net, k);
        if to_end > 60.0 {
            break;
        }
        let stop_line = to_end - (l.path.length_m() - l.stop_line_s_m.unwrap_or(l.path.length_m()));
        let stop_gap = stop_line - driver.length_m / 2.0;
        let mut blocked = false;
        match l.end_control {
            EndControl::Signal { signal, approach } => match view.light(signal, approach) {
                LightState::Red => blocked = true,
                LightState::Yellow => blocked = stop_gap > v * v / (2.0 * 3.5),
                LightState::Green => {}
            },
            EndControl::Stop { .. } if k == 0 => match driver.stop {
                StopProgress::Approaching => {
                    if stop_gap < 1.0 && v < 0.15 {
                        driver.stop = StopProgress::Waiting { since_s: t_s };
                    }
                    blocked = true;
                }
                StopProgress::Waiting { since_s } => {
                    if t_s - since_s >= 1.0 {
                        driver.stop = StopProgress::Done { arrived_s: since_s };
                    }
                    blocked = true;
                }
                StopProgress::Done { .. } => {}
            },
            EndControl::Stop { .. } => blocked = true,
            EndControl::None => {}
        }
        // The junction connector after this lane needs a reservation.
        let connector = driver.route[k + 1];
        if !blocked
            && net.lanes[connector].kind == LaneKind::Connector
            && driver.reservation != Some(connector)
        {
            let near = to_end < v * v / (2.0 * driver.idm.decel_mps2) + 8.0;
            if near {
                let ego_first = match (k, l.end_control, driver.stop) {
                    (0, EndControl::Stop { .. }, StopProgress::Done { arrived_s }) => {
                        view.ego_has_turn(connector, arrived_s, t_s)
                    }
                    _ => false,
                };
                if !ego_first && view.junction_free(connector, me) {
                    driver.reservation = Some(connector);
                } else {
                    blocked = true;
                }
            }
        }
        if blocked {
            // A line is a virtual obstacle the standstill gap beyond it, so the car stops on it.
            let at = if l.stop_line_s_m.is_some() {
                stop_gap
            } else {
                to_end - driver.length_m / 2.0
            };
            consider(at + driver.idm.min_gap_m - 0.3);
            break;
        }
        if net.lanes[connector].kind == LaneKind::Connector && driver.reservation != Some(connector)
        {
            // Not yet reserved and not yet near: look no further than this junction.
            break;
        }
    }
    let max_brake = MAX_BRAKE_MPS2[usize::from(driver.bicycle)];
    driver.accel_mps2 = driver
        .idm
        .accel(v, v0, gap)
        .clamp(-max_brake, driver.idm.accel_mps2);
    emergency_stop(driver, max_brake, t_s);
}

/// Carries out an ordered emergency stop: full braking to a standstill, standing for its hold,
/// then driving on as before without the scenario's speed cap.
fn emergency_stop(driver: &mut Driver, max_brake: f64, t_s: f64) {
    let Some(stop) = driver.orders.emergency_stop.as_mut() else {
        return;
    };
    if driver.speed_mps > 0.05 && stop.stood_since_s.is_none() {
        driver.accel_mps2 = -max_brake;
        return;
    }
    let since = *stop.stood_since_s.get_or_insert(t_s);
    if t_s - since < stop.hold_s {
        driver.accel_mps2 = -max_brake;
    } else {
        driver.orders.emergency_stop = None;
        driver.speed_cap_mps = None;
    }
}

/// The gap to the ego on the driver's path, as the driver perceives it: at once, unless the ego
/// entered its junction against the signal or sign (`violating`) and cuts across the driver's
/// path rather than driving ahead in its direction; then only after `REACTION_S`.
fn ego_gap(
    driver: &mut Driver,
    path: &[(f64, [f64; 2])],
    obstacles: &[Obstacle],
    me: usize,
    heading: f64,
    violating: bool,
    t_s: f64,
) -> Option<(f64, f64)> {
    let ego: Vec<&Obstacle> = obstacles.iter().filter(|o| o.who == EGO).collect();
    let Some(g) = nearest_on_path(driver, path, ego.iter().copied(), me, heading) else {
        driver.ego_cut_in_since_s = None;
        return None;
    };
    let following = ego
        .first()
        .is_some_and(|o| (o.heading_rad - heading).cos() > 0.85);
    if following || !violating {
        driver.ego_cut_in_since_s = None;
        return Some(g);
    }
    let since = *driver.ego_cut_in_since_s.get_or_insert(t_s);
    (t_s - since >= REACTION_S).then_some(g)
}

/// Moves a driver for `dt_s` at its chosen acceleration.
pub fn integrate(driver: &mut Driver, net: &Network, dt_s: f64) {
    driver.speed_mps = (driver.speed_mps + driver.accel_mps2 * dt_s).max(0.0);
    advance(driver, net, driver.speed_mps * dt_s);
}

/// Moves a driver `ds` along its route, switching lanes at their ends.
pub fn advance(driver: &mut Driver, net: &Network, ds: f64) {
    driver.s_m += ds;
    while driver.route.len() > 1 && driver.s_m > net.lanes[driver.lane()].path.length_m() {
        driver.s_m -= net.lanes[driver.lane()].path.length_m();
        let left = driver.route.remove(0);
        if net.lanes[left].kind == LaneKind::Connector && driver.reservation == Some(left) {
            driver.reservation = None;
        }
        if net.lanes[left].kind == LaneKind::Connector && driver.orders.runs_controls {
            // The junction it ran is behind it: from here on it drives as anyone else.
            driver.orders.runs_controls = false;
            driver.speed_cap_mps = None;
        }
        driver.stop = StopProgress::Approaching;
        driver.orders.pull_out = None;
    }
    if driver
        .orders
        .pull_out
        .is_some_and(|out| out.done(driver.s_m))
    {
        driver.orders.pull_out = None;
    }
    let len = net.lanes[driver.lane()].path.length_m();
    if driver.route.len() == 1 && driver.s_m > len {
        driver.s_m = len;
        driver.speed_mps = 0.0;
    }
}

#[cfg(test)]
#[path = "driver_tests.rs"]
mod tests;

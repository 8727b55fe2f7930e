//! What the NPC drivers make of the ego's conduct at junctions: whether it entered the junction
//! it is in against the signal (on red) or past a stop sign without stopping. Drivers with the
//! right of way expect others to obey the signals and signs; an ego that did not is reacted to
//! late (`driver::REACTION_S`), one that did is an obstacle like any other.
//!
//! The ego's approach is the driving lane nearest its position and heading; it enters the
//! junction when its front bumper passes the lane's stop line (a stop sign's line by more than
//! [`STOP_OVERRUN_M`]: a stand that far past it is the sign's stop, as the infraction monitor
//! counts it), and the verdict holds until it is on another lane before that lane's stop line
//! (the junction left behind).
//!
//! At an all-way stop the drivers also keep the order of arrival with the ego, as people do:
//! an ego that stood at its line before a driver reached its own has the turn
//! ([`EgoConduct::has_turn_before`]), for at most [`EGO_TURN_S`] while it stands and for as
//! long as it is crossing once it went. Without that, a driver that arrived later started at
//! the same moment as the ego and both stopped in the junction, each in the other's path.
//!
//! Where the ego comes on the priority road (no sign or signal on its approach) toward a
//! junction whose other approaches have stop signs, a driver at one of those signs accepts no
//! gap shorter than [`PRIORITY_GAP_S`] ([`EgoConduct::has_priority_over`]): it does not pull
//! out in front of the ego, as drivers leaving a stop sign give way to the main road. A driver
//! turning left across the ego's way straight on or right (both approaches uncontrolled, or
//! both on green) gives way to it the same way, as a left turn gives way to oncoming traffic.

use crate::town::network::{EndControl, LightState, Network, STOP_OVERRUN_M, Turn};
use crate::vehicle::{EgoState, FRONT_BUMPER_M};

/// Within this distance before the stop line a standstill counts as the stop a sign asks for (m),
/// as the infraction monitor counts it.
const STOP_ZONE_M: f64 = 8.0;
/// A standstill with the front this close to the line is the ego's arrival at an all-way stop
/// (m): first in its lane, not queued behind a car at the line.
const AT_LINE_M: f64 = 3.0;
/// How long after reaching its own line a driver leaves a standing ego the turn it has by
/// arriving first, before it goes anyway (s).
pub const EGO_TURN_S: f64 = 5.0;

/// The shortest gap a driver at a stop sign accepts before the ego on the priority road reaches
/// the junction (s).
pub const PRIORITY_GAP_S: f64 = 5.0;

/// The ego's conduct, tracked at the traffic's decision rate.
#[derive(Debug, Clone, Default)]
pub struct EgoConduct {
    /// The approach lane the ego is on or came from.
    approach: Option<usize>,
    /// Whether it stood still within `STOP_ZONE_M` before that lane's stop line.
    stood: bool,
    /// Since when it has stood with its front within `AT_LINE_M` of that line (s).
    at_line_since_s: Option<f64>,
    /// Whether its front has passed that lane's stop line.
    entered: bool,
    /// Whether it entered against the signal or sign.
    violating: bool,
    /// When it is driving toward that lane's stop line (above 1 m/s): the seconds until its
    /// front gets there.
    arrival_in_s: Option<f64>,
}

impl EgoConduct {
    /// Whether the ego is in (or entering) a junction it had no right to enter.
    pub fn violating(&self) -> bool {
        self.violating
    }

    /// Whether a driver that reached its stop line on the way to `connector` at `arrived_s`
    /// must leave the ego its turn at `t_s`: the ego stood at a line of the same all-way stop
    /// before that, on an approach whose paths cross `connector`'s, and it is either still
    /// standing there within [`EGO_TURN_S`] of the driver's arrival or already crossing.
    pub fn has_turn_before(
        &self,
        net: &Network,
        connector: usize,
        arrived_s: f64,
        t_s: f64,
    ) -> bool {
        let (Some(approach), Some(since)) = (self.approach, self.at_line_since_s) else {
            return false;
        };
        let (mine, theirs) = (&net.lanes[approach], &net.lanes[connector]);
        let same_stop = matches!(mine.end_control, EndControl::Stop { .. })
            && mine.node == theirs.node
            && !mine.successors.contains(&connector);
        // The cheap checks first: the conflict lists are searched only at the same stop.
        same_stop
            && since <= arrived_s
            && (self.entered || t_s - arrived_s < EGO_TURN_S)
            && mine
                .successors
                .iter()
                .any(|&c| net.lanes[c].conflicts.contains(&connector))
    }

    /// Whether a driver taking `connector` must let the ego pass first: the ego drives toward
    /// the same junction on an approach with no sign (and no red light), reaches its line within
    /// [`PRIORITY_GAP_S`], and one of its ways through crosses or joins `connector`; and either
    /// the driver leaves a stop sign (the ego is on the priority road), or the driver turns left
    /// across the ego's way straight on or right from an approach controlled like the ego's
    /// (both uncontrolled, or both on green): a left turn gives way to oncoming traffic. Never
    /// at a roundabout.
    pub fn has_priority_over(
        &self,
        net: &Network,
        connector: usize,
        lights: &[Vec<LightState>],
    ) -> bool {
        let (Some(approach), Some(arrival)) = (self.approach, self.arrival_in_s) else {
            return false;
        };
        let (mine, theirs) = (&net.lanes[approach], &net.lanes[connector]);
        // At a roundabout no approach has priority over another: whoever is on the ring has
        // (the ego there is kept clear of by `junction_free`).
        if arrival > PRIORITY_GAP_S || mine.node != theirs.node || net.is_roundabout(mine.node) {
            return false;
        }
        let green = |c: EndControl| match c {
            EndControl::Signal { signal, approach } => lights
                .get(signal)
                .and_then(|a| a.get(approach))
                .is_some_and(|s| *s == LightState::Green),
            EndControl::None | EndControl::Stop { .. } => false,
        };
        let Some(their_approach) = theirs.predecessors.first().map(|&l| &net.lanes[l]) else {
            return false;
        };
        let crosses = |c: usize| {
            net.lanes[c].conflicts.contains(&connector)
                || net.lanes[c].successors == theirs.successors
        };
        // A left turn gives way to the ego's ways straight on or right.
        let turning_across = || {
            theirs.turn == Some(Turn::Left)
                && mine
                    .successors
                    .iter()
                    .any(|&c| net.lanes[c].turn != Some(Turn::Left) && crosses(c))
        };
        match (mine.end_control, their_approach.end_control) {
            (EndControl::None, EndControl::Stop { .. }) => {
                mine.successors.iter().any(|&c| crosses(c))
            }
            (EndControl::None, EndControl::None) => turning_across(),
            (ours @ EndControl::Signal { .. }, other @ EndControl::Signal { .. }) => {
                green(ours) && green(other) && turning_across()
            }
            _ => false,
        }
    }

    /// Updates the verdict from the ego's state and the lights at `t_s`.
    pub fn update(&mut self, net: &Network, ego: &EgoState, lights: &[Vec<LightState>], t_s: f64) {
        let (s, c) = ego.yaw_rad.sin_cos();
        let front = [ego.x_m + c * FRONT_BUMPER_M, ego.y_m + s * FRONT_BUMPER_M];
        let Some((lane, proj)) =
            net.nearest_lane([ego.x_m, ego.y_m], Some(ego.yaw_rad), 2.2, false)
        else {
            // Off the driving lanes (inside a junction, on a connector): the verdict holds.
            return;
        };
        let l = &net.lanes[lane];
        let line = l.stop_line_s_m.unwrap_or_else(|| l.path.length_m());
        let front_s = l.path.project(front).map_or(proj.s_m, |p| p.s_m);
        if self.approach != Some(lane) {
            if front_s >= line {
                // Past this lane's line already (a lane that starts inside the junction's
                // clearance): keep the verdict of the lane it came from.
                return;
            }
            *self = Self {
                approach: Some(lane),
                ..Self::default()
            };
        }
        self.arrival_in_s =
            (front_s < line && ego.speed_mps > 1.0).then(|| (line - front_s) / ego.speed_mps);
        // A stop sign's stop may end with the front a little past the line (the monitor's
        // rule); a signal's line is the line.
        let overrun = match l.end_control {
            EndControl::Stop { .. } => STOP_OVERRUN_M,
            EndControl::Signal { .. } | EndControl::None => 0.0,
        };
        if front_s < line + overrun {
            if line - front_s <= STOP_ZONE_M && ego.speed_mps.abs() < 0.1 {
                self.stood = true;
                if line - front_s <= AT_LINE_M {
                    self.at_line_since_s.get_or_insert(t_s);
                }
            }
            self.entered = false;
            self.violating = false;
            return;
        }
        if !self.entered {
            self.entered = true;
            self.violating = match l.end_control {
                EndControl::Signal { signal, approach } => lights
                    .get(signal)
                    .and_then(|a| a.get(approach))
                    .is_some_and(|s| *s == LightState::Red),
                EndControl::Stop { .. } => !self.stood,
                EndControl::None => false,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::town::Town;

    /// The first driving lane of `town` that ends in a control `pick` accepts, with its line.
    fn lane_ending_in(town: &Town, pick: impl Fn(&EndControl) -> bool) -> (usize, f64) {
        town.network
            .lanes
            .iter()
            .find_map(|l| {
                let line = l.stop_line_s_m?;
                (pick(&l.end_control) && line > 20.0).then_some((l.id, line))
            })
            .expect("a lane with that control")
    }

    /// The ego with its front bumper `to_line_m` before the lane's stop line, at `speed_mps`.
    fn ego_on(town: &Town, lane: usize, line: f64, to_line_m: f64, speed_mps: f64) -> EgoState {
        let path = &town.network.lanes[lane].path;
        let s = line - to_line_m - FRONT_BUMPER_M;
        let a = path.point_at(s);
        let b = path.point_at(s + 0.5);
        EgoState {
            x_m: a[0],
            y_m: a[1],
            yaw_rad: (b[1] - a[1]).atan2(b[0] - a[0]),
            speed_mps,
            ..EgoState::default()
        }
    }

    fn lights(town: &Town, state: LightState) -> Vec<Vec<LightState>> {
        town.network
            .signals
            .iter()
            .map(|p| vec![state; p.approaches.len()])
            .collect()
    }

    #[test]
    fn entering_on_red_is_a_violation_on_green_it_is_not() {
        let town = Town::load("downtown").expect("built-in town");
        let (lane, line) = lane_ending_in(&town, |c| matches!(c, EndControl::Signal { .. }));
        for (state, violating) in [(LightState::Red, true), (LightState::Green, false)] {
            let mut conduct = EgoConduct::default();
            let lights = lights(&town, state);
            for to_line in [10.0, 5.0, 1.0, -0.5, -1.5] {
                conduct.update(
                    &town.network,
                    &ego_on(&town, lane, line, to_line, 8.0),
                    &lights,
                    0.0,
                );
                assert!(!conduct.violating() || to_line < 0.0, "before the line");
            }
            assert_eq!(conduct.violating(), violating, "{state:?}");
        }
    }

    #[test]
    fn a_stop_sign_is_obeyed_only_by_standing_before_the_line() {
        let town = Town::load("suburb").expect("built-in town");
        let (lane, line) = lane_ending_in(&town, |c| matches!(c, EndControl::Stop { .. }));
        let lights = lights(&town, LightState::Green);
        // Where the front stood (m before the line; negative past it), if it stood, and the
        // verdict once it drives on into the junction. A stand up to `STOP_OVERRUN_M` past the
        // line is the sign's stop, as the infraction monitor counts it.
        for (stood_at, violating) in [(None, true), (Some(1.0), false), (Some(-0.6), false)] {
            let mut conduct = EgoConduct::default();
            for to_line in [12.0, 6.0, 1.0, -0.3] {
                conduct.update(
                    &town.network,
                    &ego_on(&town, lane, line, to_line, 5.0),
                    &lights,
                    0.0,
                );
            }
            if let Some(at) = stood_at {
                conduct.update(
                    &town.network,
                    &ego_on(&town, lane, line, at, 0.0),
                    &lights,
                    0.0,
                );
                assert!(!conduct.violating(), "standing at {at} m");
            }
            conduct.update(
                &town.network,
                &ego_on(&town, lane, line, -(STOP_OVERRUN_M + 0.5), 3.0),
                &lights,
                0.0,
            );
            assert_eq!(conduct.violating(), violating, "stood at: {stood_at:?}");
        }
    }

    /// A stop-controlled approach of `town` and, at the same junction, another stop-controlled
    /// approach with a connector that crosses one of the first one's: (approach, its stop
    /// line, the other approach, the crossing connector).
    fn all_way_pair(town: &Town) -> (usize, f64, usize, usize) {
        let net = &town.network;
        let stop = |l: &crate::town::network::Lane| {
            matches!(l.end_control, EndControl::Stop { .. }) && l.stop_line_s_m.is_some()
        };
        for a in net
            .lanes
            .iter()
            .filter(|l| stop(l) && l.path.length_m() > 40.0)
        {
            for b in net
                .lanes
                .iter()
                .filter(|b| b.id != a.id && b.node == a.node && stop(b))
            {
                for &c in &b.successors {
                    if a.successors
                        .iter()
                        .any(|&m| net.lanes[m].conflicts.contains(&c))
                    {
                        return (a.id, a.stop_line_s_m.unwrap_or_default(), b.id, c);
                    }
                }
            }
        }
        panic!("no all-way stop");
    }

    #[test]
    fn an_ego_first_at_an_all_way_stop_has_the_turn_while_it_stands_and_while_it_crosses() {
        let town = Town::load("suburb").expect("built-in town");
        let net = &town.network;
        let (lane, line, _, crossing) = all_way_pair(&town);
        let lights = lights(&town, LightState::Green);
        let mut conduct = EgoConduct::default();
        conduct.update(net, &ego_on(&town, lane, line, 12.0, 6.0), &lights, 8.0);
        conduct.update(net, &ego_on(&town, lane, line, 1.0, 0.0), &lights, 10.0);
        assert!(
            !conduct.has_turn_before(net, crossing, 9.0, 11.0),
            "the driver was there first"
        );
        assert!(conduct.has_turn_before(net, crossing, 12.0, 13.0));
        assert!(conduct.has_turn_before(net, crossing, 12.0, 12.0 + EGO_TURN_S - 0.1));
        assert!(
            !conduct.has_turn_before(net, crossing, 12.0, 12.0 + EGO_TURN_S),
            "a standing ego has the turn for {EGO_TURN_S} s only"
        );
        let own = net.lanes[lane].successors[0];
        assert!(
            !conduct.has_turn_before(net, own, 12.0, 13.0),
            "a driver ahead in the ego's own lane"
        );
        let past_the_line = -(STOP_OVERRUN_M + 0.5);
        conduct.update(
            net,
            &ego_on(&town, lane, line, past_the_line, 3.0),
            &lights,
            20.0,
        );
        assert!(
            conduct.has_turn_before(net, crossing, 12.0, 40.0),
            "crossing, it keeps the turn"
        );
    }

    #[test]
    fn an_ego_queued_behind_the_line_has_no_turn() {
        let town = Town::load("suburb").expect("built-in town");
        let net = &town.network;
        let (lane, line, _, crossing) = all_way_pair(&town);
        let lights = lights(&town, LightState::Green);
        let mut conduct = EgoConduct::default();
        conduct.update(net, &ego_on(&town, lane, line, 6.0, 0.0), &lights, 10.0);
        assert!(!conduct.has_turn_before(net, crossing, 12.0, 13.0));
    }

    /// In the town: a driver that reaches its line of an all-way stop after the ego stood at
    /// its own waits the ego's turn out, then goes although the ego does not.
    #[test]
    fn a_driver_arriving_after_the_ego_leaves_it_the_turn() {
        use crate::traffic::{Density, Motion, driver::StopProgress, test_rig};
        use crate::vehicle::Action;
        let mut rig = test_rig::built_in("suburb", 3);
        let (lane, line, other, crossing) = all_way_pair(&rig.town);
        let (at, _) = rig.park_ego(lane, line - 0.5 - FRONT_BUMPER_M);
        let mut traffic = rig.traffic(Density::Low, 3, at);
        let len = rig.town.network.lanes[other].path.length_m();
        let car = test_rig::send_car(&mut traffic, other, (len - 25.0).max(0.0), 6.0);
        for (i, a) in traffic.actors.iter_mut().enumerate() {
            match &mut a.motion {
                Motion::Drive(d) if i == car => d.route.push(crossing),
                Motion::Drive(_) | Motion::Walk(_) => a.motion = Motion::Inactive,
                _ => {}
            }
        }
        let mut sim = rig.sim;
        let (mut arrived, mut entered) = (None, None);
        while sim.time_s() < 20.0 && entered.is_none() {
            let ego = sim.ego_state();
            traffic.step(&mut sim, &ego);
            sim.step(Action::FULL_BRAKE).expect("physics");
            let Motion::Drive(d) = &traffic.actors[car].motion else {
                panic!("the car left the world");
            };
            if let StopProgress::Waiting { since_s } = d.stop {
                arrived.get_or_insert(since_s);
            }
            if d.reservation == Some(crossing) {
                entered = Some(sim.time_s());
            }
        }
        let arrived = arrived.expect("the car stopped at its line");
        let entered = entered.expect("the car took the junction in the end");
        // Before, it took the junction 1 s after stopping: at the moment an ego would go.
        assert!(
            entered - arrived >= EGO_TURN_S - 0.1,
            "it took the junction {:.2} s after stopping",
            entered - arrived
        );
        assert!(entered - arrived < EGO_TURN_S + 1.0);
    }

    #[test]
    fn a_driver_at_a_stop_sign_lets_the_ego_on_the_priority_road_pass() {
        let town = Town::load("arterial").expect("built-in town");
        let net = &town.network;
        // A side-street stop, a priority approach to the same junction, and a way out of the
        // stop that crosses the priority approach's ways through.
        let (priority, connector) = net
            .lanes
            .iter()
            .filter(|l| matches!(l.end_control, EndControl::Stop { .. }))
            .find_map(|stop| {
                net.lanes.iter().find_map(|p| {
                    let main = p.kind == crate::town::LaneKind::Driving
                        && p.end_control == EndControl::None
                        && p.node == stop.node
                        && p.path.length_m() > 80.0;
                    let c = stop.successors.iter().copied().find(|&c| {
                        p.successors
                            .iter()
                            .any(|&m| net.lanes[m].conflicts.contains(&c))
                    })?;
                    main.then_some((p.id, c))
                })
            })
            .expect("a two-way stop");
        let end = net.lanes[priority].path.length_m();
        let lights = lights(&town, LightState::Green);
        let verdict = |to_line: f64, speed: f64| {
            let mut conduct = EgoConduct::default();
            let ego = ego_on(&town, priority, end, to_line, speed);
            conduct.update(net, &ego, &lights, 0.0);
            conduct.has_priority_over(net, connector, &lights)
        };
        assert!(verdict(40.0, 12.0), "3.3 s away at 12 m/s: wait");
        assert!(!verdict(70.0, 12.0), "5.8 s away: go");
        assert!(!verdict(10.0, 0.0), "the ego standing: go");
    }

    /// At a junction of `town` whose approaches `pick` accepts: an approach lane for the ego and
    /// a left-turn connector from the oncoming approach that crosses the ego's way straight on.
    fn oncoming_left_turn(town: &Town, pick: impl Fn(&EndControl) -> bool) -> (usize, usize) {
        let net = &town.network;
        net.lanes
            .iter()
            .filter(|l| l.kind == crate::town::LaneKind::Driving && pick(&l.end_control))
            .filter(|l| l.path.length_m() > 80.0)
            .find_map(|mine| {
                let straight = mine
                    .successors
                    .iter()
                    .copied()
                    .find(|&c| net.lanes[c].turn == Some(Turn::Straight))?;
                let left = net.lanes.iter().find(|c| {
                    c.turn == Some(Turn::Left)
                        && c.node == mine.node
                        && net.lanes[straight].conflicts.contains(&c.id)
                        && c.predecessors
                            .first()
                            .is_some_and(|&p| pick(&net.lanes[p].end_control))
                })?;
                Some((mine.id, left.id))
            })
            .expect("an oncoming left turn")
    }

    #[test]
    fn a_driver_turning_left_gives_way_to_the_oncoming_ego() {
        // Uncontrolled: hillside's ring road at its T-junctions.
        let town = Town::load("hillside").expect("built-in town");
        let (mine, left) = oncoming_left_turn(&town, |c| *c == EndControl::None);
        let end = town.network.lanes[mine].path.length_m();
        let green = lights(&town, LightState::Green);
        let verdict = |to_line: f64, speed: f64| {
            let mut conduct = EgoConduct::default();
            let ego = ego_on(&town, mine, end, to_line, speed);
            conduct.update(&town.network, &ego, &green, 0.0);
            conduct.has_priority_over(&town.network, left, &green)
        };
        assert!(verdict(30.0, 11.0), "2.7 s away: wait");
        assert!(!verdict(80.0, 11.0), "7.3 s away: go");
        assert!(!verdict(10.0, 0.0), "the ego standing: go");

        // Signalised: only when both have green.
        let town = Town::load("downtown").expect("built-in town");
        let (mine, left) = oncoming_left_turn(&town, |c| matches!(c, EndControl::Signal { .. }));
        let line = town.network.lanes[mine]
            .stop_line_s_m
            .expect("a signal's line");
        let red = lights(&town, LightState::Red);
        let at = |l: &[Vec<LightState>]| {
            let mut conduct = EgoConduct::default();
            conduct.update(
                &town.network,
                &ego_on(&town, mine, line, 30.0, 11.0),
                l,
                0.0,
            );
            conduct.has_priority_over(&town.network, left, l)
        };
        assert!(at(&lights(&town, LightState::Green)), "both green: wait");
        assert!(!at(&red), "red for both: the signal decides");
    }
}

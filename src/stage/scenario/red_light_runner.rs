//! `red_light_runner`: at the first signalised junction after the scenario's distance where a
//! crossing road runs straight across the route in another phase, when the ego drives toward
//! it (above 3 m/s) [`LEAD_S`] from the junction at its speed, the ego's phase is given green
//! for [`HOLD_S`] and then yellow, the others red until then, and a car on the crossing road
//! drives straight through its red at [`SPEED_MPS`], placed so that it reaches the ego's path
//! as the ego does (CARLA's
//! `OppositeVehicleRunningRedLight`). The runner expects no one across its path: it reacts to
//! the ego only after the drivers' reaction time and brakes no harder than they do. Past the
//! junction it drives on as any other driver.

use super::{Fired, Item, Moment};
use crate::route::RouteJunction;
use crate::town::network::{EndControl, LightState, Network, v2};
use crate::traffic::{Motion, ScenarioOrders, SignalOverride, Traffic};

/// The runner's speed (m/s, about 32 km/h).
const SPEED_MPS: f64 = 9.0;
/// How long before the ego reaches the junction the runner is sent (s).
const LEAD_S: f64 = 6.0;
/// How long the ego's green and the crossing red are held (s).
const HOLD_S: f64 = 20.0;

/// Sends the runner when the ego is close enough; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<Fired> {
    // An ego standing at the line (at a red, in a queue) gives no time to meet it by: wait
    // until it moves. Checked first: this runs at every physics step until it fires.
    let ego_speed = m.ego_speed_mps;
    if ego_speed < 3.0 {
        return None;
    }
    let net = &m.town.network;
    let j = m.route.staging_junction(item.kind, item.at_m, net)?;
    let to_junction = j.s_m - m.progress_m;
    if to_junction > ego_speed * LEAD_S {
        return None;
    }
    let &car = item.vehicles.first()?;
    // A crossing path with nobody on its approach to stop the runner short of the junction.
    let (connector, cross_s, ego_s) = net
        .red_crossings(j.connector)
        .into_iter()
        .filter(|&c| !approach_taken(traffic, net.lanes[c].predecessors[0]))
        .find_map(|c| crossing_point(net, &j, c).map(|(a, b)| (c, a, b)))?;
    let incoming = net.lanes[connector].predecessors[0];
    let ego_time = (to_junction + ego_s) / ego_speed;
    let incoming_len = net.lanes[incoming].path.length_m();
    let s0 = (incoming_len - (SPEED_MPS * ego_time - cross_s)).clamp(0.0, incoming_len);
    let mut driver = traffic.new_driver(
        car,
        vec![incoming, connector],
        s0,
        SPEED_MPS,
        Some(SPEED_MPS),
    );
    driver.orders = ScenarioOrders {
        runs_controls: true,
        ..ScenarioOrders::default()
    };
    traffic.activate(car, Motion::Drive(driver));
    hold_the_ego_green(net, &j, m.t_s, traffic);
    Some(Fired::new(
        format!(
            "a car runs its red across the ego's path at {}",
            net.nodes[j.node].spec.id
        ),
        &[car],
    ))
}

/// Whether a driver is on `lane` (it would hold the runner up at its red).
fn approach_taken(traffic: &Traffic, lane: usize) -> bool {
    traffic
        .actors
        .iter()
        .any(|a| matches!(&a.motion, Motion::Drive(d) if d.lane() == lane))
}

/// Where the runner's connector `c` crosses the ego's connector: the arc lengths along each
/// (the runner's, the ego's) of their closest points, if they come within a car's width.
fn crossing_point(net: &Network, j: &RouteJunction, c: usize) -> Option<(f64, f64)> {
    let theirs = &net.lanes[c].path;
    let ours = &net.lanes[j.connector].path;
    let mut best: Option<(f64, f64, f64)> = None;
    let step = 0.5;
    let mut a = 0.0;
    while a <= theirs.length_m() {
        let p = theirs.point_at(a);
        let mut b = 0.0;
        while b <= ours.length_m() {
            let d = v2::dist(p, ours.point_at(b));
            if best.is_none_or(|(bd, _, _)| d < bd) {
                best = Some((d, a, b));
            }
            b += step;
        }
        a += step;
    }
    best.filter(|(d, _, _)| *d < 2.0).map(|(_, a, b)| (a, b))
}

/// Gives the ego's phase green for [`HOLD_S`] from `t_s` and then yellow, and every other
/// approach red until the yellow and the all-red after it are over; then the plan resumes.
fn hold_the_ego_green(net: &Network, j: &RouteJunction, t_s: f64, traffic: &mut Traffic) {
    let EndControl::Signal { signal, approach } = net.lanes[j.incoming_lane].end_control else {
        return;
    };
    let plan = &net.signals[signal];
    let phase = plan.phase_of[approach];
    let (yellow, all_red) = (plan.timing.yellow_s, plan.timing.all_red_s);
    for a in 0..plan.approaches.len() {
        let spans = if plan.phase_of[a] == phase {
            vec![
                (LightState::Green, 0.0, HOLD_S),
                (LightState::Yellow, HOLD_S, yellow),
                (LightState::Red, HOLD_S + yellow, all_red),
            ]
        } else {
            vec![(LightState::Red, 0.0, HOLD_S + yellow + all_red)]
        };
        for (state, from, duration_s) in spans {
            traffic.override_signal(SignalOverride {
                signal,
                approach: a,
                state,
                from_s: t_s + from,
                duration_s,
            });
        }
    }
}

//! `red_light`: at the first signalised junction after the scenario's distance, the ego's signal
//! goes yellow for 2 s then red for 26 s when the ego is 70 m away (the crossing approaches go
//! green).

use super::{Item, Moment};
use crate::town::network::{EndControl, LightState};
use crate::traffic::{SignalOverride, Traffic};

/// Turns the signal when the ego is 70 m away; what happened, if it did.
pub(super) fn trigger(item: &Item, m: &Moment<'_>, traffic: &mut Traffic) -> Option<String> {
    let (route, progress_m, t_s) = (m.route, m.progress_m, m.t_s);
    let net = &m.town.network;
    let j = route.staging_junction(item.kind, item.at_m, net)?;
    let EndControl::Signal { signal, approach } = net.lanes[j.incoming_lane].end_control else {
        return None;
    };
    if j.s_m - progress_m <= 70.0 {
        let plan = &net.signals[signal];
        let phase = plan.phase_of[approach];
        for a in 0..plan.approaches.len() {
            if plan.phase_of[a] == phase {
                traffic.override_signal(SignalOverride {
                    signal,
                    approach: a,
                    state: LightState::Yellow,
                    from_s: t_s,
                    duration_s: 2.0,
                });
                traffic.override_signal(SignalOverride {
                    signal,
                    approach: a,
                    state: LightState::Red,
                    from_s: t_s + 2.0,
                    duration_s: 26.0,
                });
            } else {
                traffic.override_signal(SignalOverride {
                    signal,
                    approach: a,
                    state: LightState::Red,
                    from_s: t_s,
                    duration_s: 5.0,
                });
                traffic.override_signal(SignalOverride {
                    signal,
                    approach: a,
                    state: LightState::Green,
                    from_s: t_s + 5.0,
                    duration_s: 20.0,
                });
                traffic.override_signal(SignalOverride {
                    signal,
                    approach: a,
                    state: LightState::Red,
                    from_s: t_s + 25.0,
                    duration_s: 3.0,
                });
            }
        }
        return Some(format!(
            "the ego's signal at {} turns red",
            net.nodes[j.node].spec.id
        ));
    }

    None
}

//! `slow_lead_vehicle`: a vehicle drives the route ahead of the ego from the scenario's distance
//! at 3.5 m/s, from the start of the episode.

use super::{Fired, Item, piece_at};
use crate::route::Route;
use crate::town::Town;
use crate::traffic::{Motion, Traffic};

/// Starts the lead vehicle on the route's lanes (lane changes left out: NPCs make them only
/// round a parked car); what happened, if there was one to start.
pub(super) fn setup(
    item: &Item,
    route: &Route,
    town: &Town,
    traffic: &mut Traffic,
) -> Option<Fired> {
    let &lead = item.vehicles.first()?;
    let (k, _, s0) = piece_at(route, item.at_m);
    let driver = traffic.new_driver(lead, route_lanes(route, town, k), s0, 3.5, Some(3.5));
    traffic.activate(lead, Motion::Drive(driver));
    Some(Fired::new(
        format!("a slow lead vehicle starts at {:.0} m", item.at_m),
        &[lead],
    ))
}

/// The route's lanes from piece `k` on that a driver can follow without changing lanes (NPCs
/// change lanes only round a parked car): each one a successor of the last.
pub(super) fn route_lanes(route: &Route, town: &Town, k: usize) -> Vec<usize> {
    let mut seq: Vec<usize> = Vec::new();
    for p in &route.plan.pieces[k..] {
        if seq
            .last()
            .is_none_or(|&last| town.network.lanes[last].successors.contains(&p.lane))
        {
            seq.push(p.lane);
        }
    }
    seq
}

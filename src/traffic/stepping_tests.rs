//! A scripted actor that runs into the ego stops against it: the contact is made (and so
//! scored), and the car is not pushed aside.

use std::sync::Arc;

use crate::kinds::ObjectClass;
use crate::kinds::atmosphere::Atmosphere;
use crate::sim::Simulation;
use crate::town::Town;
use crate::town::network::LaneKind;
use crate::traffic::{Density, Motion, Traffic};
use crate::vehicle::Action;

#[test]
fn a_scripted_cyclist_that_hits_the_ego_stops_and_does_not_shove_it() {
    let town = Arc::new(Town::load("arterial").expect("built-in town"));
    let pool = Density::Low.pool(&town);
    let model = town
        .compile(&Atmosphere::default(), pool, 1)
        .load()
        .expect("model");
    let mut sim = Simulation::new(model, 0.9).expect("simulation");
    let net = &town.network;
    let lane = net
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Driving && l.path.length_m() > 60.0)
        .expect("a long lane");
    let (at, ahead) = (lane.path.point_at(30.0), lane.path.point_at(31.0));
    let yaw = (ahead[1] - at[1]).atan2(ahead[0] - at[0]);
    sim.place_ego(at[0], at[1], yaw);
    let mut traffic = Traffic::spawn(
        town.clone(),
        &sim,
        pool,
        Density::None,
        1,
        at,
        Default::default(),
    )
    .expect("traffic");
    let bike = traffic.reserved(ObjectClass::Bicycle, 1)[0];
    // From 8 m to the right of the car, across it to 8 m on its left, at 5 m/s.
    let left = [-yaw.sin(), yaw.cos()];
    let start = [at[0] - 8.0 * left[0], at[1] - 8.0 * left[1]];
    let end = [at[0] + 8.0 * left[0], at[1] + 8.0 * left[1]];
    let path = crate::control::LanePath::new(vec![start, end], false);
    traffic.activate(
        bike,
        Motion::Scripted {
            path,
            s_m: 0.0,
            speed_mps: 5.0,
            held: false,
        },
    );
    let bike_body = traffic.actors[bike].body;
    let mut touched = false;
    while sim.time_s() < 5.0 {
        let ego = sim.ego_state();
        traffic.step(&mut sim, &ego);
        sim.step(Action::FULL_BRAKE).expect("physics");
        let model = sim.model();
        touched |= sim.data().contact().iter().any(|c| {
            c.dist <= 0.0
                && c.geom
                    .iter()
                    .any(|&g| model.geom_bodyid()[g as usize] as usize == bike_body)
        });
    }
    assert!(touched, "the cyclist touched the car");
    let Motion::Scripted { s_m, .. } = &traffic.actors[bike].motion else {
        unreachable!("still scripted");
    };
    assert!(
        *s_m < 8.0,
        "it stopped on the car's right, at {s_m:.2} m of 16"
    );
    let ego = sim.ego_state();
    let moved = ((ego.x_m - at[0]).powi(2) + (ego.y_m - at[1]).powi(2)).sqrt();
    eprintln!("the car moved {moved:.3} m; the cyclist stopped at {s_m:.2} m");
    assert!(moved < 0.1, "the car was pushed {moved:.2} m");
}

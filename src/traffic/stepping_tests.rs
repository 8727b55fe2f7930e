//! A scripted actor that runs into the ego stops against it: the contact is made (and so
//! scored), and the car is not pushed aside.

use crate::kinds::ObjectClass;
use crate::town::network::LaneKind;
use crate::traffic::{Density, Motion, Traffic, test_rig};
use crate::vehicle::Action;

#[test]
fn a_scripted_cyclist_that_hits_the_ego_stops_and_does_not_shove_it() {
    let mut rig = test_rig::arterial(1);
    let lane = rig
        .town
        .network
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Driving && l.path.length_m() > 60.0)
        .expect("a long lane")
        .id;
    let (at, yaw) = rig.park_ego(lane, 30.0);
    let test_rig::Rig {
        town,
        pool,
        mut sim,
    } = rig;
    let mut traffic = Traffic::spawn(town, &sim, pool, Density::None, 1, at, Default::default())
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

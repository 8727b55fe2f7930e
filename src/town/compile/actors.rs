//! The actor pool of a town's MJCF: NPC vehicles, pedestrians and bicycles as mocap bodies with
//! collision geometry that touches only the ego, waiting underground until the traffic places
//! them; and the geoms of a sedan-sized car body, shared with the parked cars.

use std::fmt::Write as _;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{ActorPool, CAR_COLOURS, HIDDEN_Z_M};
use crate::sim::lod::LodMesh;

/// Writes the pool; the cars' colours and the people's clothes come from `rng`, the people's
/// meshes go into `assets` and their levels of detail into `custom`.
pub(super) fn write(
    xml: &mut String,
    assets: &mut String,
    custom: &mut String,
    pool: ActorPool,
    rng: &mut ChaCha8Rng,
) {
    // The actor pool: mocap bodies waiting underground until the traffic places them.
    for i in 0..pool.vehicles {
        let colour = rng.random_range(0..CAR_COLOURS.len());
        let _ = writeln!(
            *xml,
            r#"    <body name="vehicle_{i}" mocap="true" pos="{} 0 {HIDDEN_Z_M}">"#,
            i as f64 * 6.0
        );
        car_geoms(xml, &format!("vehicle_{i}"), colour, ACTOR_COLLISION);
        xml.push_str("    </body>\n");
    }
    // People's capsules are drawn as meshes with MuJoCo's outline but a side of two stacks
    // (MuJoCo's own capsule has 16: 1736 triangles against 952); they collide as capsules
    // kept out of the cameras in geom group 3. The legs' top cap (up to z 1.03) lies wholly
    // inside the torso (from z 0.79, radius 0.19: the cap's farthest point is 0.153 from the
    // torso's axis), so it is left out (420 triangles). Heads are meshes of MuJoCo's sphere
    // tessellation, colliding as spheres in group 3. Each of these meshes has a coarse twin
    // for far away and a coarsest one for farther still (`sim::lod`).
    if pool.pedestrians > 0 {
        LodMesh::capsule(0.13, 0.39, false).write("pedestrian_legs", assets, custom);
        LodMesh::capsule(0.19, 0.22, true).write("pedestrian_torso", assets, custom);
    }
    if pool.pedestrians > 0 || pool.bicycles > 0 {
        LodMesh::ellipsoid([HEAD_RADIUS_M; 3]).write("person_head", assets, custom);
    }
    // Bicycle wheels are discs like the signal lamps, with coarse twins like the people.
    if pool.bicycles > 0 {
        LodMesh::cylinder_with_farthest(0.34, 0.02, 1, 4).write("bicycle_wheel", assets, custom);
        LodMesh::capsule(0.18, RIDER_HALF_LENGTH_M, true).write("bicycle_rider", assets, custom);
    }
    for i in 0..pool.pedestrians {
        let clothes = ["clothes_a", "clothes_b", "clothes_c"][rng.random_range(0..3)];
        let _ = writeln!(
            *xml,
            r#"    <body name="pedestrian_{i}" mocap="true" pos="{} 10 {HIDDEN_Z_M}">
      <geom name="pedestrian_{i}_legs" type="capsule" fromto="0 0 0.12 0 0 0.9" size="0.13" material="{clothes}" contype="2" conaffinity="0" group="3"/>
      <geom name="pedestrian_{i}_torso" type="capsule" fromto="0 0 0.98 0 0 1.42" size="0.19" material="{clothes}" contype="2" conaffinity="0" group="3"/>
      <geom name="pedestrian_{i}_legs_look" type="mesh" mesh="pedestrian_legs" pos="0 0 0.51" material="{clothes}" contype="0" conaffinity="0"/>
      <geom name="pedestrian_{i}_torso_look" type="mesh" mesh="pedestrian_torso" pos="0 0 1.2" material="{clothes}" contype="0" conaffinity="0"/>
      <geom name="pedestrian_{i}_head" type="sphere" pos="0 0 1.63" size="{HEAD_RADIUS_M}" material="skin" contype="2" conaffinity="0" group="3"/>
      <geom name="pedestrian_{i}_head_look" type="mesh" mesh="person_head" pos="0 0 1.63" material="skin" contype="0" conaffinity="0"/>
    </body>"#,
            i as f64 * 2.0
        );
    }
    for i in 0..pool.bicycles {
        let _ = writeln!(
            *xml,
            r#"    <body name="bicycle_{i}" mocap="true" pos="{} 20 {HIDDEN_Z_M}">
      <geom name="bicycle_{i}_frame" type="box" pos="0 0 0.6" size="0.75 0.06 0.25" material="bike_frame" contype="2" conaffinity="0"/>
      <geom name="bicycle_{i}_wheel_f" type="mesh" mesh="bicycle_wheel" pos="0.55 0 0.34" euler="1.5708 0 0" material="housing_black" contype="0" conaffinity="0"/>
      <geom name="bicycle_{i}_wheel_r" type="mesh" mesh="bicycle_wheel" pos="-0.55 0 0.34" euler="1.5708 0 0" material="housing_black" contype="0" conaffinity="0"/>
      <geom name="bicycle_{i}_rider" type="capsule" fromto="-0.1 0 0.95 0.1 0 1.55" size="0.18" material="clothes_b" contype="2" conaffinity="0" group="3"/>
      <geom name="bicycle_{i}_rider_look" type="mesh" mesh="bicycle_rider" pos="0 0 1.25" euler="0 {RIDER_LEAN_RAD:.5} 0" material="clothes_b" contype="0" conaffinity="0"/>
      <geom name="bicycle_{i}_head" type="sphere" pos="0.15 0 1.75" size="{HEAD_RADIUS_M}" material="skin" contype="2" conaffinity="0" group="3"/>
      <geom name="bicycle_{i}_head_look" type="mesh" mesh="person_head" pos="0.15 0 1.75" material="skin" contype="0" conaffinity="0"/>
    </body>"#,
            i as f64 * 3.0
        );
    }
}

/// The geoms of a sedan-sized car body (NPC or parked), x forward, on the ground.
pub(super) fn car_geoms(xml: &mut String, prefix: &str, colour: usize, collision: &str) {
    let _ = writeln!(
        *xml,
        r#"      <geom name="{prefix}_body" type="box" pos="0 0 0.55" size="2.25 0.9 0.38" material="car_paint_{colour}" {collision}/>
      <geom name="{prefix}_cabin" type="box" pos="-0.3 0 1.17" size="1.2 0.8 0.26" material="car_paint_{colour}" {collision}/>"#
    );
}

/// A person's head: a sphere (m).
const HEAD_RADIUS_M: f64 = 0.11;

/// Half the length of a bicycle rider's capsule, from (−0.1, 0, 0.95) to (0.1, 0, 1.55).
const RIDER_HALF_LENGTH_M: f64 = 0.316_227_766;

/// The rider's lean forward: the angle of that capsule from the vertical, about +y.
const RIDER_LEAN_RAD: f64 = 0.321_750_554;

/// Collision bits of actors: they touch the ego (conaffinity 3) and nothing else.
const ACTOR_COLLISION: &str = r#"contype="2" conaffinity="0""#;

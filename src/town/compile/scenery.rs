//! Buildings (boxes), street trees (a trunk and a crown) and parked cars (static bodies) of a
//! town's scenery, as world geometry.

use std::fmt::Write as _;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::actors::car_geoms;
use super::{BUILDING_MATERIALS, CAR_COLOURS};
use crate::sim::lod::LodMesh;
use crate::town::scenery::Scenery;

/// Writes the scenery; the parked cars' colours come from `rng`, the trunk and crown meshes go
/// into `assets`, the crown's level of detail into `custom`.
pub(super) fn write(
    xml: &mut String,
    assets: &mut String,
    custom: &mut String,
    scenery: &Scenery,
    rng: &mut ChaCha8Rng,
) {
    for (i, b) in scenery.buildings.iter().enumerate() {
        let _ = writeln!(
            *xml,
            r#"    <geom name="building_{i}" type="box" pos="{:.2} {:.2} {:.2}" size="{:.2} {:.2} {:.2}" euler="0 0 {:.4}" material="{}"/>"#,
            b.centre[0],
            b.centre[1],
            b.height_m / 2.0,
            b.half[0],
            b.half[1],
            b.height_m / 2.0,
            b.yaw_rad,
            BUILDING_MATERIALS[b.material % BUILDING_MATERIALS.len()].0
        );
    }
    // A trunk is drawn as a mesh with MuJoCo's 28-slice outline and four stacks, like the
    // signal poles (MuJoCo's own cylinder has 16 stacks and 16 cap rings: 1736 triangles
    // against 280), and collides as a cylinder kept out of the cameras in geom group 3. The drawn
    // geom keeps the name `tree_{i}_trunk` that segmentation reports. A crown is a mesh of
    // MuJoCo's sphere tessellation. Both have a coarse twin for far away and a coarsest one
    // for farther still (`sim::lod`).
    if !scenery.trees.is_empty() {
        LodMesh::cylinder_with_farthest(0.18, 1.6, 4, 1).write("tree_trunk", assets, custom);
        LodMesh::ellipsoid(CROWN_RADII_M).write("tree_crown", assets, custom);
    }
    for (i, t) in scenery.trees.iter().enumerate() {
        let _ = writeln!(
            *xml,
            r#"    <geom name="tree_{i}_trunk_collision" type="cylinder" pos="{:.2} {:.2} 1.6" size="0.18 1.6" material="bark" group="3"/>
    <geom name="tree_{i}_trunk" type="mesh" mesh="tree_trunk" pos="{:.2} {:.2} 1.6" material="bark" contype="0" conaffinity="0"/>
    <geom name="tree_{i}_crown" type="mesh" mesh="tree_crown" pos="{:.2} {:.2} 4.4" material="leaves" contype="0" conaffinity="0"/>"#,
            t[0], t[1], t[0], t[1], t[0], t[1]
        );
    }
    for (i, (p, yaw)) in scenery.parked_cars.iter().enumerate() {
        let colour = rng.random_range(0..CAR_COLOURS.len());
        let _ = writeln!(
            *xml,
            r#"    <body name="parked_vehicle_{i}" pos="{:.2} {:.2} 0" euler="0 0 {yaw:.4}">"#,
            p[0], p[1]
        );
        car_geoms(xml, &format!("parked_vehicle_{i}"), colour, "");
        xml.push_str("    </body>\n");
    }
}

/// A tree crown's semi-axes (m): an ellipsoid 4.4 m up.
const CROWN_RADII_M: [f64; 3] = [1.9, 1.9, 1.6];

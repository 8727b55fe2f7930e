//! Traffic lights (a pole at the far-right corner of each approach, an arm over its lanes, a
//! housing of three lamps facing the traffic, each lamp with its own material so it can be
//! switched at run time) and stop signs (a red octagon on a white one, on a pole at the
//! near-right kerb).

use std::fmt::Write as _;

use super::{lamp_geom_names, lamp_look};
use crate::sim::lod::LodMesh;
use crate::sim::mesh::TriMesh;
use crate::town::network::{Network, STOP_LINE_BACK_M, v2};

/// Writes every signal head; their meshes and lamp materials go into `assets`, the numerics
/// that pair the lamp and pole meshes with their coarse twins into `custom`.
pub(super) fn traffic_lights(
    xml: &mut String,
    assets: &mut String,
    custom: &mut String,
    net: &Network,
) {
    // Traffic lights: a pole at the far-right corner of each approach, an arm over the lanes,
    // a head of three lamps facing the approaching traffic. Heads are 2.1 m tall with 0.62 m
    // lamps, oversized so that the default 320×240 cameras resolve the lamps from the stop line.
    // Lamps and poles are drawn as meshes with MuJoCo's 28-slice outline but only the stacks
    // and cap rings their look needs (a lamp is seen face on, a pole from the side): MuJoCo's
    // own cylinders were a quarter of a town frame's drawing; the pole still collides as a
    // cylinder, kept out of the cameras in geom group 3. Both have a coarse twin for far away
    // (`sim::lod`): a town seen down a long street holds a score of signal heads, and with
    // their full meshes they were two thirds of the front camera's triangles.
    if !net.signals.is_empty() {
        LodMesh::cylinder(0.31, 0.02, 1, 4).write("signal_lamp", assets, custom);
        LodMesh::cylinder(0.12, 3.0, 4, 1).write("signal_pole", assets, custom);
    }
    for (si, plan) in net.signals.iter().enumerate() {
        let n = &net.nodes[plan.node];
        for (ai, (ri, inbound)) in plan.approaches.iter().enumerate() {
            let r = &net.roads[*ri];
            let right = v2::right(*inbound);
            let corner = n.radius_m + 1.2;
            let pole = v2::add(
                v2::add(n.spec.at, v2::scale(*inbound, corner)),
                v2::scale(right, corner),
            );
            let head_lateral = f64::from(r.spec.lanes_per_direction) * net.lane_width_m / 2.0;
            let arm = corner - head_lateral;
            let yaw = (-inbound[1]).atan2(-inbound[0]);
            // Local frame: +x faces the traffic, +y is the traffic's right (toward the pole).
            let [red, yel, grn] = lamp_geom_names(si, ai);
            // Each lamp has its own material (named like the lamp): switching a lamp changes
            // its material's colour and emission, which MuJoCo reads every frame.
            for (name, colour) in [(&red, 0), (&yel, 1), (&grn, 2)] {
                let (rgba, emission) = lamp_look(colour, false);
                let _ = writeln!(
                    *assets,
                    r#"    <material name="{name}" rgba="{:.3} {:.3} {:.3} 1" emission="{emission}"/>"#,
                    rgba[0], rgba[1], rgba[2]
                );
            }
            let _ = writeln!(
                *xml,
                r#"    <body name="traffic_light_{si}_{ai}" pos="{:.2} {:.2} 0" euler="0 0 {yaw:.4}">
      <geom name="traffic_light_{si}_{ai}_pole" type="cylinder" pos="0 0 3.0" size="0.12 3.0" material="metal_grey" group="3"/>
      <geom name="traffic_light_{si}_{ai}_pole_look" type="mesh" mesh="signal_pole" pos="0 0 3.0" material="metal_grey" contype="0" conaffinity="0"/>
      <geom name="traffic_light_{si}_{ai}_arm" type="box" pos="0 {:.2} 5.95" size="0.06 {:.2} 0.06" material="metal_grey" contype="0" conaffinity="0"/>
      <geom name="traffic_light_{si}_{ai}_housing" type="box" pos="0 {:.2} 5.0" size="0.22 0.38 1.05" material="housing_black" contype="0" conaffinity="0"/>
      <geom name="{red}" type="mesh" mesh="signal_lamp" pos="0.23 {:.2} 5.65" euler="0 1.5708 0" material="{red}" contype="0" conaffinity="0"/>
      <geom name="{yel}" type="mesh" mesh="signal_lamp" pos="0.23 {:.2} 5.0" euler="0 1.5708 0" material="{yel}" contype="0" conaffinity="0"/>
      <geom name="{grn}" type="mesh" mesh="signal_lamp" pos="0.23 {:.2} 4.35" euler="0 1.5708 0" material="{grn}" contype="0" conaffinity="0"/>
    </body>"#,
                pole[0],
                pole[1],
                -arm / 2.0,
                arm / 2.0,
                -arm,
                -arm,
                -arm,
                -arm
            );
        }
    }
}

/// Writes every stop sign; the octagon and pole meshes go into `assets`, the numeric that
/// pairs the pole with its coarse twin into `custom`.
pub(super) fn stop_signs(
    xml: &mut String,
    assets: &mut String,
    custom: &mut String,
    net: &Network,
) {
    // At the near-right kerb of each stop approach.
    let octagon = |radius: f64| -> TriMesh {
        let mut m = TriMesh::new();
        let outline: Vec<[f64; 2]> = (0..8)
            .map(|k| {
                let a = std::f64::consts::PI / 8.0 + f64::from(k) * std::f64::consts::PI / 4.0;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect();
        // Built flat (z is the thickness), then stood up by the geom's orientation.
        m.add_polygon_slab(&outline, 0.0, 0.02);
        m
    };
    if !net.stop_signs.is_empty() {
        assets.push_str(&octagon(0.40).to_mjcf_asset("stop_octagon_white"));
        assets.push('\n');
        assets.push_str(&octagon(0.36).to_mjcf_asset("stop_octagon_red"));
        assets.push('\n');
        // The pole is drawn as a mesh like the signal poles, with a coarse twin like theirs;
        // it collides as a cylinder in geom group 3, out of the cameras.
        LodMesh::cylinder(0.04, 1.1, 4, 1).write("stop_sign_pole", assets, custom);
    }
    for (i, s) in net.stop_signs.iter().enumerate() {
        let n = &net.nodes[s.node];
        let r = &net.roads[s.road];
        let right = v2::right(s.inbound);
        let back = n.radius_m + STOP_LINE_BACK_M;
        let p = v2::add(
            v2::sub(n.spec.at, v2::scale(s.inbound, back)),
            v2::scale(right, r.half_width_m + 0.9),
        );
        let yaw = (-s.inbound[1]).atan2(-s.inbound[0]);
        // The octagon's normal (mesh z) turned to face the traffic (+x of the body).
        let _ = writeln!(
            *xml,
            r#"    <body name="stop_sign_{i}" pos="{:.2} {:.2} 0" euler="0 0 {yaw:.4}">
      <geom name="stop_sign_{i}_pole" type="cylinder" pos="0 0 1.1" size="0.04 1.1" material="metal_grey" group="3"/>
      <geom name="stop_sign_{i}_pole_look" type="mesh" mesh="stop_sign_pole" pos="0 0 1.1" material="metal_grey" contype="0" conaffinity="0"/>
      <geom name="stop_sign_{i}_back" type="mesh" mesh="stop_octagon_white" pos="0.05 0 2.25" euler="0 1.5708 0" material="sign_white" contype="0" conaffinity="0"/>
      <geom name="stop_sign_{i}_face" type="mesh" mesh="stop_octagon_red" pos="0.075 0 2.25" euler="0 1.5708 0" material="sign_red" contype="0" conaffinity="0"/>
    </body>"#,
            p[0], p[1]
        );
    }
}

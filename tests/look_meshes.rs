//! Protects the look meshes: tree trunks, stop-sign poles and people's capsules are drawn as
//! meshes with MuJoCo's outline but few stacks along their straight sides, tree crowns and
//! heads as meshes of MuJoCo's sphere, and the shapes that collide are MuJoCo's own kept out
//! of the cameras (geom group 3). Drawn against a reference town where MuJoCo draws its own
//! shapes instead (the look meshes taken out, the shapes put back in view), every object
//! covers the same pixels within a pixel or two along its outline, on three towns, at poses
//! facing trees, stop signs, pedestrians and cyclists, in daylight, at dusk and at night in
//! the rain (the car's spot lights, fog), and the colours agree.
//!
//! Also protects the levels of detail (`--lod-px`): far meshes drawn as their coarse twins
//! move outlines by a pixel here and there, within the budget's bounds, and draw fewer
//! triangles.

use rco::kinds::ObjectClass;
use rco::kinds::atmosphere::{Atmosphere, Daylight, Weather};
use rco::render::{CameraRenderer, LodBudget, Passes, RenderConfig};
use rco::sim::Simulation;
use rco::sim::mjcf::MjcfSource;
use rco::town::Town;

mod support;
use support::views::{compare, object_name, poses, stage, staged_actors};

/// The meshes drawn in the place of MuJoCo's shapes.
const LOOK_MESHES: [&str; 6] = [
    "tree_trunk",
    "stop_sign_pole",
    "pedestrian_legs",
    "pedestrian_torso",
    "bicycle_rider",
    "person_head",
];

/// A crown mesh's geom as MuJoCo's ellipsoid (the crown has no collision shape to show).
const CROWN_MESH: &str = r#"type="mesh" mesh="tree_crown""#;
const CROWN_SHAPE: &str = r#"type="ellipsoid" size="1.9 1.9 1.6""#;

/// The names of the MuJoCo shapes those meshes stand for, kept out of view.
fn is_hidden_shape(name: &str) -> bool {
    let people = ["_legs", "_torso", "_rider", "_head"];
    (name.starts_with("tree_") && name.ends_with("_trunk_collision"))
        || (name.starts_with("stop_sign_") && name.ends_with("_pole"))
        || ((name.starts_with("pedestrian_") || name.starts_with("bicycle_"))
            && people.iter().any(|p| name.ends_with(p)))
}

/// The same town with MuJoCo drawing its own shapes: the look meshes taken out and the
/// shapes they stand for moved back to group 0, the crowns drawn as ellipsoids.
fn drawn_by_mujoco(source: &MjcfSource) -> MjcfSource {
    let (mut removed, mut shown, mut crowns) = (0, 0, 0);
    let main_xml = source
        .main_xml
        .lines()
        .filter_map(|line| {
            if !line.trim_start().starts_with("<geom") {
                return Some(line.to_owned());
            }
            if line.contains(CROWN_MESH) {
                crowns += 1;
                return Some(line.replace(CROWN_MESH, CROWN_SHAPE));
            }
            if LOOK_MESHES
                .iter()
                .any(|m| line.contains(&format!(r#"mesh="{m}""#)))
            {
                removed += 1;
                return None;
            }
            let name = line
                .split("name=\"")
                .nth(1)
                .and_then(|rest| rest.split('"').next())
                .unwrap_or("");
            if is_hidden_shape(name) && line.contains(r#" group="3""#) {
                shown += 1;
                return Some(line.replace(r#" group="3""#, ""));
            }
            Some(line.to_owned())
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        removed > 0 && removed == shown && crowns > 0,
        "{removed} meshes, {shown} shapes, {crowns} crowns in {}",
        source.origin
    );
    MjcfSource {
        origin: format!("{} (MuJoCo's shapes)", source.origin),
        main_xml,
        includes: source.includes.clone(),
    }
}

/// Pixels of each kind of look mesh's object in the reference images.
#[derive(Debug, Default)]
struct Seen {
    people: usize,
    stop_signs: usize,
    trunks: usize,
    crowns: usize,
}

#[test]
fn look_meshes_cover_the_pixels_of_mujocos_own_shapes() {
    let pool = staged_actors();
    let lights = [
        (Weather::Clear, Daylight::Noon),
        (Weather::Cloudy, Daylight::Sunset),
        (Weather::HardRain, Daylight::Night),
    ];
    let config = RenderConfig::default();
    let mut views = 0;
    let mut seen = Seen::default();
    for (ti, town_name) in ["arterial", "suburb", "hillside"].into_iter().enumerate() {
        let town = Town::load(town_name).expect("a built-in town");
        let (weather, daylight) = lights[ti % lights.len()];
        let atmosphere = Atmosphere::new(weather, daylight);
        let looks = town.compile(&atmosphere, pool, 1);
        let shapes = drawn_by_mujoco(&looks);
        let mut sims = [&looks, &shapes]
            .map(|s| Simulation::new(s.load().expect("loads"), atmosphere.road_mu).expect("binds"));
        let mut renderers = sims
            .each_ref()
            .map(|s| CameraRenderer::new(s.model(), config).expect("EGL context"));
        for pose in poses(&sims[0], &town) {
            let mut frames = Vec::new();
            for (sim, renderer) in sims.iter_mut().zip(&mut renderers) {
                stage(sim, &pose);
                let cams = sim.ego().cameras;
                frames.push(cams.map(|c| {
                    renderer
                        .render(sim.data_mut(), c, Passes::ALL)
                        .expect("renders")
                }));
            }
            for (cam, (look, shape)) in frames[0].iter().zip(&frames[1]).enumerate() {
                let table = renderers[1].objects();
                for &id in &shape.segmentation {
                    match table.class_of_pixel(id) {
                        ObjectClass::Pedestrian | ObjectClass::Bicycle => seen.people += 1,
                        ObjectClass::StopSign => seen.stop_signs += 1,
                        _ if object_name(table, id).ends_with("_trunk") => seen.trunks += 1,
                        _ if object_name(table, id).ends_with("_crown") => seen.crowns += 1,
                        _ => {}
                    }
                }
                let d = compare((look, renderers[0].objects()), (shape, table), 0.01);
                eprintln!(
                    "{town_name} {weather:?} {daylight:?} {:?} camera {cam}: {d:?}",
                    pose.ego
                );
                views += 1;
                // The outlines are the same lines, but a side cut into fewer pieces is
                // rasterised from other vertices, whose rounding to the sub-pixel grid may
                // move a pixel on an edge to the neighbour (measured: at most 1 pixel of
                // 76,800); and per-vertex lighting is interpolated over longer triangles
                // (measured: at most 13 pixels with a channel > 24 levels apart, mean
                // difference at most 0.05 levels, at night under the car's spot lights).
                let at = format!("{town_name} {:?} camera {cam}: {d:?}", pose.ego);
                assert!(d.object_pixels <= 8, "{at}");
                assert!(d.worst_object.0 <= 4, "{at}");
                assert!(d.depth_pixels <= 8, "{at}");
                assert!(d.mean_colour < 0.2, "{at}");
                assert!(d.colour_pixels <= 40, "{at}");
            }
        }
    }
    assert!(views >= 27, "{views} views compared");
    // The comparison covered each kind of look mesh.
    eprintln!("{seen:?}");
    assert!(
        seen.people > 5_000 && seen.stop_signs > 200 && seen.trunks > 1_000 && seen.crowns > 5_000,
        "{seen:?}"
    );
}

#[test]
fn far_meshes_drawn_coarse_move_outlines_within_their_budget() {
    let pool = staged_actors();
    let budgets = [0.5, 2.0].map(|px| LodBudget::new(px).expect("a budget"));
    let (mut exact_triangles, mut coarse_triangles) = (0u64, [0u64; 2]);
    let mut coarsened = [0usize; 2];
    let mut views = 0;
    for (town_name, (weather, daylight)) in [
        ("arterial", (Weather::Clear, Daylight::Noon)),
        ("suburb", (Weather::Cloudy, Daylight::Sunset)),
    ] {
        let town = Town::load(town_name).expect("a built-in town");
        let atmosphere = Atmosphere::new(weather, daylight);
        let source = town.compile(&atmosphere, pool, 1);
        let mut sim =
            Simulation::new(source.load().expect("loads"), atmosphere.road_mu).expect("binds");
        let mut exact = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
        let mut coarse = budgets.map(|b| {
            let config = RenderConfig {
                lod: Some(b),
                ..RenderConfig::default()
            };
            CameraRenderer::new(sim.model(), config).expect("EGL context")
        });
        for pose in poses(&sim, &town) {
            stage(&mut sim, &pose);
            for (cam, c) in sim.ego().cameras.into_iter().enumerate() {
                let reference = exact
                    .render(sim.data_mut(), c, Passes::ALL)
                    .expect("renders");
                assert_eq!(exact.last_coarsened(), 0, "off by default");
                exact_triangles += exact.last_triangles().total();
                for (k, renderer) in coarse.iter_mut().enumerate() {
                    let frame = renderer
                        .render(sim.data_mut(), c, Passes::ALL)
                        .expect("renders");
                    coarsened[k] += renderer.last_coarsened();
                    coarse_triangles[k] += renderer.last_triangles().total();
                    // Inside an outline the surface moves by up to the twins' deviations (8.3 cm
                    // for a crown's twin, 39 cm more for its coarsest, drawn only where that
                    // is under the budget), so depth is compared at 10 cm.
                    let d = compare(
                        (&frame, renderer.objects()),
                        (&reference, exact.objects()),
                        0.1,
                    );
                    let at = format!(
                        "{town_name} {:?} camera {cam}, {} px: {d:?}",
                        pose.ego,
                        budgets[k].px()
                    );
                    eprintln!("{at}");
                    // Within 0.5 px a far outline moves by under half a pixel, so a pixel on
                    // it changes object only where the edge passed near its centre; the
                    // coarse twins lie inside the fine meshes, so a coarse object shrinks.
                    // Only geoms small in the image are drawn coarse, so no long outline
                    // moves. Measured: at most 24 pixels of 76,800 change object, 19 of one
                    // object (a pedestrian 7 m from the right camera), 53 change depth by
                    // more than 10 cm, mean colour difference at most 0.052 levels (with the
                    // coarsest twins; 23, 19, 43 and 0.043 with one twin per mesh).
                    if k == 0 {
                        assert!(d.object_pixels <= 40, "{at}");
                        assert!(d.worst_object.0 <= 30, "{at}");
                        assert!(d.depth_pixels <= 80, "{at}");
                        assert!(d.mean_colour < 0.1, "{at}");
                    }
                }
                views += 1;
            }
        }
    }
    eprintln!(
        "triangles: exact {exact_triangles}, coarse {coarse_triangles:?}; coarsened {coarsened:?}"
    );
    assert!(views >= 18, "{views} views compared");
    // The people in view and the far crowns are drawn coarse: far fewer triangles.
    assert!(
        coarsened[0] > 0 && coarsened[1] >= coarsened[0],
        "{coarsened:?}"
    );
    assert!(
        coarse_triangles[0] * 10 < exact_triangles * 8
            && coarse_triangles[1] <= coarse_triangles[0],
        "exact {exact_triangles}, coarse {coarse_triangles:?}"
    );
}

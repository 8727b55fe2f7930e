//! Protects the renderer of its own (`--renderer own`) against MuJoCo's, its reference: on
//! every built-in town, at poses facing a stop sign and along two lanes with people and
//! cyclists placed in sight, under six weather and daylight pairs (fog, rain, night with the
//! car's spot lights), the two draw the same objects on the same pixels, the same depth and
//! the same colours (lamps included) within the rounding of one pixel edge, with levels of
//! detail too (the static batch then draws far trees as their coarse twins, as MuJoCo's
//! scene does); and closed-loop episodes on the mechanism fixtures make the same decisions
//! with either.

use rco::agent::AgentKind;
use rco::closed_loop::run;
use rco::deficit::DeficitClass;
use rco::kinds::ObjectClass;
use rco::kinds::atmosphere::{Atmosphere, Daylight, Weather};
use rco::render::{
    CameraFrame, CameraRenderer, LodBudget, ObjectTable, Passes, RenderConfig, RenderPreset,
    Renderer,
};
use rco::sim::Simulation;
use rco::town::{ActorPool, Town};

mod support;
use support::episodes::{fixture, noisy};
use support::views::{compare, poses, stage, staged_actors};

const OWN: RenderConfig = RenderConfig {
    width: 320,
    height: 240,
    preset: RenderPreset::Fast,
    lod: None,
    renderer: Renderer::Own,
};

/// Each traffic light's mean colour over its pixels, by object.
fn lamp_colours(
    frame: &CameraFrame,
    table: &ObjectTable,
) -> std::collections::BTreeMap<i32, [f64; 3]> {
    let mut sums: std::collections::BTreeMap<i32, ([f64; 3], f64)> = Default::default();
    for (i, &id) in frame.segmentation.iter().enumerate() {
        if table.class_of_pixel(id) != ObjectClass::TrafficLight {
            continue;
        }
        let e = sums.entry(id).or_default();
        for k in 0..3 {
            e.0[k] += f64::from(frame.rgb[i * 3 + k]);
        }
        e.1 += 1.0;
    }
    sums.into_iter()
        .map(|(id, (s, n))| (id, s.map(|v| v / n)))
        .collect()
}

/// Pixels whose depths differ by more than 1 cm and two steps of a 24-bit reversed depth
/// buffer (a step is z² / (near · 2²⁴): 6 cm at 300 m, where the ground meets the sky and the
/// two renderers' arithmetic may round to neighbouring steps).
fn depth_mismatches(a: &CameraFrame, b: &CameraFrame, near_m: f32) -> usize {
    let step = |z: f32| z * z / (near_m * 16_777_216.0);
    a.depth_m
        .iter()
        .zip(&b.depth_m)
        .filter(|&(&x, &y)| (x - y).abs() > 0.01 + 2.0 * step(x.max(y)))
        .count()
}

#[test]
fn the_own_renderer_draws_what_mujocos_draws_on_every_town() {
    let pool = staged_actors();
    let lights = [
        (Weather::Clear, Daylight::Noon),
        (Weather::Cloudy, Daylight::Sunset),
        (Weather::HardRain, Daylight::Night),
        (Weather::Wet, Daylight::Morning),
        (Weather::MidRain, Daylight::Twilight),
        (Weather::SoftRain, Daylight::Dawn),
    ];
    let (mut views, mut lamps, mut people) = (0, 0, 0);
    for (ti, town_name) in [
        "downtown",
        "suburb",
        "arterial",
        "hillside",
        "expressway",
        "oldtown",
    ]
    .into_iter()
    .enumerate()
    {
        let town = Town::load(town_name).expect("a built-in town");
        let (weather, daylight) = lights[ti];
        let atmosphere = Atmosphere::new(weather, daylight);
        let source = town.compile(&atmosphere, pool, 1);
        let mut sim =
            Simulation::new(source.load().expect("loads"), atmosphere.road_mu).expect("binds");
        let mut reference = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
        let mut own = CameraRenderer::new(sim.model(), OWN).expect("the renderer of its own");
        for pose in poses(&sim, &town) {
            stage(&mut sim, &pose);
            for (cam, &c) in sim.ego().cameras.clone().iter().enumerate() {
                let a = reference
                    .render(sim.data_mut(), c, Passes::ALL)
                    .expect("renders");
                let b = own.render(sim.data_mut(), c, Passes::ALL).expect("renders");
                let d = compare(
                    (&a, reference.objects()),
                    (&b, own.objects()),
                    f32::INFINITY,
                );
                let depth = depth_mismatches(&a, &b, reference.clip_range_m().0);
                eprintln!(
                    "{town_name} {weather:?} {daylight:?} {:?} camera {cam}: {d:?}",
                    pose.ego
                );
                views += 1;
                people += a
                    .segmentation
                    .iter()
                    .filter(|&&id| {
                        matches!(
                            reference.objects().class_of_pixel(id),
                            ObjectClass::Pedestrian | ObjectClass::Bicycle
                        )
                    })
                    .count();
                // The same triangles under the same projection: the static geoms are baked
                // into world coordinates in single precision, so a vertex may round to the
                // other side of a pixel centre on an edge (measured: at most 4 pixels of
                // 76,800 change object, depth or colour by more than 24 levels; colours
                // otherwise within one level, from the order of the lighting's arithmetic).
                assert!(d.object_pixels <= 12, "{town_name} camera {cam}: {d:?}");
                assert!(d.worst_object.0 <= 12, "{town_name} camera {cam}: {d:?}");
                assert!(
                    depth <= 12,
                    "{town_name} camera {cam}: {depth} depth pixels apart"
                );
                assert!(d.colour_pixels <= 12, "{town_name} camera {cam}: {d:?}");
                assert!(d.mean_colour <= 0.05, "{town_name} camera {cam}: {d:?}");
                let (la, lb) = (
                    lamp_colours(&a, reference.objects()),
                    lamp_colours(&b, own.objects()),
                );
                assert_eq!(la.keys().collect::<Vec<_>>(), lb.keys().collect::<Vec<_>>());
                for (id, ca) in &la {
                    let cb = lb[id];
                    lamps += 1;
                    for k in 0..3 {
                        assert!(
                            (ca[k] - cb[k]).abs() <= 2.0,
                            "{town_name} lamp {id}: {ca:?} {cb:?}"
                        );
                    }
                }
            }
        }
    }
    assert!(views >= 30, "{views} views");
    assert!(lamps > 0, "no traffic light was in view");
    assert!(people > 1000, "{people} pixels of people and cyclists");
}

/// Whether pixel object `id` is a person or a cyclist.
fn is_person(table: &ObjectTable, id: i32) -> bool {
    matches!(
        table.class_of_pixel(id),
        ObjectClass::Pedestrian | ObjectClass::Bicycle
    )
}

#[test]
fn with_levels_of_detail_the_static_batch_draws_far_meshes_as_their_twins() {
    let pool = staged_actors();
    let lod = Some(LodBudget::new(0.5).expect("a budget"));
    let (mut views, mut coarsened) = (0, 0);
    // The tree-lined towns, where far crowns and trunks have coarse twins.
    for town_name in ["suburb", "hillside"] {
        let town = Town::load(town_name).expect("a built-in town");
        let atmosphere = Atmosphere::new(Weather::Clear, Daylight::Noon);
        let source = town.compile(&atmosphere, pool, 1);
        let mut sim =
            Simulation::new(source.load().expect("loads"), atmosphere.road_mu).expect("binds");
        let reference_config = RenderConfig {
            lod,
            ..RenderConfig::default()
        };
        let mut reference = CameraRenderer::new(sim.model(), reference_config).expect("EGL");
        let mut own = CameraRenderer::new(sim.model(), RenderConfig { lod, ..OWN }).expect("own");
        let mut full = CameraRenderer::new(sim.model(), OWN).expect("own, full detail");
        let mut reference_full =
            CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL, full detail");
        for pose in poses(&sim, &town) {
            stage(&mut sim, &pose);
            for (cam, &c) in sim.ego().cameras.clone().iter().enumerate() {
                let a = reference
                    .render(sim.data_mut(), c, Passes::ALL)
                    .expect("renders");
                let b = own.render(sim.data_mut(), c, Passes::ALL).expect("renders");
                let f = full
                    .render(sim.data_mut(), c, Passes::ALL)
                    .expect("renders");
                let g = reference_full
                    .render(sim.data_mut(), c, Passes::ALL)
                    .expect("renders");
                // What the two renderers differ by at full detail: the levels of detail may
                // not add to their colours' difference.
                let at_full = compare(
                    (&g, reference_full.objects()),
                    (&f, full.objects()),
                    f32::INFINITY,
                );
                let d = compare(
                    (&a, reference.objects()),
                    (&b, own.objects()),
                    f32::INFINITY,
                );
                // Pixels the coarse twins of static meshes moved: the object differs from
                // the full-detail image and neither side is a person or cyclist (those move,
                // and were drawn coarse before the static batch was).
                let moved = b
                    .segmentation
                    .iter()
                    .zip(&f.segmentation)
                    .filter(|&(&x, &y)| {
                        x != y && !is_person(own.objects(), x) && !is_person(own.objects(), y)
                    })
                    .count();
                eprintln!(
                    "{town_name} camera {cam}: {d:?} ({at_full:?} at full detail), {moved} static \
                     pixels coarsened"
                );
                views += 1;
                coarsened += moved;
                assert!(d.object_pixels <= 12, "{town_name} camera {cam}: {d:?}");
                assert!(d.worst_object.0 <= 12, "{town_name} camera {cam}: {d:?}");
                assert!(
                    d.colour_pixels <= at_full.colour_pixels + 12,
                    "{town_name} camera {cam}: {d:?}, {at_full:?} at full detail"
                );
                assert!(d.mean_colour <= 0.05, "{town_name} camera {cam}: {d:?}");
            }
        }
    }
    assert!(views >= 9, "{views} views");
    assert!(coarsened > 0, "no static mesh was drawn as its coarse twin");
}

#[test]
fn closed_loop_episodes_decide_the_same_with_either_renderer() {
    for (route, deficit) in [
        ("doc_short.toml", DeficitClass::Pedestrian),
        ("red_short.toml", DeficitClass::TrafficLight),
    ] {
        let results = [Renderer::Mujoco, Renderer::Own].map(|renderer| {
            let mut config = noisy(fixture(route), AgentKind::Aggressive, deficit, 0, true);
            config.render.renderer = renderer;
            run(&config, |_, _, _| {}).expect("runs")
        });
        let [a, b] = &results;
        assert_eq!(a.digest, b.digest, "{route}");
        assert_eq!(a.driving_score, b.driving_score, "{route}");
        assert_eq!(
            serde_json::to_value(&a.infractions).expect("json"),
            serde_json::to_value(&b.infractions).expect("json"),
            "{route}"
        );
    }
}

#[test]
fn the_own_renderer_refuses_the_quality_preset_with_a_clear_error() {
    let town = Town::load("downtown").expect("a built-in town");
    let atmosphere = Atmosphere::new(Weather::Clear, Daylight::Noon);
    let source = town.compile(&atmosphere, ActorPool::default(), 1);
    let sim = Simulation::new(source.load().expect("loads"), atmosphere.road_mu).expect("binds");
    let config = RenderConfig {
        preset: RenderPreset::Quality,
        ..OWN
    };
    let e = CameraRenderer::new(sim.model(), config).expect_err("refused");
    assert!(e.to_string().contains("fast preset only"), "{e}");
}

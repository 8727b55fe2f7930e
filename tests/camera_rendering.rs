//! Protects headless rendering: the three cameras give images of the configured size, the
//! segmentation finds known objects where the geometry puts them, depth is metric, both
//! presets render, and bad requests are errors, not crashes.

use rco::kinds::ObjectClass;
use rco::render::{
    CameraRenderer, Passes, RenderConfig, RenderError, RenderPreset, visible_objects,
};
use rco::sim::Simulation;
use rco::stage::test_track;

/// The ego on the outer lane at x = 60 m facing +x: the pedestrian at (70, −6) stands
/// ahead and to the right, 10 m ahead of the centre of mass.
fn sim_before_pedestrian() -> Simulation {
    let track = test_track::build(test_track::DRY_MU);
    let mut sim =
        Simulation::new(track.source.load().expect("loads"), track.road_mu).expect("binds");
    sim.place_ego(60.0, -test_track::LANE_WIDTH_M / 2.0, 0.0);
    sim
}

/// The fast preset at a small size, MuJoCo's renderer, no levels of detail.
fn fast_config(width: u32, height: u32) -> RenderConfig {
    RenderConfig {
        width,
        height,
        preset: RenderPreset::Fast,
        lod: None,
        renderer: Default::default(),
    }
}

#[test]
fn front_camera_sees_the_pedestrian_right_of_centre_at_its_depth() {
    let mut sim = sim_before_pedestrian();
    let mut renderer =
        CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL context");
    let front = sim.ego().cameras[1];
    let frame = renderer
        .render(sim.data_mut(), front, Passes::ALL)
        .expect("renders");
    assert_eq!((frame.width, frame.height), (320, 240));
    assert_eq!(frame.rgb.len(), 320 * 240 * 3);
    assert_eq!(frame.depth_m.len(), 320 * 240);
    assert_eq!(frame.segmentation.len(), 320 * 240);

    let table = renderer.objects();
    let ped = table
        .objects()
        .iter()
        .position(|o| o.name == "pedestrian_0")
        .expect("the pedestrian is an object") as i32;
    let pixels: Vec<usize> = frame
        .segmentation
        .iter()
        .enumerate()
        .filter(|(_, id)| **id == ped)
        .map(|(i, _)| i)
        .collect();
    assert!(pixels.len() > 30, "pedestrian covers {} px", pixels.len());
    let mean_col = pixels.iter().map(|i| (i % 320) as f64).sum::<f64>() / pixels.len() as f64;
    // Bearing atan(4.25 / 8.7) ≈ 26° right of the axis; 100° horizontal field of view.
    let expected_col = 160.0 + 160.0 * (4.25f64 / 8.7).atan().tan() / 50f64.to_radians().tan();
    assert!(
        (mean_col - expected_col).abs() < 20.0,
        "pedestrian at column {mean_col}, expected {expected_col}"
    );
    // The camera is 1.3 m ahead of the centre of mass: 8.7 m to the pedestrian's axis.
    let mut depths: Vec<f32> = pixels.iter().map(|&i| frame.depth_m[i]).collect();
    depths.sort_by(f32::total_cmp);
    let median = depths[depths.len() / 2];
    assert!(
        (8.2..=8.9).contains(&median),
        "median pedestrian depth {median} m"
    );

    // The draw set up the test track's pedestrian as MuJoCo tessellates it: two capsules of
    // 1736 triangles and a sphere of 840 (28 slices, 16 stacks).
    let drawn = renderer.last_triangles();
    assert_eq!(
        drawn.of(ObjectClass::Pedestrian),
        2 * 1736 + 840,
        "{drawn:?}"
    );
    assert!(
        drawn.total() > drawn.of(ObjectClass::Pedestrian),
        "{drawn:?}"
    );

    let visible = visible_objects(&frame.segmentation, table);
    let classes: Vec<ObjectClass> = visible.iter().map(|v| v.class).collect();
    for class in [
        ObjectClass::Road,
        ObjectClass::Pedestrian,
        ObjectClass::Building,
        ObjectClass::Vegetation,
        ObjectClass::RoadMarking,
    ] {
        assert!(
            classes.contains(&class),
            "{class:?} missing from {classes:?}"
        );
    }
    let total: u64 = visible.iter().map(|v| v.pixels).sum();
    let sky = frame.segmentation.iter().filter(|id| **id < 0).count() as u64;
    assert_eq!(total + sky, 320 * 240);
    // The sky is in the top half, the road in the bottom half.
    assert!(frame.segmentation[..320].iter().all(|id| *id < 0));
}

#[test]
fn left_and_right_cameras_look_sideways() {
    let mut sim = sim_before_pedestrian();
    let mut renderer =
        CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL context");
    let [left, _, right] = sim.ego().cameras;
    let see = |renderer: &mut CameraRenderer, sim: &mut Simulation, cam| {
        let frame = renderer
            .render(sim.data_mut(), cam, Passes::ALL)
            .expect("renders");
        visible_objects(&frame.segmentation, renderer.objects())
    };
    let right_view = see(&mut renderer, &mut sim, right);
    // Buildings stand right of the bottom straight; the right camera sees them.
    assert!(
        right_view.iter().any(|v| v.class == ObjectClass::Building),
        "{right_view:?}"
    );
    let left_view = see(&mut renderer, &mut sim, left);
    assert!(
        left_view.iter().all(|v| v.name != "pedestrian_0"),
        "the pedestrian is right, not left"
    );
}

#[test]
fn quality_preset_and_other_resolutions_render() {
    let mut sim = sim_before_pedestrian();
    let config = RenderConfig {
        width: 160,
        height: 120,
        preset: RenderPreset::Quality,
        lod: None,
        renderer: Default::default(),
    };
    let mut renderer = CameraRenderer::new(sim.model(), config).expect("EGL context");
    let front = sim.ego().cameras[1];
    let frame = renderer
        .render(sim.data_mut(), front, Passes::RGB)
        .expect("renders");
    assert_eq!(frame.rgb.len(), 160 * 120 * 3);
    assert!(frame.depth_m.is_empty() && frame.segmentation.is_empty());
    // Not a blank image: the sky is bright, the road dark.
    let top = &frame.rgb[..160 * 3];
    let bottom = &frame.rgb[frame.rgb.len() - 160 * 3..];
    let mean = |px: &[u8]| px.iter().map(|v| f64::from(*v)).sum::<f64>() / px.len() as f64;
    assert!(
        mean(top) > mean(bottom) + 40.0,
        "top {} bottom {}",
        mean(top),
        mean(bottom)
    );
}

#[test]
fn bad_requests_are_errors() {
    let mut sim = sim_before_pedestrian();
    let zero = RenderConfig {
        width: 0,
        height: 240,
        preset: RenderPreset::Fast,
        lod: None,
        renderer: Default::default(),
    };
    assert!(matches!(
        CameraRenderer::new(sim.model(), zero),
        Err(RenderError::BadResolution { .. })
    ));
    let mut renderer =
        CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL context");
    let err = renderer
        .render(sim.data_mut(), 99, Passes::RGB)
        .unwrap_err();
    assert!(
        matches!(err, RenderError::NoSuchCamera { id: 99, .. }),
        "{err}"
    );
}

/// Several episodes render at once in one process (the test harness's threads, a suite's
/// workers): renderers opened, used and closed on many threads at the same time give the
/// same pixels as one alone, and never crash the process.
#[test]
fn renderers_on_many_threads_at_once_agree_and_do_not_crash() {
    const THREADS: usize = 4;
    const ROUNDS: usize = 6;
    let config = fast_config(96, 72);
    let alone = {
        let mut sim = sim_before_pedestrian();
        let front = sim.ego().cameras[1];
        let mut renderer = CameraRenderer::new(sim.model(), config).expect("EGL context");
        renderer
            .render(sim.data_mut(), front, Passes::ALL)
            .expect("renders")
    };
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..THREADS)
            .map(|_| {
                scope.spawn(|| {
                    let mut sim = sim_before_pedestrian();
                    let front = sim.ego().cameras[1];
                    (0..ROUNDS)
                        .map(|_| {
                            let mut renderer =
                                CameraRenderer::new(sim.model(), config).expect("EGL context");
                            let frame = renderer
                                .render(sim.data_mut(), front, Passes::ALL)
                                .expect("renders");
                            (
                                frame.rgb == alone.rgb,
                                frame.segmentation == alone.segmentation,
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for worker in workers {
            let rounds = worker.join().expect("the rendering thread ends");
            assert!(
                rounds.iter().all(|&(rgb, seg)| rgb && seg),
                "frames differ from the one rendered alone: {rounds:?}"
            );
        }
    });
}

/// Contexts made and freed on several threads while the others draw and read back: the
/// pattern of a suite's workers or two tests starting episodes at once, each with three
/// cameras. A crash here is a SIGSEGV of the whole test binary. Heavy: about two minutes.
#[test]
#[ignore = "heavy: six threads making, drawing with and freeing 40 renderers each; run with --ignored"]
fn contexts_made_and_freed_beside_draws_do_not_crash() {
    const THREADS: usize = 6;
    const ROUNDS: usize = 40;
    const FRAMES: usize = 3;
    let config = fast_config(160, 120);
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..THREADS)
            .map(|t| {
                scope.spawn(move || {
                    let mut sim = sim_before_pedestrian();
                    let camera = sim.ego().cameras[t % 3];
                    let mut pixels = 0;
                    for _ in 0..ROUNDS {
                        let mut renderer =
                            CameraRenderer::new(sim.model(), config).expect("EGL context");
                        for _ in 0..FRAMES {
                            let frame = renderer
                                .render(sim.data_mut(), camera, Passes::ALL)
                                .expect("renders");
                            pixels += frame.rgb.len() / 3;
                        }
                    }
                    pixels
                })
            })
            .collect();
        for worker in workers {
            let pixels = worker.join().expect("the rendering thread ends");
            assert_eq!(pixels, ROUNDS * FRAMES * 160 * 120);
        }
    });
}

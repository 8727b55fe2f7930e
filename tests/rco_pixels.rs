//! Protects LLM-RCO's view of the frames: deficit regions are found from the painted pixels
//! alone (they match what the painter painted, and clean renders at noon and at night have
//! none), and its decisions depend only on what the frames show — the same mask over a
//! pedestrian, over the same pedestrian turned, or over nothing gives the same hazards, plan
//! and actuator commands.

use std::sync::Arc;

use rco::agent::{MapPriors, Navigation, Observation};
use rco::deficit::{
    DeficitClass, DeficitConfig, DeficitFill, DeficitPainter, DeficitPattern, PixelBox,
    instance_boxes,
};
use rco::kinds::ObjectClass;
use rco::perception::{CameraView, Perception};
use rco::rco::hazard_inference::HazardInferenceRequest;
use rco::rco::reasoner::Reasoner;
use rco::rco::rules::RulesReasoner;
use rco::rco::scene::{FrameView, NavigationBrief, Surroundings};
use rco::rco::{Rco, RcoConfig};
use rco::render::{CameraFrame, CameraRenderer, Passes, Pinhole, RenderConfig};
use rco::route::Route;
use rco::sim::Simulation;
use rco::stage::test_track;
use rco::stage::town_world::TownWorld;
use rco::vehicle::Action;

fn fixture(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/").to_owned() + name
}

#[test]
fn regions_found_in_the_pixels_match_the_painted_masks() {
    let track = test_track::build(test_track::DRY_MU);
    let mut sim =
        Simulation::new(track.source.load().expect("loads"), track.road_mu).expect("binds");
    sim.place_ego(60.0, -test_track::LANE_WIDTH_M / 2.0, 0.0);
    let mut renderer = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
    let cam = sim.ego().cameras[1];
    let frame = renderer
        .render(sim.data_mut(), cam, Passes::PERCEPTION)
        .expect("renders");
    let detector = RcoConfig::default().detector;
    assert!(
        detector
            .regions(&frame.rgb, frame.width, frame.height)
            .is_empty(),
        "a clean frame shows a deficit"
    );
    for fill in [DeficitFill::Black, DeficitFill::Noise] {
        let painter = DeficitPainter::new(DeficitConfig {
            class: DeficitClass::Pedestrian,
            pattern: DeficitPattern::Consistent,
            fill,
            margin_px: 3,
            seed: 5,
        });
        let mut f = frame.clone();
        let painted = painter.paint(&mut f, renderer.objects(), 1, 0);
        assert_eq!(painted.regions.len(), 1);
        let found = detector.regions(&f.rgb, f.width, f.height);
        assert_eq!(found.len(), 1, "{fill:?}: {found:?}");
        let (a, b) = (painted.regions[0], found[0]);
        let tolerance = if fill == DeficitFill::Black { 0 } else { 4 };
        for (x, y) in [(a.x0, b.x0), (a.y0, b.y0), (a.x1, b.x1), (a.y1, b.y1)] {
            assert!(
                x.abs_diff(y) <= tolerance,
                "{fill:?}: painted {a:?}, found {b:?}"
            );
        }
    }
}

/// A route file like `base` with another weather and daylight.
fn variant(base: &str, weather: &str, daylight: &str) -> tempfile::NamedTempFile {
    let text = std::fs::read_to_string(fixture(base)).expect("fixture");
    let text = text
        .replace("weather = \"clear\"", &format!("weather = \"{weather}\""))
        .replace("daylight = \"noon\"", &format!("daylight = \"{daylight}\""));
    let file = tempfile::Builder::new()
        .suffix(".toml")
        .tempfile()
        .expect("temp file");
    std::fs::write(file.path(), text).expect("write");
    file
}

fn world(route: &str) -> TownWorld {
    let (route, town) = Route::load(route).expect("route");
    let mut w = TownWorld::new(route, Arc::new(town), None, 0).expect("world");
    for _ in 0..20 {
        w.step(Action::FULL_BRAKE).expect("steps");
    }
    w
}

fn render_all(w: &mut TownWorld, r: &mut CameraRenderer) -> Vec<(CameraFrame, Pinhole)> {
    let cams = w.sim.ego().cameras;
    cams.iter()
        .map(|&cam| {
            let pose = Pinhole::world_from_camera(w.sim.data(), cam, 320, 240);
            let f = r
                .render(w.sim.data_mut(), cam, Passes::PERCEPTION)
                .expect("renders");
            (f, pose)
        })
        .collect()
}

#[test]
fn clean_town_renders_have_no_regions_at_noon_or_at_night() {
    let detector = RcoConfig::default().detector;
    let night = variant("doc_short.toml", "hard_rain", "night");
    for route in [
        fixture("doc_short.toml"),
        night.path().display().to_string(),
    ] {
        let mut w = world(&route);
        let mut r = CameraRenderer::new(w.sim.model(), RenderConfig::default()).expect("EGL");
        for (ci, (f, _)) in render_all(&mut w, &mut r).iter().enumerate() {
            let found = detector.regions(&f.rgb, f.width, f.height);
            assert!(found.is_empty(), "{route} camera {ci}: {found:?}");
        }
    }
}

/// Moves actor `i` to `at` (world) with `yaw`, and updates the kinematics for rendering.
fn place(w: &mut TownWorld, i: usize, at: [f64; 2], yaw: f64) {
    let mocap = w.traffic.actors[i].mocap;
    w.sim.set_mocap_pose(mocap, at[0], at[1], 0.0, yaw);
    w.sim.data_mut().forward();
}

#[test]
fn decisions_do_not_depend_on_what_the_mask_hides() {
    let mut w = world(&fixture("doc_short.toml"));
    let mut r = CameraRenderer::new(w.sim.model(), RenderConfig::default()).expect("EGL");
    let ped = w
        .traffic
        .actors
        .iter()
        .position(|a| a.class == ObjectClass::Pedestrian)
        .expect("the scenario's pedestrian");
    let ego = w.sim.ego_state();
    let (s, c) = ego.yaw_rad.sin_cos();
    // 12 m ahead of the car, 1 m right of its centre line: on the path.
    let spot = [ego.x_m + 12.0 * c + 1.0 * s, ego.y_m + 12.0 * s - 1.0 * c];
    let far = [ego.x_m - 400.0 * c, ego.y_m - 400.0 * s];
    let scenes = [(spot, 0.0), (spot, 1.3), (far, 0.0)];
    // One box that covers the pedestrian in every pose, grown by 4 px.
    let mut cover: Option<PixelBox> = None;
    for &(at, yaw) in &scenes[..2] {
        place(&mut w, ped, at, yaw);
        let frames = render_all(&mut w, &mut r);
        let boxes = instance_boxes(&frames[1].0, r.objects(), ObjectClass::Pedestrian);
        assert_eq!(boxes.len(), 1, "the pedestrian shows in the front camera");
        for (ci, (f, _)) in frames.iter().enumerate() {
            if ci != 1 {
                assert!(
                    instance_boxes(f, r.objects(), ObjectClass::Pedestrian).is_empty(),
                    "camera {ci} sees the pedestrian too"
                );
            }
        }
        let b = boxes[0].1;
        cover = Some(match cover {
            None => b,
            Some(c) => PixelBox {
                x0: c.x0.min(b.x0),
                y0: c.y0.min(b.y0),
                x1: c.x1.max(b.x1),
                y1: c.y1.max(b.y1),
            },
        });
    }
    let cover = cover.expect("a box");
    let cover = PixelBox {
        x0: cover.x0 - 4,
        y0: cover.y0 - 4,
        x1: cover.x1 + 4,
        y1: cover.y1 + 4,
    };
    let perception = Perception::new(Default::default());
    let nav = Navigation::new(
        &w.route.plan,
        &w.town.network,
        w.route_progress_m(),
        MapPriors::None,
    );
    let mut outcomes = Vec::new();
    for &(at, yaw) in &scenes {
        place(&mut w, ped, at, yaw);
        let ego = w.sim.ego_state();
        let mut frames = render_all(&mut w, &mut r);
        // Paint the same box black in the front camera.
        let (front, _) = &mut frames[1];
        let mut mask = vec![false; (front.width * front.height) as usize];
        for y in cover.y0..cover.y1 {
            for x in cover.x0..cover.x1 {
                let i = (y * front.width + x) as usize;
                mask[i] = true;
                front.rgb[i * 3..i * 3 + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
        let mut detections = Vec::new();
        for (ci, (f, pose)) in frames.iter().enumerate() {
            let m = if ci == 1 { mask.clone() } else { vec![] };
            detections.extend(perception.detect(f, &m, r.objects(), pose, &ego, ci, 0));
        }
        assert!(
            detections
                .iter()
                .all(|d| d.class != ObjectClass::Pedestrian),
            "the pedestrian is hidden"
        );
        let inputs: Vec<CameraView> = frames
            .iter()
            .enumerate()
            .map(|(camera, (f, pose))| CameraView {
                camera,
                world_from_camera: *pose,
                car_from_camera: pose.relative_to_car([ego.x_m, ego.y_m], ego.yaw_rad),
                frame: f.clone(),
                painted_regions: vec![],
                clean_rgb: None,
            })
            .collect();
        let mut rco = Rco::new(
            RcoConfig::default(),
            Box::new(RulesReasoner),
            w.route.spec.weather,
            w.route.spec.daylight,
        );
        let view: FrameView = rco.frame_view(0, 1.0, &ego, &inputs, &detections, None);
        assert_eq!(view.regions.len(), 1, "{:?}", view.regions);
        // The reasoner's hazard inference on this frame.
        let request = HazardInferenceRequest {
            frames: vec![view.clone()],
            navigation: NavigationBrief::new(&nav, &ego, nav.path.point_at(nav.progress_m + 6.0)),
            surroundings: Surroundings::new(
                w.route.spec.weather,
                w.route.spec.daylight,
                &view.detections,
            ),
            ego: (&ego).into(),
        };
        let hazards = RulesReasoner.hazard_inference(&request).expect("reply");
        // The whole machine over two ticks.
        rco.observe(1.0, &ego, &inputs, &detections, None);
        let mut actions = Vec::new();
        for k in 0..2 {
            let obs = Observation {
                time_s: 1.0 + 0.05 * f64::from(k),
                dt_s: 0.05,
                ego,
                detections: &detections,
                perception_frame: 0,
                views: &[],
                stop_line_m: None,
                navigation: &nav,
                privileged: None,
            };
            let a = rco.act(&obs, Action::FULL_BRAKE);
            actions.push([a.throttle, a.brake, a.steer]);
        }
        outcomes.push((
            serde_json::to_string(&view.regions).expect("json"),
            serde_json::to_string(&hazards).expect("json"),
            serde_json::to_string(rco.trace()).expect("json"),
            actions,
        ));
    }
    assert!(
        outcomes[0].1.contains("stop-observe-move"),
        "a hidden object on the path 12 m ahead stops the car: {}",
        outcomes[0].1
    );
    for o in &outcomes[1..] {
        assert_eq!(o, &outcomes[0]);
    }
}

//! Protects cutting the towns' flat features (road surfaces, markings, sidewalks) into tiles:
//! on every built-in grid town and at several poses, the three cameras see the same objects
//! of the classes perception reports, with the same pixel counts, as with each feature one
//! town-wide mesh; and hardly any pixel of colour, depth or segmentation differs.
//!
//! Why a tolerance at all: MuJoCo stores each mesh's vertices in single precision about the
//! mesh's own centre, so a tile's vertices round differently from the same vertices in a
//! town-wide mesh (a few micrometres at a kilometre). So lighting rounds some colours a level
//! up or down; an edge that passes that close to a pixel centre may flip the pixel; and where
//! two flat layers lie at the same height (a kerbless sidewalk piece on the ground, bike-lane
//! paint level with the asphalt) which one a pixel shows depends on rounding and draw order,
//! as it did before (depth fighting). The bounds: detected objects and their names the same,
//! their pixel counts within 2 px + 0.5 %, and under 0.1 % of all pixels differing in class,
//! depth (by more than 1 cm) or colour (by more than 2 levels).

use std::sync::Arc;

use rco::kinds::atmosphere::Atmosphere;
use rco::perception::DETECTED;
use rco::render::{CameraFrame, CameraRenderer, Passes, RenderConfig, visible_objects};
use rco::route::Route;
use rco::sim::Simulation;
use rco::town::{ActorPool, Town};

/// The model of `town` with its flat features cut into tiles of `tile_m`.
fn world(town: &Town, tile_m: f64) -> Simulation {
    let model = town
        .compile_tiled(&Atmosphere::default(), ActorPool::default(), 1, tile_m)
        .load()
        .expect("compiles");
    Simulation::new(model, 0.9).expect("binds")
}

fn frames(sim: &mut Simulation, pose: [f64; 3]) -> (Vec<CameraFrame>, CameraRenderer) {
    sim.place_ego(pose[0], pose[1], pose[2]);
    let mut renderer = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
    let cams = sim.ego().cameras;
    let out = cams
        .iter()
        .map(|&c| {
            renderer
                .render(sim.data_mut(), c, Passes::ALL)
                .expect("renders")
        })
        .collect();
    (out, renderer)
}

/// Poses along a route of the town: (x, y, heading).
fn poses(route_id: &str) -> Vec<[f64; 3]> {
    let (route, _) = Route::load(route_id).expect("loads");
    let path = &route.plan.path;
    let length = path.length_m();
    (1..=4)
        .map(|k| {
            let s = length * f64::from(k) / 5.0;
            let [x, y] = path.point_at(s);
            let [x2, y2] = path.point_at(s + 1.0);
            [x, y, (y2 - y).atan2(x2 - x)]
        })
        .collect()
}

#[test]
fn tiled_flat_features_change_no_detection_and_almost_no_pixel() {
    for (town_name, route_id) in [
        ("downtown", "downtown_05"),
        ("suburb", "suburb_01"),
        ("arterial", "arterial_01"),
    ] {
        let town = Arc::new(Town::load(town_name).expect("loads"));
        let mut whole = world(&town, f64::INFINITY);
        let mut tiled = world(&town, rco::town::compile::FLAT_TILE_M);
        assert!(
            tiled.model().ngeom() > whole.model().ngeom() + 5,
            "{town_name}: the tiles must be separate geoms"
        );
        let (mut pixels, mut differing) = (0usize, [0usize; 3]);
        for pose in poses(route_id) {
            let (a, ra) = frames(&mut whole, pose);
            let (b, rb) = frames(&mut tiled, pose);
            for (ci, (fa, fb)) in a.iter().zip(&b).enumerate() {
                let detected = |f: &CameraFrame, r: &CameraRenderer| {
                    let mut v: Vec<(String, u64)> = visible_objects(&f.segmentation, r.objects())
                        .into_iter()
                        .filter(|o| DETECTED.contains(&o.class))
                        .map(|o| (o.name, o.pixels))
                        .collect();
                    v.sort();
                    v
                };
                let (da, db) = (detected(fa, &ra), detected(fb, &rb));
                assert_eq!(da.len(), db.len(), "{town_name} {pose:?} camera {ci}");
                for ((na, pa), (nb, pb)) in da.iter().zip(&db) {
                    assert_eq!(na, nb, "{town_name} {pose:?} camera {ci}");
                    assert!(
                        pa.abs_diff(*pb) <= 2 + pa / 200,
                        "{town_name} {pose:?} camera {ci}: {na} {pa} px against {pb}"
                    );
                }
                pixels += fa.segmentation.len();
                // Lighting rounds the same colour a level up or down here and there.
                differing[0] += fa
                    .rgb
                    .chunks(3)
                    .zip(fb.rgb.chunks(3))
                    .filter(|(x, y)| x.iter().zip(*y).any(|(p, q)| p.abs_diff(*q) > 2))
                    .count();
                differing[1] += fa
                    .depth_m
                    .iter()
                    .zip(&fb.depth_m)
                    .filter(|(x, y)| (**x - **y).abs() > 0.01)
                    .count();
                // Segmentation by class: a tile is another object of the same class.
                differing[2] += fa
                    .segmentation
                    .iter()
                    .zip(&fb.segmentation)
                    .filter(|&(&x, &y)| {
                        ra.objects().class_of_pixel(x) != rb.objects().class_of_pixel(y)
                    })
                    .count();
            }
        }
        println!(
            "{town_name}: of {pixels} px, {differing:?} differ (colour by more than 2 levels, \
             depth by more than 1 cm, class)"
        );
        for d in differing {
            assert!(d * 1000 < pixels, "{town_name}: {d} of {pixels} px differ");
        }
    }
}

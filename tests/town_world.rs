//! Protects the route worlds: each object class appears in the front camera's segmentation
//! where the geometry puts it, scenarios trigger as the ego drives the route, the privileged
//! world state reports the actors, and a route episode with traffic is deterministic (golden
//! digest).
//!
//! To re-make the golden digest after a deliberate change to towns, traffic or physics, run
//! `RCO_BLESS=1 cargo test --release --test town_world -- --nocapture golden` and copy the
//! printed digest into `GOLDEN_TRAFFIC_DIGEST`.

use std::sync::Arc;

use rco::control::PathFollower;
use rco::kinds::ObjectClass;
use rco::kinds::atmosphere::Atmosphere;
use rco::render::frustum::Culled;
use rco::render::{CameraFrame, CameraRenderer, Passes, RenderConfig, visible_objects};
use rco::route::Route;
use rco::sim::Simulation;
use rco::stage::town_world::TownWorld;
use rco::town::{ActorPool, Town};
use rco::traffic::{Density, Motion, Traffic};
use rco::vehicle::Action;

const GOLDEN_TRAFFIC_DIGEST: &str =
    "cc347a95b178c9445dc6dde7a4b0373dbcc27fa64131610c2ff8812c47cfd46b";

/// Per class (or per object name): pixels and mean image column.
type Seen<K> = Vec<(K, u64, f64)>;

/// A town with a `pool` of actors, the ego at (x, y, heading in degrees) and the `place`d
/// actors parked (class, position, heading in radians), its state computed: ready to render.
fn staged(
    town: &str,
    pool: ActorPool,
    ego: [f64; 3],
    place: &[(ObjectClass, [f64; 2], f64)],
) -> Simulation {
    let town = Arc::new(Town::load(town).expect("loads"));
    let model = town
        .compile(&Atmosphere::default(), pool, 1)
        .load()
        .expect("compiles");
    let mut sim = Simulation::new(model, 0.9).expect("binds");
    sim.place_ego(ego[0], ego[1], ego[2].to_radians());
    let mut traffic = Traffic::spawn(
        town.clone(),
        &sim,
        pool,
        Density::None,
        1,
        [ego[0], ego[1]],
        ActorPool::default(),
    )
    .expect("spawns");
    for (class, at, yaw) in place {
        let actor = traffic.reserved(*class, 1)[0];
        traffic.activate(
            actor,
            Motion::Parked {
                at: *at,
                yaw_rad: *yaw,
            },
        );
    }
    let state = sim.ego_state();
    traffic.step(&mut sim, &state);
    sim.data_mut().forward();
    sim
}

/// The front camera's classes, with pixel counts and mean column, from an ego pose; and the
/// same per object name.
fn front_view(
    town: &str,
    ego: [f64; 3],
    place: &[(ObjectClass, [f64; 2], f64)],
) -> (Seen<ObjectClass>, Seen<String>) {
    let pool = ActorPool {
        vehicles: 1,
        pedestrians: 1,
        bicycles: 1,
    };
    let mut sim = staged(town, pool, ego, place);
    let mut renderer = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
    let front = sim.ego().cameras[1];
    let frame = renderer
        .render(sim.data_mut(), front, Passes::ALL)
        .expect("renders");
    let objects = renderer.objects();
    let mut out: Vec<(ObjectClass, u64, f64)> = Vec::new();
    let mut by_name = Vec::new();
    for v in visible_objects(&frame.segmentation, objects) {
        let idx = objects
            .objects()
            .iter()
            .position(|o| o.name == v.name)
            .expect("object") as i32;
        let cols: Vec<usize> = frame
            .segmentation
            .iter()
            .enumerate()
            .filter(|(_, s)| **s == idx)
            .map(|(i, _)| i % 320)
            .collect();
        let mean = cols.iter().sum::<usize>() as f64 / cols.len().max(1) as f64;
        by_name.push((v.name.clone(), v.pixels, mean));
        match out.iter_mut().find(|(c, _, _)| *c == v.class) {
            Some(e) => {
                e.2 = (e.2 * e.1 as f64 + mean * v.pixels as f64) / (e.1 + v.pixels) as f64;
                e.1 += v.pixels;
            }
            None => out.push((v.class, v.pixels, mean)),
        }
    }
    (out, by_name)
}

#[test]
fn frustum_culling_changes_no_pixel() {
    // Downtown with parked cars and an actor of each class near the ego: every camera drops
    // the geoms it cannot see, and its colour, depth and segmentation stay the same.
    let pool = ActorPool {
        vehicles: 2,
        pedestrians: 2,
        bicycles: 1,
    };
    let mut sim = staged(
        "downtown",
        pool,
        [60.0, -1.75, 0.0],
        &[
            (ObjectClass::Vehicle, [75.0, -1.75], 0.0),
            (ObjectClass::Pedestrian, [70.0, 4.0], 1.57),
            (ObjectClass::Bicycle, [66.0, -4.0], 0.0),
            (ObjectClass::Vehicle, [40.0, -1.75], 0.0),
        ],
    );
    let mut renderer = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
    for cam in sim.ego().cameras {
        let (dropped, full) = culling_changes_no_pixel(&mut renderer, &mut sim, cam);
        assert_eq!(renderer.culled_geoms(), 0);
        assert!(dropped.total() > 50, "camera {cam} culled only {dropped:?}");
        assert!(
            visible_objects(&full.segmentation, renderer.objects()).len() > 3,
            "camera {cam} sees too little for the comparison to mean anything"
        );
    }
}

/// Renders camera `cam` with culling on and then off, asserts colour, depth and segmentation
/// are the same, and returns what culling dropped and the unculled frame.
fn culling_changes_no_pixel(
    renderer: &mut CameraRenderer,
    sim: &mut Simulation,
    cam: usize,
) -> (Culled, CameraFrame) {
    renderer.set_frustum_culling(true);
    let culled = renderer
        .render(sim.data_mut(), cam, Passes::ALL)
        .expect("renders");
    let dropped = renderer.culled();
    renderer.set_frustum_culling(false);
    let full = renderer
        .render(sim.data_mut(), cam, Passes::ALL)
        .expect("renders");
    assert!(culled.rgb == full.rgb, "camera {cam}: colour differs");
    assert!(
        culled.depth_m == full.depth_m,
        "camera {cam}: depth differs"
    );
    assert!(
        culled.segmentation == full.segmentation,
        "camera {cam}: segmentation differs"
    );
    (dropped, full)
}

#[test]
fn actors_waiting_under_the_ground_are_culled_and_change_no_pixel() {
    // Looking back along the road toward the origin, under which the inactive actors wait
    // (50 m down, 80–100 m ahead: inside the front camera's frustum, behind the ground).
    let pool = ActorPool {
        vehicles: 4,
        pedestrians: 6,
        bicycles: 2,
    };
    let mut sim = staged(
        "downtown",
        pool,
        [95.0, -1.75, 180.0],
        &[(ObjectClass::Pedestrian, [80.0, 4.0], 1.57)],
    );
    let mut renderer = CameraRenderer::new(sim.model(), RenderConfig::default()).expect("EGL");
    let cam = sim.ego().cameras[1];
    let (dropped, _) = culling_changes_no_pixel(&mut renderer, &mut sim, cam);
    // 4 cars × 2 boxes, 5 waiting pedestrians × 3, 2 bicycles × 5 are all under the ground.
    let under = dropped.under_ground;
    assert!(under >= 20, "only {under} geoms culled under the ground");
}

fn find(view: &[(ObjectClass, u64, f64)], class: ObjectClass) -> (u64, f64) {
    view.iter()
        .find(|(c, _, _)| *c == class)
        .map_or((0, f64::NAN), |(_, p, m)| (*p, *m))
}

#[test]
fn every_class_appears_in_the_front_camera_where_placed() {
    // Arterial, eastbound kerb lane: a car ahead in the lane, a pedestrian ahead-left, a
    // cyclist ahead-right in the bike lane.
    let (view, _) = front_view(
        "arterial",
        [100.0, -5.25, 0.0],
        &[
            (ObjectClass::Vehicle, [118.0, -5.25], 0.0),
            (ObjectClass::Pedestrian, [112.0, -1.0], 1.57),
            (ObjectClass::Bicycle, [113.0, -7.9], 0.0),
        ],
    );
    let (car, car_col) = find(&view, ObjectClass::Vehicle);
    let (ped, ped_col) = find(&view, ObjectClass::Pedestrian);
    let (bike, bike_col) = find(&view, ObjectClass::Bicycle);
    assert!(
        car > 100 && (car_col - 160.0).abs() < 25.0,
        "car {car} px at column {car_col}"
    );
    assert!(
        ped > 40 && ped_col < 160.0,
        "pedestrian {ped} px at column {ped_col}"
    );
    assert!(
        bike > 40 && bike_col > 160.0,
        "bicycle {bike} px at column {bike_col}"
    );
    for class in [
        ObjectClass::Road,
        ObjectClass::RoadMarking,
        ObjectClass::Sidewalk,
        ObjectClass::Building,
    ] {
        assert!(find(&view, class).0 > 0, "{class:?} missing: {view:?}");
    }
    // Approaching the signal at a300: the head for this approach hangs ahead, right of centre.
    let arterial = Town::load("arterial").expect("loads");
    let (si, plan) = arterial
        .network
        .signals
        .iter()
        .enumerate()
        .find(|(_, p)| arterial.network.nodes[p.node].spec.id == "a300")
        .expect("signal");
    let ai = plan
        .approaches
        .iter()
        .position(|(_, d)| d[0] > 0.9)
        .expect("eastbound approach");
    let (view, names) = front_view("arterial", [272.0, -5.25, 0.0], &[]);
    assert!(find(&view, ObjectClass::TrafficLight).0 > 15, "{view:?}");
    let head = names
        .iter()
        .find(|(n, _, _)| *n == format!("traffic_light_{si}_{ai}"))
        .expect("our head is in view");
    // It hangs over the middle of the two eastbound lanes: 1.75 m left of this kerb lane,
    // about 38 m ahead of the camera, so a few pixels left of centre.
    let expected = 160.0 - 160.0 * (1.75f64 / 38.0) / 50f64.to_radians().tan();
    assert!(
        head.1 >= 8 && (head.2 - expected).abs() < 10.0,
        "our head: {} px at column {} (expected {expected})",
        head.1,
        head.2
    );
    // Approaching the all-way stop at s0_1 in the suburb: the sign stands ahead on the right.
    let (view, _) = front_view("suburb", [148.0, -1.75, 0.0], &[]);
    let (sign, sign_col) = find(&view, ObjectClass::StopSign);
    assert!(
        sign > 30 && sign_col > 160.0,
        "stop sign {sign} px at column {sign_col}"
    );
    assert!(
        find(&view, ObjectClass::Vegetation).0 > 0,
        "street trees missing: {view:?}"
    );
}

/// Drives a route with the privileged path follower, slowing for actors just ahead.
fn drive(route_id: &str, density: Density, seconds: f64) -> TownWorld {
    let (route, town) = Route::load(route_id).expect("loads");
    let mut world = TownWorld::new(route, Arc::new(town), Some(density), 5).expect("builds");
    let mut follower = PathFollower::for_sedan(world.sim.sedan());
    let dt = 0.05;
    let per = (dt / world.sim.timestep_s()).round() as u64;
    let mut action = Action::default();
    while world.sim.time_s() < seconds
        && world.route_progress_m() < world.route.plan.length_m() - 10.0
    {
        if world.sim.steps().is_multiple_of(per) {
            let ego = world.sim.ego_state();
            let ahead_blocked = world.world_state().actors.iter().any(|a| {
                let dx = a.position_m[0] - ego.x_m;
                let dy = a.position_m[1] - ego.y_m;
                let lon = dx * ego.yaw_rad.cos() + dy * ego.yaw_rad.sin();
                let lat = -dx * ego.yaw_rad.sin() + dy * ego.yaw_rad.cos();
                lon > 0.0 && lon < 14.0 && lat.abs() < 2.2
            });
            let target = if ahead_blocked { 0.0 } else { 9.0 };
            action = follower.action(&world.route.plan.path, &ego, target, dt);
        }
        world.step(action).expect("steps");
    }
    world
}

#[test]
fn scenarios_trigger_along_their_routes() {
    for id in ["downtown_01", "suburb_01", "arterial_01"] {
        let world = drive(id, Density::None, 400.0);
        let kinds: Vec<_> = world.scenario_events().iter().map(|e| e.kind).collect();
        let want: Vec<_> = world.route.spec.scenarios.iter().map(|s| s.kind).collect();
        let ego = world.sim.ego_state();
        let near: Vec<_> = world
            .world_state()
            .actors
            .into_iter()
            .filter(|a| (a.position_m[0] - ego.x_m).hypot(a.position_m[1] - ego.y_m) < 20.0)
            .collect();
        assert!(
            world.route_progress_m() > world.route.plan.length_m() * 0.9,
            "{id}: progress {} of {}; ego {ego:?}; near {near:?}",
            world.route_progress_m(),
            world.route.plan.length_m()
        );
        for k in &want {
            assert!(
                kinds.contains(k) || *k == rco::route::ScenarioKind::SlowLeadVehicle,
                "{id}: {k:?} never triggered ({kinds:?})"
            );
        }
        if want.contains(&rco::route::ScenarioKind::SlowLeadVehicle) {
            assert!(
                world
                    .world_state()
                    .actors
                    .iter()
                    .any(|a| a.class == ObjectClass::Vehicle)
            );
        }
    }
}

#[test]
fn route_episode_with_traffic_is_deterministic_golden() {
    let digest = |_: ()| {
        let world = drive("suburb_02", Density::Medium, 12.0);
        (world.sim.state_digest(), world.world_state().actors.len())
    };
    let (a, n) = digest(());
    let (b, _) = digest(());
    assert_eq!(a, b, "same seed, same episode");
    assert!(n > 10, "{n} actors");
    if std::env::var_os("RCO_BLESS").is_some() {
        println!("golden traffic digest: {a}");
        return;
    }
    assert_eq!(
        a, GOLDEN_TRAFFIC_DIGEST,
        "towns, traffic or physics changed; see the module doc"
    );
}

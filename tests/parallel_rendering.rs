//! Protects drawing several cameras at once (`ParallelRenderer`, `RunConfig::render_threads`):
//! on a town with traffic, its colour, depth and segmentation are those of the sequential
//! renderer bit for bit, however many cameras run at once, with MuJoCo's renderer (a context
//! per camera) and with the renderer of its own (all cameras in one context, with and
//! without levels of detail); a bad camera is that camera's error and the others still
//! render; and a closed-loop episode ends in the same state whichever way its cameras are
//! drawn.

use std::sync::Arc;

use rco::closed_loop::{self, RunConfig};
use rco::control::PathFollower;
use rco::render::{
    CameraFrame, CameraRenderer, LodBudget, ParallelRenderer, Passes, RenderConfig, RenderError,
    Renderer,
};
use rco::route::Route;
use rco::stage::town_world::TownWorld;
use rco::traffic::Density;
use rco::vehicle::Action;

/// `downtown_05` with medium traffic, driven `seconds` along its route.
fn driven(seconds: f64) -> TownWorld {
    let (route, town) = Route::load("downtown_05").expect("loads");
    let mut world =
        TownWorld::new(route, Arc::new(town), Some(Density::Medium), 3).expect("builds");
    let mut follower = PathFollower::for_sedan(world.sim.sedan());
    let per = (0.05 / world.sim.timestep_s()).round() as u64;
    let mut action = Action::default();
    while world.sim.time_s() < seconds {
        if world.sim.steps().is_multiple_of(per) {
            let ego = world.sim.ego_state();
            action = follower.action(&world.route.plan.path, &ego, 6.0, 0.05);
        }
        world.step(action).expect("steps");
    }
    world
}

fn same(a: &CameraFrame, b: &CameraFrame) -> bool {
    a.rgb == b.rgb && a.depth_m == b.depth_m && a.segmentation == b.segmentation
}

#[test]
fn cameras_drawn_at_once_give_the_sequential_images_bit_for_bit() {
    same_images_at_once(RenderConfig::default());
}

#[test]
fn the_own_renderers_cameras_in_one_context_give_the_sequential_images_bit_for_bit() {
    let own = RenderConfig {
        renderer: Renderer::Own,
        ..RenderConfig::default()
    };
    same_images_at_once(own);
    same_images_at_once(RenderConfig {
        lod: Some(LodBudget::new(0.5).expect("a budget")),
        ..own
    });
}

/// Three rounds of the three cameras, each drawn alone by [`CameraRenderer`] and at once by
/// [`ParallelRenderer`]s of three and of two, the world driven on between rounds.
fn same_images_at_once(config: RenderConfig) {
    let mut world = driven(4.0);
    let cams = world.sim.ego().cameras;
    let mut sequential = CameraRenderer::new(world.sim.model(), config).expect("EGL");
    let mut three = ParallelRenderer::new(world.sim.model(), config, 3).expect("EGL");
    // Two lanes for three cameras: one batch of two, then one.
    let mut two = ParallelRenderer::new(world.sim.model(), config, 2).expect("EGL");
    assert_eq!((three.lanes(), two.lanes()), (3, 2));
    for round in 0..3 {
        let alone: Vec<CameraFrame> = cams
            .iter()
            .map(|&c| {
                sequential
                    .render(world.sim.data_mut(), c, Passes::ALL)
                    .expect("renders")
            })
            .collect();
        let mut alone_triangles = rco::render::ClassTriangles::default();
        for &c in &cams {
            sequential
                .render(world.sim.data_mut(), c, Passes::ALL)
                .expect("renders");
            alone_triangles.add(&sequential.last_triangles());
        }
        for renderer in [&mut three, &mut two] {
            let frames = renderer.render(world.sim.data_mut(), &cams, Passes::ALL);
            // The same scenes: the same triangles, summed over the cameras.
            assert_eq!(renderer.last_triangles(), alone_triangles);
            assert!(alone_triangles.total() > 0);
            assert_eq!(frames.len(), 3);
            for (ci, (frame, reference)) in frames.into_iter().zip(&alone).enumerate() {
                let frame = frame.expect("renders");
                assert!(
                    same(&frame, reference),
                    "round {round}, camera {ci}, {} at once, {:?}: the images differ",
                    renderer.lanes(),
                    config.renderer
                );
            }
        }
        // The scenes must change between rounds for the comparison to cover motion.
        let before = alone[1].segmentation.clone();
        for _ in 0..100 {
            world.step(Action::new(0.3, 0.0, 0.0)).expect("steps");
        }
        let after = sequential
            .render(world.sim.data_mut(), cams[1], Passes::ALL)
            .expect("renders");
        assert!(after.segmentation != before, "the view did not change");
    }
}

#[test]
fn a_bad_camera_is_its_own_error_and_the_others_render() {
    let mut world = driven(0.5);
    let cams = world.sim.ego().cameras;
    for renderer in [Renderer::Mujoco, Renderer::Own] {
        let config = RenderConfig {
            width: 96,
            height: 72,
            renderer,
            ..RenderConfig::default()
        };
        let mut renderer = ParallelRenderer::new(world.sim.model(), config, 3).expect("EGL");
        let frames = renderer.render(world.sim.data_mut(), &[cams[0], 9999, cams[2]], Passes::ALL);
        assert!(matches!(
            frames[1],
            Err(RenderError::NoSuchCamera { id: 9999, .. })
        ));
        for i in [0, 2] {
            let f = frames[i].as_ref().expect("renders");
            assert_eq!(f.rgb.len(), 96 * 72 * 3, "{:?}", config.renderer);
        }
        // The scene that refused is kept and renders the next time.
        let again = renderer.render(world.sim.data_mut(), &cams, Passes::RGB);
        assert!(again.iter().all(Result::is_ok), "{again:?}");
        assert!(again.iter().flatten().all(|f| f.rgb.len() == 96 * 72 * 3));
    }
}

#[test]
fn an_episode_ends_in_the_same_state_whichever_way_its_cameras_are_drawn() {
    for renderer in [Renderer::Mujoco, Renderer::Own] {
        let run = |render_threads: usize| {
            let config = RunConfig {
                route: "downtown_05".into(),
                max_game_s: Some(12.0),
                render_threads,
                render: RenderConfig {
                    renderer,
                    ..RenderConfig::default()
                },
                ..RunConfig::default()
            };
            closed_loop::run(&config, |_, _, _| {}).expect("runs")
        };
        let at_once = run(0);
        let one_by_one = run(1);
        assert!(
            at_once.perception_frames > 100,
            "{} frames",
            at_once.perception_frames
        );
        assert_eq!(at_once.digest, one_by_one.digest, "{renderer:?}");
        assert_eq!(at_once.perception_frames, one_by_one.perception_frames);
        assert_eq!(at_once.last_decision, one_by_one.last_decision);
    }
}

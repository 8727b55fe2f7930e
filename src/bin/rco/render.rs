//! `rco render`: the three cameras rendered from a pose on the test track or in a town — RGB,
//! segmentation, depth — and the objects each camera sees (`objects.json`).

use std::path::PathBuf;

use anyhow::Context as _;

use rco::kinds::atmosphere::{Atmosphere, Daylight, Weather};
use rco::sim::Simulation;
use rco::stage::test_track;

use rco::cli::RenderArgs;

#[derive(clap::Args, Debug)]
pub struct RenderCommandArgs {
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// A town to render instead of the test track.
    #[arg(long)]
    town: Option<String>,
    /// Ego pose `x,y,yaw_deg` (default: the test track's start, or the town's first lane).
    #[arg(long, value_parser = parse_pose)]
    at: Option<[f64; 3]>,
    /// Weather (towns).
    #[arg(long, value_enum, default_value_t = Weather::Clear)]
    weather: Weather,
    /// Daylight (towns).
    #[arg(long, value_enum, default_value_t = Daylight::Noon)]
    daylight: Daylight,
    #[command(flatten)]
    render: RenderArgs,
}

fn parse_pose(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("expected x,y,yaw_deg: {e}"))?;
    match parts.as_slice() {
        [x, y, yaw] if parts.iter().all(|v| v.is_finite()) => Ok([*x, *y, *yaw]),
        _ => Err("expected three finite numbers x,y,yaw_deg".into()),
    }
}

/// The simulation of the test track or the town, with the ego at the pose asked for.
fn staged(args: &RenderCommandArgs) -> anyhow::Result<Simulation> {
    let atmosphere = Atmosphere::new(args.weather, args.daylight);
    let Some(name) = args.town.as_deref() else {
        let track = test_track::build(test_track::DRY_MU);
        let model = track.source.load().context("loading the test track")?;
        let mut sim = Simulation::new(model, track.road_mu)?;
        let start = track.lane.point_at(0.0);
        let pose = args.at.unwrap_or([start[0], start[1], 0.0]);
        sim.place_ego(pose[0], pose[1], pose[2].to_radians());
        return Ok(sim);
    };
    let town = rco::town::Town::load(name)?;
    let model = town
        .compile(&atmosphere, rco::town::ActorPool::default(), 0)
        .load()
        .context("loading the town")?;
    let mut sim = Simulation::new(model, atmosphere.road_mu)?;
    let pose = match args.at {
        Some(p) => p,
        None => {
            let lane = town
                .network
                .lanes
                .first()
                .context("the town has no lanes")?;
            let p = lane.path.point_at(5.0);
            let q = lane.path.point_at(6.0);
            [p[0], p[1], (q[1] - p[1]).atan2(q[0] - p[0]).to_degrees()]
        }
    };
    sim.place_ego(pose[0], pose[1], pose[2].to_radians());
    Ok(sim)
}

/// Renders the cameras and writes the images and `objects.json`.
pub fn render(args: RenderCommandArgs) -> anyhow::Result<()> {
    let out = &args.out;
    rco::files::check_output_dir(out).context("--out")?;
    let mut sim = staged(&args)?;
    let images = rco::episode::write_camera_images(&mut sim, args.render.config(), out)
        .context("rendering the cameras")?;
    let objects_path = out.join("objects.json");
    let json = serde_json::to_string_pretty(&images.visible)?;
    rco::files::write_atomic(&objects_path, json.as_bytes())?;
    for f in &images.files {
        println!("wrote {f}");
    }
    println!("wrote {}", objects_path.display());
    Ok(())
}

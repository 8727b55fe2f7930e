//! `rco track`: the foundation's drive — the sedan laps the test track with privileged lane
//! following; distance, speeds, lane error, physics rate and the digest.

use std::path::PathBuf;

use anyhow::Context as _;

use rco::stage::test_track;

use rco::cli::RenderArgs;

#[derive(clap::Args, Debug)]
pub struct TrackArgs {
    /// Simulated duration (s).
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Target speed (km/h).
    #[arg(long, default_value_t = 50.0)]
    speed_kmh: f64,
    /// Wet road (μ = 0.6) instead of dry (μ = 0.9).
    #[arg(long)]
    wet: bool,
    /// Directory for the three camera images.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    render: RenderArgs,
}

/// Drives the test track and reports it.
pub fn track(args: TrackArgs) -> anyhow::Result<()> {
    let TrackArgs {
        seconds,
        speed_kmh,
        wet,
        out,
        json,
        render,
    } = args;
    anyhow::ensure!(
        seconds.is_finite() && seconds > 0.0,
        "--seconds must be positive"
    );
    anyhow::ensure!(
        speed_kmh.is_finite() && (0.0..=200.0).contains(&speed_kmh),
        "--speed-kmh must be in 0..=200"
    );
    let config = rco::episode::DriveConfig {
        duration_s: seconds,
        target_speed_mps: speed_kmh / 3.6,
        road_mu: if wet {
            test_track::WET_MU
        } else {
            test_track::DRY_MU
        },
        out_dir: Some(out),
        render: render.config(),
        ..Default::default()
    };
    let report = rco::episode::drive(&config, |t, v| {
        if !json {
            eprintln!("  t = {t:6.1} s  speed = {:5.1} km/h", v * 3.6);
        }
    })
    .context("the test-track episode failed")?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "test track, {:.0} s at {speed_kmh:.0} km/h target:",
        report.game_time_s
    );
    println!(
        "  distance        {:8.1} m  ({:.2} laps)",
        report.distance_m, report.laps
    );
    println!(
        "  mean speed      {:8.1} km/h (max {:.1})",
        report.mean_speed_mps * 3.6,
        report.max_speed_mps * 3.6
    );
    println!(
        "  lane error      {:8.2} m max, {:.2} m rms",
        report.max_lateral_error_m, report.rms_lateral_error_m
    );
    println!(
        "  physics         {:8} steps in {:.2} s wall ({:.0}x real time)",
        report.physics_steps, report.wall_time_s, report.real_time_factor
    );
    println!("  digest          {}", report.digest);
    for f in &report.images {
        println!("  wrote {f}");
    }
    Ok(())
}

//! `rco run`: the closed loop on a route, scored like the CARLA Leaderboard 1.0; a summary or one
//! JSON object on stdout, the leaderboard-shaped results file on request.

use std::io::Write as _;

use anyhow::Context as _;

use rco::cli::RunArgs;
use rco::closed_loop::{RunConfig, RunResult};

use crate::interrupt::Interrupts;

/// Runs the episode and reports it: every output path is checked before the episode starts,
/// the result is printed before any file is written (a file that fails does not take the
/// result with it), and an episode stopped by SIGINT or SIGTERM is scored, printed and written
/// like any other before the process exits with the signal's code.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let (json, results) = (args.json, args.results.clone());
    if let Some(path) = &results {
        rco::files::check_output_file(path)
            .with_context(|| format!("--results {}", path.display()))?;
    }
    let mut config = args.config()?;
    let interrupts = Interrupts::install()?;
    config.interrupt = Some(interrupts.flag());
    log::info!(
        "SIGINT or SIGTERM stops the episode after the current tick; a second one ends rco at once"
    );
    let result = rco::closed_loop::run(&config, |t, s, v| {
        if !json {
            eprintln!(
                "  t = {t:6.1} s  route {s:7.1} m  speed {:5.1} km/h",
                v * 3.6
            );
        }
    })
    .with_context(|| format!("running route {}", config.route))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print_summary(&config, &result);
    }
    std::io::stdout().flush().context("writing stdout")?;
    if let (Some(path), Some(record)) = (&results, &result.record) {
        let extra = serde_json::to_value(&result)?;
        let file = rco::metrics::results::results_file(std::slice::from_ref(record), extra);
        let text = rco::metrics::results::results_text(&file);
        rco::files::write_atomic(path, text.as_bytes())
            .with_context(|| format!("--results {}", path.display()))?;
    }
    if let Some(code) = interrupts.exit_code() {
        eprintln!(
            "rco run: interrupted (signal {}); the episode was scored and its files written",
            code - 128
        );
        crate::interrupt::exit_after_interrupt(code);
    }
    Ok(())
}

fn print_summary(config: &RunConfig, result: &RunResult) {
    println!(
        "route {} with the {} agent, deficit {} ({:?}):",
        result.route_id,
        config.agent_label(),
        config.deficit.class.label(),
        config.deficit.pattern
    );
    println!(
        "  status           {} ({:?})",
        result.status, result.end_reason
    );
    println!("  route completion {:6.2}", result.route_completion);
    println!(
        "  infraction score {:6.3}  (deficit-excluded {:.3})",
        result.infraction_score, result.infraction_score_deficit_excluded
    );
    println!(
        "  driving score    {:6.2}  (longest6 {:.2})",
        result.driving_score, result.driving_score_longest6
    );
    println!("  average speed    {:6.2} m/s", result.average_speed_mps);
    println!(
        "  game time        {:6.1} s, wall time {:.1} s",
        result.game_time_s, result.wall_time_s
    );
    for i in &result.infractions {
        println!(
            "  infraction       {} at {:.1} s {}",
            i.kind,
            i.time,
            i.actor.as_deref().unwrap_or("")
        );
    }
    if let Some(r) = &result.rco {
        let s = &r.stats;
        println!(
            "  LLM-RCO ({})    {} override ticks, {} hand-overs, {} plans ({} replans), {} fallbacks",
            s.reasoner, s.override_ticks, s.handovers, s.plans, s.replans, s.reasoner_errors
        );
    }
    println!("  longest stop     {:6.1} s", result.longest_standstill_s);
    println!("  digest           {}", result.digest);
}

//! What an episode produced, and the scoring tail that makes it: the infractions closed by the
//! monitor, route completion, the plain leaderboard scores and the two variants (Longest6, the
//! paper's deficit exclusion), the leaderboard record, LLM-RCO's report and the timing; and the
//! throughput report of `rco bench-loop`.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use super::RunConfig;
use super::video_sink::VideoReport;
use crate::agent::AgentKind;
use crate::deficit::DeficitConfig;
use crate::metrics::monitor::{EndReason, InfractionMonitor};
use crate::metrics::results::RouteRecord;
use crate::metrics::{Exclusion, Infraction, ScoringRules, route_completion, score_route};
use crate::rco::{Rco, RcoStats, ReasonerLedger, TickTrace};
use crate::render::{ClassTriangles, LodBudget};
use crate::stage::scenario::ScenarioEvent;
use crate::stage::town_world::TownWorld;
use crate::traffic::{ContactRemoval, StuckRemoval};

/// One infraction as `rco run --json` lists it.
#[derive(Debug, Clone, Serialize)]
pub struct InfractionLine {
    /// Kind (leaderboard key).
    pub kind: &'static str,
    /// Time (s).
    pub time: f64,
    /// The other party.
    pub actor: Option<String>,
    /// Percentage (outside route lanes).
    pub value: f64,
}

impl InfractionLine {
    /// The line of `infraction`.
    pub fn of(i: &Infraction) -> Self {
        Self {
            kind: i.kind.key(),
            time: i.time_s,
            actor: i.actor.clone(),
            value: i.value,
        }
    }
}

/// What an episode produced.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Route id.
    pub route_id: String,
    /// Agent: `aggressive`, `cautious`, `expert`, or `python:FILE:Class` for a user's agent.
    pub agent: String,
    /// Deficit configuration.
    pub deficit: DeficitConfig,
    /// Seed.
    pub seed: u64,
    /// RC (0..100).
    pub route_completion: f64,
    /// IS (0..1).
    pub infraction_score: f64,
    /// DS (0..100).
    pub driving_score: f64,
    /// Longest6 variant (stop signs carry no penalty).
    pub driving_score_longest6: f64,
    /// IS with the paper's deficit exclusion: red lights left out under a traffic-light
    /// deficit, stop signs under a stop-sign deficit, nothing otherwise.
    pub infraction_score_deficit_excluded: f64,
    /// DS with the paper's deficit exclusion.
    pub driving_score_deficit_excluded: f64,
    /// AS = route length / game time (m/s).
    pub average_speed_mps: f64,
    /// Leaderboard status.
    pub status: String,
    /// Why the episode ended, in rco's words (`completed`, `route_deviation`, `blocked`,
    /// `timeout`, `system_timeout`, `simulation_error`, `interrupted`).
    pub end_reason: EndReason,
    /// Infractions.
    pub infractions: Vec<InfractionLine>,
    /// Game (simulation) time (s).
    pub game_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Route length (m).
    pub route_length_m: f64,
    /// Distance driven along the route (m).
    pub progress_m: f64,
    /// SHA-256 of the final state.
    pub digest: String,
    /// Perception frames (three cameras each).
    pub perception_frames: u64,
    /// Closest approach to a pedestrian or bicycle (m, surface to surface, roughly); none if
    /// none was near.
    pub closest_vru_m: Option<f64>,
    /// What the scenarios did.
    pub scenario_events: Vec<ScenarioEvent>,
    /// NPC drivers taken out of the world because they stood 90 s (as CARLA's Traffic Manager
    /// does), in order.
    pub stuck_npcs_removed: Vec<StuckRemoval>,
    /// Scripted scenario actors taken out of the world after they had stood 5 s against the
    /// car that hit them (or that they hit), in order.
    pub actors_removed_after_contact: Vec<ContactRemoval>,
    /// Images written.
    pub images: Vec<String>,
    /// The agent's account of its last decision.
    pub last_decision: String,
    /// A user's Python agent: `python:FILE:Class`; absent for the built-in agents.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python_agent: Option<String>,
    /// Why the agent failed (a Python agent's traceback) when the status is
    /// `Failed - Agent crashed`; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agent_error: Option<String>,
    /// Where the wall-clock time went.
    pub timing: LoopTiming,
    /// Longest time the ego stood still (s, below 0.1 m/s).
    pub longest_standstill_s: f64,
    /// LLM-RCO's counts and trace; none when it was off.
    pub rco: Option<RcoReport>,
    /// The reasoner's ledger of calls; none for reasoners that make none.
    pub llm: Option<ReasonerLedger>,
    /// The video written, if any.
    pub video: Option<VideoReport>,
    /// Which clock limited the route: `game` (inference excluded) or `system` (a wall-clock
    /// limit that counts inference).
    pub clock: &'static str,
    /// What the map told the agents and LLM-RCO about junctions: `none` (the paper's setting)
    /// or `junction_control`.
    pub map_priors: &'static str,
    /// Levels of detail: the outline budget (px) within which far meshes were drawn as their
    /// coarse twins (`--lod-px`); absent when off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lod_px: Option<f32>,
    /// Which renderer drew the cameras (`--renderer`); absent for MuJoCo's, the default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub renderer: Option<&'static str>,
    /// Whether game time ended the route: `none` (unlimited) or `leaderboard`.
    pub route_timeout: &'static str,
    /// The leaderboard record.
    #[serde(skip)]
    pub record: Option<RouteRecord>,
}

/// What LLM-RCO did in an episode (`rco` in `rco run --json`).
#[derive(Debug, Clone, Serialize)]
pub struct RcoReport {
    /// The counts.
    #[serde(flatten)]
    pub stats: RcoStats,
    /// Share of each speed control among executed steps (%).
    pub speed_control_shares: BTreeMap<&'static str, f64>,
    /// Plans made per km of the route driven (each a hazard-inference and a planning call for
    /// an LLM).
    pub plans_per_km: f64,
    /// The per-tick decision trace while overriding.
    pub trace: Vec<TickTrace>,
}

impl RcoReport {
    fn of(rco: &Rco, driven_m: f64) -> Self {
        Self {
            stats: rco.stats().clone(),
            speed_control_shares: rco.stats().speed_control_shares(),
            plans_per_km: rco.stats().plans as f64 / (driven_m / 1000.0).max(1e-3),
            trace: rco.trace().to_vec(),
        }
    }
}

/// Wall-clock time spent in each part of the loop (s).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LoopTiming {
    /// Rendering the cameras, painting deficits, perception.
    pub cameras_s: f64,
    /// Of `cameras_s`, drawing the cameras (the scenes updated, drawn and read back); the
    /// rest is painting the deficit, perception and LLM-RCO's look at the frames.
    pub camera_draw_s: f64,
    /// The agent's decisions.
    pub agent_s: f64,
    /// Scenarios, traffic, lights and MuJoCo.
    pub world_s: f64,
    /// The infraction monitor.
    pub monitor_s: f64,
    /// LLM-RCO's frame work: deficit regions from the pixels, consistency, range (inside
    /// `cameras_s`).
    pub rco_frames_s: f64,
    /// LLM-RCO's tick work: verifier, constraints, planning (inside `agent_s`).
    pub rco_act_s: f64,
    /// The observers: recording to Rerun and the video (frames inside `cameras_s`, ticks
    /// inside `agent_s`, events after the monitor).
    pub record_s: f64,
    /// Physics steps.
    pub steps: u64,
    /// Cameras drawn for perception (a camera in one perception frame is one draw).
    pub camera_draws: u64,
    /// The triangles those draws set up, each pass, summed, by class.
    pub triangles: ClassTriangles,
}

/// What a finished episode hands to the scoring tail.
pub(super) struct Finished {
    /// Route id.
    pub route_id: String,
    /// The world at the end.
    pub world: TownWorld,
    /// The monitor, with everything it saw.
    pub monitor: InfractionMonitor,
    /// LLM-RCO, if it ran.
    pub rco: Option<Rco>,
    /// The agent's name in the result (`aggressive`, `python:FILE:Class`, `gym`).
    pub agent_label: String,
    /// The base agent's account of its last decision.
    pub agent_reason: String,
    /// Why the agent failed (a user's agent's traceback), if it did.
    pub agent_error: Option<String>,
    /// Perception frames.
    pub frames: u64,
    /// Where the time went.
    pub timing: LoopTiming,
    /// Longest standstill (s).
    pub longest_standstill_s: f64,
    /// The video written.
    pub video: Option<VideoReport>,
}

/// Scores a finished episode.
pub(super) fn score(
    episode: Finished,
    config: &RunConfig,
    end: EndReason,
    images: Vec<String>,
    wall: Instant,
) -> RunResult {
    let video = episode.video;
    let world = &episode.world;
    let game_time_s = world.sim.time_s();
    let ego = world.sim.ego_state();
    let mut infractions: Vec<Infraction> = episode.monitor.finish(game_time_s, [ego.x_m, ego.y_m]);
    // The leaderboard writes `Route timeout.` whenever its timeout ends the route; the
    // system-time limit is that timeout counting inference.
    if end.timed_out()
        && !infractions
            .iter()
            .any(|i| i.kind == crate::metrics::InfractionKind::RouteTimeout)
    {
        infractions.push(Infraction::at(
            crate::metrics::InfractionKind::RouteTimeout,
            game_time_s,
            [ego.x_m, ego.y_m],
        ));
    }
    let length = world.route.plan.length_m();
    let progress_m = world.route_progress_m();
    let rc = if end == EndReason::Completed {
        route_completion(length, length, 0.0)
    } else {
        route_completion(progress_m, length, length - progress_m)
    };
    let plain = score_route(&infractions, rc, ScoringRules::default());
    let l6 = score_route(
        &infractions,
        rc,
        ScoringRules {
            longest6: true,
            exclude: Exclusion::NONE,
        },
    );
    let excluded = score_route(
        &infractions,
        rc,
        ScoringRules {
            longest6: false,
            exclude: Exclusion::for_deficit(config.deficit.class),
        },
    );
    let wall_time_s = wall.elapsed().as_secs_f64();
    let record = RouteRecord {
        route_id: episode.route_id.clone(),
        scenario_index: world.route.scenario_index(),
        end_reason: end,
        sensors: crate::metrics::leaderboard_text::sensor_icons(
            config.agent == AgentKind::Expert && config.python_agent.is_none(),
        ),
        status: end.status().to_owned(),
        scores: plain,
        scores_longest6: l6,
        scores_deficit_excluded: excluded,
        infractions: infractions.clone(),
        route_length_m: length,
        game_time_s,
        wall_time_s,
    };
    let rco = episode.rco.as_ref();
    RunResult {
        route_id: episode.route_id.clone(),
        agent: episode.agent_label.clone(),
        deficit: config.deficit,
        seed: config.seed,
        route_completion: plain.route_completion,
        infraction_score: plain.infraction_score,
        driving_score: plain.driving_score,
        driving_score_longest6: l6.driving_score,
        infraction_score_deficit_excluded: excluded.infraction_score,
        driving_score_deficit_excluded: excluded.driving_score,
        average_speed_mps: length / game_time_s.max(1e-9),
        status: end.status().to_owned(),
        end_reason: end,
        infractions: infractions.iter().map(InfractionLine::of).collect(),
        game_time_s,
        wall_time_s,
        route_length_m: length,
        progress_m,
        digest: world.sim.state_digest(),
        perception_frames: episode.frames,
        closest_vru_m: episode
            .monitor
            .closest_vru_m
            .is_finite()
            .then_some(episode.monitor.closest_vru_m),
        scenario_events: world.scenario_events().to_vec(),
        stuck_npcs_removed: world.traffic.stuck_removals().to_vec(),
        actors_removed_after_contact: world.traffic.contact_removals().to_vec(),
        images,
        last_decision: match rco {
            Some(r) if r.overriding() => format!("LLM-RCO: {}", r.last_reason()),
            _ => episode.agent_reason.clone(),
        },
        python_agent: config.python_agent.as_ref().map(|p| p.label()),
        agent_error: episode.agent_error.clone(),
        timing: episode.timing,
        longest_standstill_s: episode.longest_standstill_s,
        llm: rco.and_then(Rco::ledger),
        video,
        clock: if config.wall_limit_s.is_some() {
            "system"
        } else {
            "game"
        },
        map_priors: config.map_priors.key(),
        lod_px: config.render.lod.map(LodBudget::px),
        renderer: (!config.render.renderer.is_mujoco()).then(|| config.render.renderer.label()),
        route_timeout: config.route_timeout.key(),
        rco: rco.map(|r| RcoReport::of(r, progress_m)),
        record: Some(record),
    }
}

/// The throughput report of `rco bench-loop`: ticks and frames per second, the ratio to real
/// time, each part's share of the loop, the observers' share, and LLM-RCO's.
pub fn bench_report(result: &RunResult, config: &RunConfig) -> serde_json::Value {
    let t = result.timing;
    let total = t.cameras_s + t.agent_s + t.world_s + t.monitor_s;
    let wall = result.wall_time_s.max(1e-9);
    serde_json::json!({
        "route": result.route_id,
        "agent": config.agent_label(),
        "cameras": config.cameras.count(),
        "render_threads": config.render_lanes(),
        "width": config.render.width,
        "height": config.render.height,
        "lod_px": config.render.lod.map(LodBudget::px),
        "renderer": config.render.renderer.label(),
        "freed_memory": crate::memory::freed_memory_setting(),
        "game_time_s": result.game_time_s,
        "wall_time_s": result.wall_time_s,
        "real_time_ratio": result.game_time_s / wall,
        "ticks_per_s": t.steps as f64 / wall,
        "perception_frames_per_s": result.perception_frames as f64 / wall,
        "triangles_per_camera_draw": t.triangles.per(t.camera_draws),
        "share": {
            "cameras_and_perception": t.cameras_s / total.max(1e-9),
            "agent": t.agent_s / total.max(1e-9),
            "world_physics_traffic": t.world_s / total.max(1e-9),
            "monitor": t.monitor_s / total.max(1e-9),
        },
        "cameras_split": {
            "drawing": t.camera_draw_s / total.max(1e-9),
            "painting_and_perception": (t.cameras_s - t.camera_draw_s).max(0.0) / total.max(1e-9),
        },
        "record_and_video_share_of_tick": (config.record.enabled() || config.video.is_some())
            .then(|| t.record_s / total.max(1e-9)),
        "rco": result.rco.as_ref().map(|x| serde_json::json!({
            "override_ticks": x.stats.override_ticks,
            "act_share_of_tick": t.rco_act_s / total.max(1e-9),
            "frame_share_of_tick": t.rco_frames_s / total.max(1e-9),
            "act_us_per_override_tick":
                1e6 * t.rco_act_s / (x.stats.override_ticks.max(1)) as f64,
        })),
    })
}

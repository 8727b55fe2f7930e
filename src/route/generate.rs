//! Route generation (`rco make-route`): a seeded walk over a town's lane graph, written as a
//! route file with a waypoint after every junction (its command the turn taken there), and
//! the asked-for scenarios placed where the route can stage them, spread along it.
//!
//! The walk starts on a random driving lane, takes a random connector at every junction (no
//! lane twice; turning around only at a dead end) and stops once it is long enough. It is planned back through the
//! ordinary route validation, and kept only if the plan follows the walk lane for lane, so a
//! generated file is an ordinary route file that anyone can read, edit and load.

use rand::SeedableRng as _;

use super::spec::{Command, RouteSpec, ScenarioKind, ScenarioSpec, Waypoint};
use super::{LoadRouteError, Route};
use crate::kinds::atmosphere::{Daylight, Weather};
use crate::town::Town;
use crate::town::network::{LaneKind, Network, Turn};
use crate::traffic::Density;

/// What to generate.
#[derive(Debug, Clone)]
pub struct GenerateOptions {
    /// The route's id (the file stem).
    pub id: String,
    /// What the file's `town` says: the town's name or a path to its file.
    pub town_ref: String,
    /// The walk's seed: the same town, seed and options, the same file.
    pub seed: u64,
    /// The length to reach (m); the route ends on the lane where it is reached.
    pub length_m: f64,
    /// Scenario kinds, each placed once, in this order along the route where they fit.
    pub kinds: Vec<ScenarioKind>,
    /// Weather.
    pub weather: Weather,
    /// Daylight.
    pub daylight: Daylight,
    /// Traffic density.
    pub density: Density,
}

/// Why no route was generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// No walk reached the length.
    #[error(
        "no walk of {length_m:.0} m through town {town:?} without a lane twice \
         (the longest of {tries} tries was {best_m:.0} m): ask for a shorter route"
    )]
    TooLong {
        /// The town.
        town: String,
        /// The length asked for (m).
        length_m: f64,
        /// The longest walk found (m).
        best_m: f64,
        /// Walks tried.
        tries: usize,
    },
    /// A scenario kind has no place on the walk.
    #[error(
        "route {id}: no place for scenario {kind} ({reason}); try another seed or leave it out"
    )]
    NoPlace {
        /// The route.
        id: String,
        /// The kind.
        kind: &'static str,
        /// What was missing.
        reason: String,
    },
    /// The length is not a positive number.
    #[error("--length-m must be a positive number of metres, not {0}")]
    BadLength(f64),
    /// The written route did not validate (a bug in the generator: it says which check).
    #[error("the generated route did not validate: {0}")]
    Invalid(#[from] LoadRouteError),
}

/// Walks tried before giving up.
const WALK_TRIES: usize = 400;

/// The shortest lane the walk starts on (m).
const MIN_START_LANE_M: f64 = 30.0;

/// How far into a junction's exit lane its waypoint sits (m, at most half the lane).
const EXIT_WAYPOINT_M: f64 = 12.0;

/// The least distance between two scenarios' places (m): one is over before the next begins.
const SCENARIO_SPACING_M: f64 = 200.0;

/// The first place a scenario may take (m): the ego is up to speed.
const FIRST_SCENARIO_M: f64 = 120.0;

/// How far before its junction a junction scenario's `at_m` is put (m).
const JUNCTION_LEAD_M: f64 = 70.0;

/// A walk: the lanes in order, where it starts on the first and ends on the last (m).
struct Walk {
    lanes: Vec<usize>,
    start_s_m: f64,
    end_s_m: f64,
    length_m: f64,
}

/// Generates a route on `town`.
///
/// # Errors
/// [`GenerateError`].
pub fn generate(town: &Town, opts: &GenerateOptions) -> Result<RouteSpec, GenerateError> {
    if !(opts.length_m.is_finite() && opts.length_m > 0.0) {
        return Err(GenerateError::BadLength(opts.length_m));
    }
    let net = &town.network;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let mut best_m: f64 = 0.0;
    let mut no_place = None;
    for _ in 0..WALK_TRIES {
        let Some(walk) = walk(net, &mut rng, opts.length_m) else {
            continue;
        };
        best_m = best_m.max(walk.length_m);
        if walk.length_m < opts.length_m {
            continue;
        }
        let mut spec = RouteSpec {
            id: opts.id.clone(),
            town: opts.town_ref.clone(),
            description: String::new(),
            weather: opts.weather,
            daylight: opts.daylight,
            density: opts.density,
            waypoints: waypoints(net, &walk),
            scenarios: Vec::new(),
            scenario_index: None,
        };
        let Some(route) = plan_following(&spec, town, &walk) else {
            continue;
        };
        // A walk that cannot stage every kind is dropped for the next one.
        spec.scenarios = match place_scenarios(&route, town, &opts.kinds) {
            Ok(s) => s,
            Err(e) => {
                no_place = Some(e);
                continue;
            }
        };
        spec.description = describe(&route, town);
        // The finished file through the whole validation, scenarios included.
        let checked = Route::from_text(&format!("{}.toml", spec.id), &to_toml(&spec, ""), town)?;
        return Ok(checked.spec);
    }
    if let Some(e) = no_place {
        return Err(e);
    }
    Err(GenerateError::TooLong {
        town: town.name().to_owned(),
        length_m: opts.length_m,
        best_m,
        tries: WALK_TRIES,
    })
}

/// Whether `lane` is a connector through a real junction (three or more roads).
fn is_junction_connector(net: &Network, lane: usize) -> bool {
    let l = &net.lanes[lane];
    l.kind == LaneKind::Connector && net.nodes[l.node].arms.len() >= 3
}

/// One random walk, of `length_m` unless it meets a dead end first.
fn walk(net: &Network, rng: &mut impl rand::Rng, length_m: f64) -> Option<Walk> {
    let starts: Vec<usize> = net
        .lanes
        .iter()
        .filter(|l| {
            l.kind == LaneKind::Driving && l.road.is_some() && l.path.length_m() >= MIN_START_LANE_M
        })
        .map(|l| l.id)
        .collect();
    if starts.is_empty() {
        return None;
    }
    let first = starts[rng.random_range(0..starts.len())];
    let first_len = net.lanes[first].path.length_m();
    let start_s_m = (first_len * 0.3).min(10.0);
    let mut lanes = vec![first];
    let mut visited = vec![false; net.lanes.len()];
    visited[first] = true;
    let mut length = first_len - start_s_m;
    while length < length_m {
        let last = *lanes.last()?;
        let open: Vec<(usize, usize)> = net.lanes[last]
            .successors
            .iter()
            .filter(|&&c| !visited[c])
            .filter_map(|&c| {
                let exit = *net.lanes[c].successors.first()?;
                (net.lanes[exit].kind == LaneKind::Driving && !visited[exit]).then_some((c, exit))
            })
            .collect();
        // Turning around only where the road ends (a dead end's turnaround), as a route up a
        // side street and back does.
        let forward: Vec<(usize, usize)> = open
            .iter()
            .copied()
            .filter(|&(c, _)| net.lanes[c].turn != Some(Turn::UTurn))
            .collect();
        let options = if forward.is_empty() { open } else { forward };
        if options.is_empty() {
            break; // A dead end: the walk is as long as it gets.
        }
        let (c, exit) = options[rng.random_range(0..options.len())];
        for l in [c, exit] {
            visited[l] = true;
            lanes.push(l);
            length += net.lanes[l].path.length_m();
        }
    }
    // End on the last lane where the length is reached, at least past its exit waypoint.
    let last = *lanes.last()?;
    let last_len = net.lanes[last].path.length_m();
    let over = length - length_m;
    let end_s_m = (last_len - over).clamp(
        (last_len * 0.5).min(EXIT_WAYPOINT_M + 2.0),
        (last_len - 1.0).max(0.0),
    );
    Some(Walk {
        length_m: length - (last_len - end_s_m),
        lanes,
        start_s_m,
        end_s_m,
    })
}

/// The waypoints of a walk: its start, a waypoint a little way into every junction's exit
/// lane with the turn taken there as its command, and its end.
fn waypoints(net: &Network, walk: &Walk) -> Vec<Waypoint> {
    let at = |lane: usize, s: f64| {
        let p = net.lanes[lane].path.point_at(s);
        [round_cm(p[0]), round_cm(p[1])]
    };
    let mut out = vec![Waypoint {
        at: at(walk.lanes[0], walk.start_s_m),
        command: Command::FollowLane,
    }];
    let last = walk.lanes.len() - 1;
    for (k, &c) in walk.lanes.iter().enumerate() {
        if !is_junction_connector(net, c) {
            continue;
        }
        let command = match net.lanes[c].turn {
            Some(Turn::Left) => Command::Left,
            Some(Turn::Right) => Command::Right,
            _ => Command::Straight,
        };
        let exit = walk.lanes[k + 1];
        if k + 1 == last {
            // The end is on this exit lane: the end waypoint carries the turn.
            out.push(Waypoint {
                at: at(exit, walk.end_s_m),
                command,
            });
            return out;
        }
        let s = EXIT_WAYPOINT_M.min(net.lanes[exit].path.length_m() * 0.5);
        out.push(Waypoint {
            at: at(exit, s),
            command,
        });
    }
    out.push(Waypoint {
        at: at(walk.lanes[last], walk.end_s_m),
        command: Command::FollowLane,
    });
    out
}

fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The route planned from `spec`, if its plan drives the walk's lanes in order (the shortest
/// lane path between two waypoints can in principle leave the walk: such walks are dropped).
fn plan_following(spec: &RouteSpec, town: &Town, walk: &Walk) -> Option<Route> {
    let route = Route::from_text(&format!("{}.toml", spec.id), &to_toml(spec, ""), town).ok()?;
    let mut planned: Vec<usize> = route.plan.pieces.iter().map(|p| p.lane).collect();
    planned.dedup();
    (planned == walk.lanes).then_some(route)
}

/// Where each asked-for kind goes: a route distance that its validation accepts, at least
/// [`SCENARIO_SPACING_M`] from every other scenario's place, nearest to an even spread along
/// the route. The kinds are tried in every order until one fits; a slow lead vehicle, which
/// stays ahead of the ego once it meets it, always comes after all the others.
fn place_scenarios(
    route: &Route,
    town: &Town,
    kinds: &[ScenarioKind],
) -> Result<Vec<ScenarioSpec>, GenerateError> {
    let (slow, mut others): (Vec<ScenarioKind>, Vec<ScenarioKind>) = kinds
        .iter()
        .partition(|k| **k == ScenarioKind::SlowLeadVehicle);
    let mut first_failure = None;
    for order in permutations(&mut others) {
        let ordered: Vec<ScenarioKind> = order.into_iter().chain(slow.iter().copied()).collect();
        match place_in_order(route, town, &ordered) {
            Ok(mut out) => {
                out.sort_by(|a, b| a.at_m.total_cmp(&b.at_m));
                return Ok(out);
            }
            Err(kind) => {
                first_failure.get_or_insert(kind);
            }
        }
    }
    Err(GenerateError::NoPlace {
        id: route.spec.id.clone(),
        kind: first_failure.map_or("?", ScenarioKind::label),
        reason: format!(
            "on none of {WALK_TRIES} walks was there a place for it that its validation \
             accepts, {SCENARIO_SPACING_M:.0} m from the other scenarios"
        ),
    })
}

/// Every order of `items` (Heap's algorithm; at most a few kinds are asked for).
fn permutations(items: &mut [ScenarioKind]) -> Vec<Vec<ScenarioKind>> {
    fn go(k: usize, items: &mut [ScenarioKind], out: &mut Vec<Vec<ScenarioKind>>) {
        if k <= 1 {
            out.push(items.to_vec());
            return;
        }
        go(k - 1, items, out);
        for i in 0..k - 1 {
            if k.is_multiple_of(2) {
                items.swap(i, k - 1);
            } else {
                items.swap(0, k - 1);
            }
            go(k - 1, items, out);
        }
    }
    let mut out = Vec::new();
    // Beyond six kinds, the order given and nothing more (720 orders would be slow).
    if items.len() > 6 {
        return vec![items.to_vec()];
    }
    go(items.len(), items, &mut out);
    out
}

/// The kinds placed in this order, or the first kind that found no place.
fn place_in_order(
    route: &Route,
    town: &Town,
    ordered: &[ScenarioKind],
) -> Result<Vec<ScenarioSpec>, ScenarioKind> {
    let length = route.plan.length_m();
    let mut placed: Vec<(ScenarioSpec, f64)> = Vec::new();
    for (n, &kind) in ordered.iter().enumerate() {
        let ideal = length * (n as f64 + 0.5) / ordered.len() as f64;
        let mut candidates = candidates(route, town, kind);
        if kind == ScenarioKind::SlowLeadVehicle {
            let after = placed.iter().map(|p| p.1).fold(FIRST_SCENARIO_M, f64::max);
            candidates.retain(|&(_, place)| place >= after + SCENARIO_SPACING_M * 0.75);
            candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
        } else {
            candidates.sort_by(|a, b| (a.1 - ideal).abs().total_cmp(&(b.1 - ideal).abs()));
        }
        let (at_m, place) = candidates
            .into_iter()
            .find(|&(at_m, place)| {
                placed
                    .iter()
                    .all(|p| (p.1 - place).abs() >= SCENARIO_SPACING_M)
                    && accepts(route, town, &placed, kind, at_m)
            })
            .ok_or(kind)?;
        placed.push((ScenarioSpec { kind, at_m }, place));
    }
    Ok(placed.into_iter().map(|p| p.0).collect())
}

/// Whether the route's validation accepts `kind` at `at_m` beside the scenarios placed.
fn accepts(
    route: &Route,
    town: &Town,
    placed: &[(ScenarioSpec, f64)],
    kind: ScenarioKind,
    at_m: f64,
) -> bool {
    let mut trial: Vec<ScenarioSpec> = placed.iter().map(|p| p.0.clone()).collect();
    trial.push(ScenarioSpec { kind, at_m });
    route.check_scenarios(&trial, town).is_ok()
}

/// The (at_m, place) pairs a kind could take: for the kinds staged at a junction, just after
/// the junction before each junction that qualifies (or [`JUNCTION_LEAD_M`] before it), with
/// the junction as the place; for the others, every 10 m of the route.
fn candidates(route: &Route, town: &Town, kind: ScenarioKind) -> Vec<(f64, f64)> {
    let net = &town.network;
    let length = route.plan.length_m();
    if !kind.is_staged_at_junction() {
        let mut out = Vec::new();
        let mut s = FIRST_SCENARIO_M;
        while s < length {
            out.push((s, s));
            s += 10.0;
        }
        return out;
    }
    let js = &route.plan.junctions;
    js.iter()
        .enumerate()
        .filter(|(_, j)| j.s_m >= FIRST_SCENARIO_M && super::stages_at(kind, net, j))
        .map(|(i, j)| {
            let after_previous = if i == 0 { 0.0 } else { js[i - 1].s_m + 2.0 };
            ((j.s_m - JUNCTION_LEAD_M).max(after_previous).round(), j.s_m)
        })
        .collect()
}

/// One line on a generated route: its length and what it passes.
fn describe(route: &Route, town: &Town) -> String {
    let js = &route.plan.junctions;
    let count = |t: Turn| js.iter().filter(|j| j.turn == t).count();
    let summary = route.summary(town);
    format!(
        "A generated {:.2} km walk through {}: {} junctions ({} left, {} right, {} straight), \
         {} at a signal, {} at a stop sign.",
        route.plan.length_m() / 1000.0,
        town.name(),
        js.len(),
        count(Turn::Left),
        count(Turn::Right),
        count(Turn::Straight),
        summary.signal_approaches,
        summary.stop_approaches,
    )
}

/// The comment line a generated file starts with: the `rco make-route` command that writes it.
pub fn header(opts: &GenerateOptions) -> String {
    let kinds: Vec<&str> = opts.kinds.iter().map(|k| k.label()).collect();
    format!(
        "# Generated by `rco make-route --town {} --seed {} --length-m {} --scenarios {} --id {} \
         --weather {} --daylight {} --density {}`.\n",
        opts.town_ref,
        opts.seed,
        opts.length_m,
        kinds.join(","),
        opts.id,
        snake(&opts.weather),
        snake(&opts.daylight),
        snake(&opts.density),
    )
}

/// The route file's text, with `header` (comment lines) on top.
pub fn to_toml(spec: &RouteSpec, header: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::from(header);
    let _ = writeln!(out, "id = {:?}", spec.id);
    let _ = writeln!(out, "town = {:?}", spec.town);
    let _ = writeln!(out, "description = {:?}", spec.description);
    let _ = writeln!(out, "weather = {:?}", snake(&spec.weather));
    let _ = writeln!(out, "daylight = {:?}", snake(&spec.daylight));
    let _ = writeln!(out, "density = {:?}", snake(&spec.density));
    if let Some(n) = spec.scenario_index {
        let _ = writeln!(out, "scenario_index = {n}");
    }
    for w in &spec.waypoints {
        let _ = writeln!(out, "\n[[waypoints]]\nat = [{}, {}]", w.at[0], w.at[1]);
        if w.command != Command::FollowLane {
            let _ = writeln!(out, "command = {:?}", snake(&w.command));
        }
    }
    for s in &spec.scenarios {
        let _ = writeln!(
            out,
            "\n[[scenarios]]\nkind = {:?}\nat_m = {}",
            s.kind.label(),
            s.at_m
        );
    }
    out
}

/// The snake-case name a route file uses for an enum value: its serde form (the route floor's
/// own copy of `dataset::questions::token`, which sits on a floor above it).
fn snake<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_value(value)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

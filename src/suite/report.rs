//! The suite's tables, shaped like the paper's Table 1: a row per route set × agent ×
//! deficit × configuration; columns DS, RC, IS, AS and DS with the deficit's infractions
//! excluded, each the mean ± standard deviation (n − 1) over seeds of the per-seed mean over
//! the row's routes (the paper's "mean ± std over 3 seeds" of benchmark scores). Failed and
//! missing episodes are counted per row and listed; they do not enter the means. Markdown,
//! HTML (`tables`, `html`), CSV and JSON of the same rows; a row's episodes link to their
//! recordings where `--record` kept them.

use std::collections::BTreeMap;

use serde::Serialize;

use super::SuiteError;
use super::step_limit::{StepDelta, StepRow};
use super::store::{
    EpisodeRecord, Manifest, ManifestEntry, RecordOutcome, ResultsDir, is_failure, recording_path,
};
use super::tables::{Cell, Link, Table};
use super::tally::{Tally, Usage};

/// A mean ± standard deviation over seeds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Stat {
    /// The mean; none without a finished episode.
    pub mean: Option<f64>,
    /// The standard deviation (n − 1); none with fewer than two seeds.
    pub std: Option<f64>,
}

impl Stat {
    /// Of per-seed values.
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = (n >= 2).then(|| {
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            var.sqrt()
        });
        Self {
            mean: Some(mean),
            std,
        }
    }

    /// `12.34 ± 1.20` with `digits` decimals; `12.34` with one seed; `—` without data.
    pub fn text(&self, digits: usize) -> String {
        match (self.mean, self.std) {
            (Some(m), Some(s)) => format!("{m:.digits$} ± {s:.digits$}"),
            (Some(m), None) => format!("{m:.digits$}"),
            _ => "—".into(),
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The route set.
    pub route_set: String,
    /// The agent.
    pub agent: String,
    /// The deficit's label.
    pub deficit: String,
    /// The configuration.
    pub configuration: String,
    /// Episodes in the row.
    pub expected: usize,
    /// Of them finished.
    pub finished: usize,
    /// Of them failed.
    pub failed: usize,
    /// Seeds with at least one finished episode.
    pub seeds: usize,
    /// Driving score.
    pub ds: Stat,
    /// Route completion.
    pub rc: Stat,
    /// Infraction score.
    pub is: Stat,
    /// Average speed (m/s).
    pub as_mps: Stat,
    /// DS with the deficit's infractions excluded.
    pub ds_deficit_excluded: Stat,
    /// Infractions, LLM-RCO plans and LLM use per km.
    pub usage: Usage,
    /// Whether LLM-RCO ran in the row's episodes.
    pub rco: bool,
    /// LLM-RCO's step limit when the configuration sets one.
    pub step_limit: Option<usize>,
    /// The recordings of the row's episodes that have one.
    pub links: Vec<Link>,
}

/// One route of a row: its scores over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteRow {
    /// The route set.
    pub route_set: String,
    /// The route.
    pub route: String,
    /// The agent.
    pub agent: String,
    /// The deficit's label.
    pub deficit: String,
    /// The configuration.
    pub configuration: String,
    /// Seeds with a finished episode.
    pub seeds: usize,
    /// Driving score.
    pub ds: Stat,
    /// Route completion.
    pub rc: Stat,
    /// Infraction score.
    pub is: Stat,
    /// The recordings of the route's episodes that have one.
    pub links: Vec<Link>,
}

/// The report of a results folder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The suite.
    pub suite: String,
    /// The rco version that wrote it.
    pub rco_version: String,
    /// Rows in the suite's order.
    pub rows: Vec<Row>,
    /// The same per route.
    pub routes: Vec<RouteRow>,
    /// Episodes without a record (ids).
    pub missing: Vec<String>,
    /// Failed episodes: id and why.
    pub failures: Vec<(String, String)>,
    /// The step-limit figure's Δs (none without step limits).
    pub step_limit: Vec<StepDelta>,
}

const METRICS: [&str; 5] = [
    "driving_score",
    "route_completion",
    "infraction_score",
    "average_speed_mps",
    "driving_score_deficit_excluded",
];

type Key = (usize, usize, usize, usize);

/// The report of the folder `dir` (its manifest and records).
///
/// # Errors
/// [`SuiteError::Results`] without a manifest or with a record that does not read.
pub fn report(dir: &ResultsDir) -> Result<Report, SuiteError> {
    let Some(manifest) = dir.manifest()? else {
        return Err(SuiteError::Results {
            path: dir.root().join("suite.json"),
            message: "no suite.json here: not a folder of `rco suite run`".into(),
        });
    };
    let records = dir.records()?;
    Ok(build(
        &manifest,
        |hash| records.get(hash),
        |hash| {
            let rel = recording_path(hash);
            dir.root().join(&rel).is_file().then_some(rel)
        },
    ))
}

/// Places each name in order of first appearance.
fn order_of<'a>(names: impl Iterator<Item = &'a str>) -> BTreeMap<&'a str, usize> {
    let mut out = BTreeMap::new();
    for n in names {
        let k = out.len();
        out.entry(n).or_insert(k);
    }
    out
}

fn empty_row(x: &ManifestEntry) -> Row {
    Row {
        route_set: x.route_set.clone(),
        agent: x.agent.clone(),
        deficit: x.deficit.clone(),
        configuration: x.configuration.clone(),
        expected: 0,
        finished: 0,
        failed: 0,
        seeds: 0,
        ds: Stat::default(),
        rc: Stat::default(),
        is: Stat::default(),
        as_mps: Stat::default(),
        ds_deficit_excluded: Stat::default(),
        usage: Usage::default(),
        rco: false,
        step_limit: None,
        links: Vec::new(),
    }
}

/// Per seed, per metric, the values of a row's (or a route's) episodes.
type PerSeed = BTreeMap<u64, [Vec<f64>; 5]>;

/// Mean ± std over seeds of the per-seed means of metric `m`.
fn stat(per_seed: &PerSeed, m: usize) -> Stat {
    let means: Vec<f64> = per_seed
        .values()
        .map(|v| v[m].iter().sum::<f64>() / v[m].len().max(1) as f64)
        .collect();
    Stat::of(&means)
}

fn push_metrics(per_seed: &mut PerSeed, seed: u64, result: &serde_json::Value) {
    let values = per_seed.entry(seed).or_default();
    for (m, name) in METRICS.iter().enumerate() {
        let v = result.get(*name).and_then(serde_json::Value::as_f64);
        values[m].push(v.unwrap_or(f64::NAN));
    }
}

/// The report from the manifest, each episode's record (by hash; none when missing) and its
/// recording (by hash, relative to the folder; none when not kept).
fn build<'a>(
    manifest: &Manifest,
    record: impl Fn(&str) -> Option<&'a EpisodeRecord>,
    recording: impl Fn(&str) -> Option<String>,
) -> Report {
    let e = &manifest.episodes;
    let sets = order_of(e.iter().map(|x| x.route_set.as_str()));
    let agents = order_of(e.iter().map(|x| x.agent.as_str()));
    let deficits = order_of(e.iter().map(|x| x.deficit.as_str()));
    let configs = order_of(e.iter().map(|x| x.configuration.as_str()));
    let routes = order_of(e.iter().map(|x| x.route.as_str()));
    let mut rows: BTreeMap<Key, (Row, PerSeed, Tally)> = BTreeMap::new();
    let mut per_route: BTreeMap<(Key, usize), (RouteRow, PerSeed)> = BTreeMap::new();
    let (mut missing, mut failures) = (Vec::new(), Vec::new());
    for x in e {
        let key = (
            sets[x.route_set.as_str()],
            agents[x.agent.as_str()],
            deficits[x.deficit.as_str()],
            configs[x.configuration.as_str()],
        );
        let (row, per_seed, tally) = rows
            .entry(key)
            .or_insert_with(|| (empty_row(x), BTreeMap::new(), Tally::default()));
        row.expected += 1;
        let seen = record(&x.hash);
        if let Some(rco) = seen.and_then(|r| r.episode.rco.as_ref()) {
            row.rco = true;
            row.step_limit = row.step_limit.or(rco.step_limit);
        }
        let link = |label: String| {
            recording(&x.hash).map(|href| {
                let bad = seen.is_some_and(|r| is_failure(r.outcome, r.result.as_ref()));
                Link {
                    label: if bad { format!("{label} ✗") } else { label },
                    href,
                }
            })
        };
        row.links
            .extend(link(format!("{}/seed{}", x.route, x.seed)));
        let outcome = seen.map(|r| match r.outcome {
            RecordOutcome::Finished => Ok(r.result.clone().unwrap_or_default()),
            RecordOutcome::Failed => Err(r.error.clone().unwrap_or_default()),
        });
        match outcome {
            None => missing.push(x.id.clone()),
            Some(Err(why)) => {
                row.failed += 1;
                failures.push((x.id.clone(), why));
            }
            Some(Ok(result)) => {
                row.finished += 1;
                push_metrics(per_seed, x.seed, &result);
                tally.add(&result);
                let (route_row, route_seeds) = per_route
                    .entry((key, routes[x.route.as_str()]))
                    .or_insert_with(|| {
                        let route_row = RouteRow {
                            route_set: x.route_set.clone(),
                            route: x.route.clone(),
                            agent: x.agent.clone(),
                            deficit: x.deficit.clone(),
                            configuration: x.configuration.clone(),
                            seeds: 0,
                            ds: Stat::default(),
                            rc: Stat::default(),
                            is: Stat::default(),
                            links: Vec::new(),
                        };
                        (route_row, BTreeMap::new())
                    });
                route_row.links.extend(link(format!("seed{}", x.seed)));
                push_metrics(route_seeds, x.seed, &result);
            }
        }
    }
    let rows = rows
        .into_values()
        .map(|(mut row, per_seed, tally)| {
            row.seeds = per_seed.len();
            row.ds = stat(&per_seed, 0);
            row.rc = stat(&per_seed, 1);
            row.is = stat(&per_seed, 2);
            row.as_mps = stat(&per_seed, 3);
            row.ds_deficit_excluded = stat(&per_seed, 4);
            row.usage = tally.usage();
            row
        })
        .collect();
    let rows: Vec<Row> = rows;
    let step_rows: Vec<StepRow> = rows
        .iter()
        .map(|r| StepRow {
            route_set: &r.route_set,
            agent: &r.agent,
            deficit: &r.deficit,
            configuration: &r.configuration,
            rco: r.rco,
            step_limit: r.step_limit,
            rc: r.rc.mean,
            is: r.is.mean,
            ds: r.ds.mean,
        })
        .collect();
    let step_limit = super::step_limit::deltas(&step_rows);
    let routes = per_route
        .into_values()
        .map(|(mut r, per_seed)| {
            r.seeds = per_seed.len();
            r.ds = stat(&per_seed, 0);
            r.rc = stat(&per_seed, 1);
            r.is = stat(&per_seed, 2);
            r
        })
        .collect();
    Report {
        suite: manifest.suite.clone(),
        rco_version: manifest.rco_version.clone(),
        rows,
        routes,
        missing,
        failures,
        step_limit,
    }
}

impl Report {
    /// The title and the sentence under it.
    pub fn title(&self) -> (String, String) {
        (
            format!("Suite {} (rco {})", self.suite, self.rco_version),
            "Mean ± std (n − 1) over seeds of the per-seed mean over the routes; IS in 0..1, \
             AS in m/s."
                .to_owned(),
        )
    }

    /// The tables: the main one, per km, per route, and the step-limit Δs when the suite has
    /// step limits.
    pub fn tables(&self) -> Vec<Table> {
        let mut out = vec![self.main_table(), self.usage_table(), self.routes_table()];
        out.extend(super::step_limit::table(&self.step_limit));
        out
    }

    /// The missing and failed episodes, as lines.
    pub fn notes(&self) -> (Option<String>, &[(String, String)]) {
        let missing = (!self.missing.is_empty()).then(|| {
            format!(
                "{} episodes not run yet (the first: {}).",
                self.missing.len(),
                self.missing[0]
            )
        });
        (missing, &self.failures)
    }

    /// The tables as Markdown, with the missing and failed episodes under them.
    pub fn markdown(&self) -> String {
        let (title, note) = self.title();
        let mut out = format!("# {title}\n\n{note}\n\n");
        for t in self.tables() {
            out.push_str(&t.markdown());
        }
        let (missing, failures) = self.notes();
        if let Some(m) = missing {
            out.push_str(&format!("\n{m}\n"));
        }
        if !failures.is_empty() {
            out.push_str("\nFailed episodes:\n\n");
            for (id, why) in failures {
                out.push_str(&format!("- `{id}`: {why}\n"));
            }
        }
        out
    }

    fn main_table(&self) -> Table {
        let header = [
            "route set",
            "agent",
            "deficit",
            "configuration",
            "episodes",
            "DS",
            "RC",
            "IS",
            "AS",
            "DS (deficit excl.)",
        ];
        let rows = self
            .rows
            .iter()
            .map(|r| {
                let episodes = if r.failed > 0 {
                    format!("{}/{} ({} failed)", r.finished, r.expected, r.failed)
                } else {
                    format!("{}/{}", r.finished, r.expected)
                };
                vec![
                    r.route_set.as_str().into(),
                    r.agent.as_str().into(),
                    r.deficit.as_str().into(),
                    r.configuration.as_str().into(),
                    Cell {
                        text: episodes,
                        links: r.links.clone(),
                    },
                    r.ds.text(2).into(),
                    r.rc.text(2).into(),
                    r.is.text(3).into(),
                    r.as_mps.text(2).into(),
                    r.ds_deficit_excluded.text(2).into(),
                ]
            })
            .collect();
        Table {
            heading: None,
            note: None,
            header: header.map(str::to_owned).to_vec(),
            rows,
        }
    }

    /// Infractions per km by kind, LLM-RCO's plans and the LLM's use per km, per row.
    fn usage_table(&self) -> Table {
        let kinds: std::collections::BTreeSet<&str> = self
            .rows
            .iter()
            .flat_map(|r| r.usage.infractions_per_km.keys().map(String::as_str))
            .collect();
        let mut header: Vec<String> = ["route set", "agent", "deficit", "configuration", "km"]
            .map(str::to_owned)
            .to_vec();
        header.extend(kinds.iter().map(|k| (*k).to_owned()));
        header.extend(["plans/km", "LLM requests/km", "tokens/km", "USD/km"].map(str::to_owned));
        let opt = |v: Option<f64>, d: usize| v.map_or("—".to_owned(), |v| format!("{v:.d$}"));
        let rows = self
            .rows
            .iter()
            .map(|r| {
                let u = &r.usage;
                let mut row: Vec<Cell> = vec![
                    r.route_set.as_str().into(),
                    r.agent.as_str().into(),
                    r.deficit.as_str().into(),
                    r.configuration.as_str().into(),
                    format!("{:.2}", u.km_driven).into(),
                ];
                for k in &kinds {
                    let v = u.infractions_per_km.get(*k).copied().unwrap_or(0.0);
                    row.push(format!("{v:.3}").into());
                }
                row.extend([
                    opt(u.rco_plans_per_km, 2).into(),
                    opt(u.llm_requests_per_km, 2).into(),
                    opt(u.llm_tokens_per_km, 0).into(),
                    opt(u.llm_cost_usd_per_km, 4).into(),
                ]);
                row
            })
            .collect();
        Table {
            heading: Some("Per km".into()),
            note: Some(
                "Infractions per km driven by kind, LLM-RCO's plans per km, and the LLM's \
                 requests, tokens and cost per km (— where none answered)."
                    .into(),
            ),
            header,
            rows,
        }
    }

    /// DS, RC and IS per route.
    fn routes_table(&self) -> Table {
        let header = [
            "route set",
            "route",
            "agent",
            "deficit",
            "configuration",
            "seeds",
            "DS",
            "RC",
            "IS",
        ];
        let rows = self
            .routes
            .iter()
            .map(|r| {
                vec![
                    r.route_set.as_str().into(),
                    r.route.as_str().into(),
                    r.agent.as_str().into(),
                    r.deficit.as_str().into(),
                    r.configuration.as_str().into(),
                    Cell {
                        text: r.seeds.to_string(),
                        links: r.links.clone(),
                    },
                    r.ds.text(2).into(),
                    r.rc.text(2).into(),
                    r.is.text(3).into(),
                ]
            })
            .collect();
        Table {
            heading: Some("Per route".into()),
            note: None,
            header: header.map(str::to_owned).to_vec(),
            rows,
        }
    }

    /// The table as CSV (empty cells where a value is missing).
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "route_set,agent,deficit,configuration,expected,finished,failed,seeds,\
             ds_mean,ds_std,rc_mean,rc_std,is_mean,is_std,as_mean,as_std,\
             ds_deficit_excluded_mean,ds_deficit_excluded_std\n",
        );
        let cell = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
        for r in &self.rows {
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{}",
                r.route_set,
                r.agent,
                r.deficit,
                r.configuration,
                r.expected,
                r.finished,
                r.failed,
                r.seeds
            ));
            for s in [r.ds, r.rc, r.is, r.as_mps, r.ds_deficit_excluded] {
                out.push_str(&format!(",{},{}", cell(s.mean), cell(s.std)));
            }
            out.push('\n');
        }
        out
    }

    /// Writes `report.md`, `report.csv` and `report.json` into `dir`, atomically (the charts
    /// are [`super::write_charts`]; `report.html`, which embeds them, is
    /// [`Report::write_html`]).
    ///
    /// # Errors
    /// [`SuiteError::File`].
    pub fn write(&self, dir: &std::path::Path) -> Result<(), SuiteError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| SuiteError::Results {
            path: dir.join("report.json"),
            message: e.to_string(),
        })?;
        crate::files::write_atomic(&dir.join("report.md"), self.markdown().as_bytes())?;
        crate::files::write_atomic(&dir.join("report.csv"), self.csv().as_bytes())?;
        crate::files::write_atomic(&dir.join("report.json"), json.as_bytes())?;
        Ok(())
    }
}

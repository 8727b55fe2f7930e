//! The step-limit figure: for each row with LLM-RCO at a configured step limit, its RC, IS and
//! DS minus those of the same route set, agent and deficit without LLM-RCO (the suite's
//! `deficit` configuration) — the paper's ΔRC, ΔIS and ΔDS against the limit. As a table in
//! the report and as `step_limit.png`: per route set × agent, a panel per Δ with a group per
//! limit and a bar per deficit, negative Δs below the zero line. The report hands it its
//! rows' means as [`StepRow`]s (this module sits below `report`).

use serde::Serialize;

use super::tables::{Table, unique};
use crate::plot::{BarChart, BarPanel, BarSeries};

/// One step limit's Δs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepDelta {
    /// The route set.
    pub route_set: String,
    /// The agent.
    pub agent: String,
    /// The deficit's label.
    pub deficit: String,
    /// The LLM-RCO configuration.
    pub configuration: String,
    /// Its step limit.
    pub step_limit: usize,
    /// The configuration it is measured against (no LLM-RCO, same deficit).
    pub baseline: String,
    /// ΔRC (points).
    pub d_rc: Option<f64>,
    /// ΔIS (0..1).
    pub d_is: Option<f64>,
    /// ΔDS (points).
    pub d_ds: Option<f64>,
}

/// What the Δs need of a report row.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRow<'a> {
    /// The route set.
    pub route_set: &'a str,
    /// The agent.
    pub agent: &'a str,
    /// The deficit's label.
    pub deficit: &'a str,
    /// The configuration.
    pub configuration: &'a str,
    /// Whether LLM-RCO ran.
    pub rco: bool,
    /// Its step limit when set.
    pub step_limit: Option<usize>,
    /// Mean RC, IS and DS.
    pub rc: Option<f64>,
    /// Mean IS.
    pub is: Option<f64>,
    /// Mean DS.
    pub ds: Option<f64>,
}

fn delta(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some(a? - b?)
}

/// The Δs of every row with LLM-RCO at a step limit that has a row without LLM-RCO under the
/// same deficit, ordered by route set, agent and deficit as in the report, then by limit.
pub fn deltas(rows: &[StepRow]) -> Vec<StepDelta> {
    let base = |r: &StepRow| {
        rows.iter().find(|b| {
            !b.rco
                && b.deficit != "none"
                && (&b.route_set, &b.agent, &b.deficit) == (&r.route_set, &r.agent, &r.deficit)
        })
    };
    let mut out: Vec<(usize, StepDelta)> = Vec::new();
    for r in rows {
        let (true, Some(limit)) = (r.rco, r.step_limit) else {
            continue;
        };
        let Some(b) = base(r) else { continue };
        let first = rows.iter().position(|x| std::ptr::eq(x, b)).unwrap_or(0);
        out.push((
            first,
            StepDelta {
                route_set: r.route_set.to_owned(),
                agent: r.agent.to_owned(),
                deficit: r.deficit.to_owned(),
                configuration: r.configuration.to_owned(),
                step_limit: limit,
                baseline: b.configuration.to_owned(),
                d_rc: delta(r.rc, b.rc),
                d_is: delta(r.is, b.is),
                d_ds: delta(r.ds, b.ds),
            },
        ));
    }
    out.sort_by_key(|(first, d)| (*first, d.step_limit));
    out.into_iter().map(|(_, d)| d).collect()
}

/// The Δ table, when there are Δs.
pub fn table(d: &[StepDelta]) -> Option<Table> {
    if d.is_empty() {
        return None;
    }
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("—".to_owned(), |v| format!("{v:+.digits$}"));
    let rows = d
        .iter()
        .map(|d| {
            vec![
                d.route_set.as_str().into(),
                d.agent.as_str().into(),
                d.deficit.as_str().into(),
                d.step_limit.to_string().into(),
                d.baseline.as_str().into(),
                opt(d.d_rc, 2).into(),
                opt(d.d_is, 3).into(),
                opt(d.d_ds, 2).into(),
            ]
        })
        .collect();
    Some(Table {
        heading: Some("Step limit".into()),
        note: Some(
            "Each LLM-RCO step limit's mean minus the mean of the same deficit without LLM-RCO \
             (the figure's ΔRC, ΔIS, ΔDS; `step_limit.png`)."
                .into(),
        ),
        header: [
            "route set",
            "agent",
            "deficit",
            "step limit",
            "against",
            "ΔRC",
            "ΔIS",
            "ΔDS",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows,
    })
}

/// One Δ of a [`StepDelta`].
type Metric = fn(&StepDelta) -> Option<f64>;

/// The figure: per route set × agent, panels ΔRC, ΔIS and ΔDS, a group per step limit, a bar
/// per deficit.
pub fn chart(d: &[StepDelta]) -> Option<BarChart> {
    let mut panels = Vec::new();
    for key in unique(d.iter().map(|x| x.route_set.as_str())) {
        let of_set: Vec<&StepDelta> = d.iter().filter(|x| x.route_set == key).collect();
        for agent in unique(of_set.iter().map(|x| x.agent.as_str())) {
            let these: Vec<&&StepDelta> = of_set.iter().filter(|x| x.agent == agent).collect();
            let mut limits: Vec<usize> = these.iter().map(|x| x.step_limit).collect();
            limits.sort_unstable();
            limits.dedup();
            let deficits = unique(these.iter().map(|x| x.deficit.as_str()));
            let metrics: [(&str, Metric); 3] = [
                ("ΔRC", |x| x.d_rc),
                ("ΔIS", |x| x.d_is),
                ("ΔDS", |x| x.d_ds),
            ];
            for (name, get) in metrics {
                let series = deficits
                    .iter()
                    .map(|def| BarSeries {
                        name: def.clone(),
                        values: limits
                            .iter()
                            .map(|l| {
                                these
                                    .iter()
                                    .find(|x| &x.deficit == def && x.step_limit == *l)
                                    .and_then(|x| get(x))
                                    .unwrap_or(f64::NAN)
                            })
                            .collect(),
                    })
                    .collect();
                panels.push(BarPanel {
                    title: format!("{name} against the step limit, {key}, {agent}"),
                    y_label: name.to_owned(),
                    groups: limits.iter().map(|l| format!("limit {l}")).collect(),
                    series,
                    y_max: None,
                    value_labels: false,
                });
            }
        }
    }
    if panels.is_empty() {
        return None;
    }
    Some(BarChart {
        panels,
        width: 1000,
        panel_height: 300,
    })
}

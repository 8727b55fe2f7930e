//! The report's charts as PNG, drawn with `crate::plot`: `ds.png` (DS per deficit, a bar per
//! configuration, a panel per route set × agent), `speed_control.png` (LLM-RCO's
//! speed-control shares per deficit, a panel per route set × agent × configuration), when
//! LLM-RCO ran, and `step_limit.png` (the step-limit figure's Δs, `step_limit`), when the suite
//! has step limits.

use crate::plot::{BarChart, BarPanel, BarSeries};

use super::SuiteError;
use super::report::{Report, Row};
use super::tables::unique;

/// The charts' file names, in the order the HTML report shows them.
pub const CHARTS: [&str; 3] = ["ds.png", "speed_control.png", "step_limit.png"];

/// Writes `ds.png`, `speed_control.png` when LLM-RCO ran, and `step_limit.png` when the suite
/// has step limits, into `dir`.
///
/// # Errors
/// [`SuiteError::Plot`].
pub fn write_charts(report: &Report, dir: &std::path::Path) -> Result<(), SuiteError> {
    let charts = [
        ("ds.png", ds_chart(report)),
        ("speed_control.png", speed_control_chart(report)),
        (
            "step_limit.png",
            super::step_limit::chart(&report.step_limit),
        ),
    ];
    for (name, chart) in charts {
        if let Some(chart) = chart {
            chart.write_png(&dir.join(name))?;
        }
    }
    Ok(())
}

fn chart(panels: Vec<BarPanel>) -> Option<BarChart> {
    if panels.is_empty() {
        return None;
    }
    Some(BarChart {
        panels,
        width: 1000,
        panel_height: 320,
    })
}

/// The route set × agent panels, each with its rows.
fn panels_of(report: &Report) -> Vec<(String, Vec<&Row>)> {
    let keys = unique(report.rows.iter().map(|r| r.route_set.as_str()));
    let mut out = Vec::new();
    for set in &keys {
        let agents = unique(
            report
                .rows
                .iter()
                .filter(|r| &r.route_set == set)
                .map(|r| r.agent.as_str()),
        );
        for agent in agents {
            let rows: Vec<&Row> = report
                .rows
                .iter()
                .filter(|r| &r.route_set == set && r.agent == agent)
                .collect();
            out.push((format!("{set}, {agent}"), rows));
        }
    }
    out
}

/// DS per deficit and configuration.
pub(crate) fn ds_chart(report: &Report) -> Option<BarChart> {
    let mut panels = Vec::new();
    for (title, rows) in panels_of(report) {
        let groups = unique(rows.iter().map(|r| r.deficit.as_str()));
        let configs = unique(rows.iter().map(|r| r.configuration.as_str()));
        let series = configs
            .iter()
            .map(|c| BarSeries {
                name: c.clone(),
                values: groups
                    .iter()
                    .map(|g| {
                        rows.iter()
                            .find(|r| &r.configuration == c && &r.deficit == g)
                            .and_then(|r| r.ds.mean)
                            .unwrap_or(f64::NAN)
                    })
                    .collect(),
            })
            .collect();
        panels.push(BarPanel {
            title: format!("DS, {title}"),
            y_label: "DS".into(),
            groups,
            series,
            y_max: Some(100.0),
            value_labels: false,
        });
    }
    chart(panels)
}

/// LLM-RCO's speed-control shares per deficit.
pub(crate) fn speed_control_chart(report: &Report) -> Option<BarChart> {
    let mut panels = Vec::new();
    for (title, rows) in panels_of(report) {
        let with: Vec<&&Row> = rows
            .iter()
            .filter(|r| !r.usage.speed_control_shares.is_empty())
            .collect();
        for c in unique(with.iter().map(|r| r.configuration.as_str())) {
            let these: Vec<&&&Row> = with.iter().filter(|r| r.configuration == c).collect();
            let groups = unique(these.iter().map(|r| r.deficit.as_str()));
            let controls = unique(
                these
                    .iter()
                    .flat_map(|r| r.usage.speed_control_shares.keys().map(String::as_str)),
            );
            let series = controls
                .iter()
                .map(|k| BarSeries {
                    name: k.clone(),
                    values: groups
                        .iter()
                        .map(|g| {
                            these
                                .iter()
                                .find(|r| &r.deficit == g)
                                .and_then(|r| r.usage.speed_control_shares.get(k).copied())
                                .unwrap_or(0.0)
                        })
                        .collect(),
                })
                .collect();
            panels.push(BarPanel {
                title: format!("speed controls (% of steps), {title}, {c}"),
                y_label: "%".into(),
                groups,
                series,
                y_max: Some(100.0),
                value_labels: false,
            });
        }
    }
    chart(panels)
}

//! Grouped bar charts in panels stacked top to bottom: each panel has groups along x (classes,
//! say) and one bar per series in each group (strategies, tasks, models), a y axis from zero
//! (or from below zero when a value is negative: bars then hang from a zero line, as the
//! step-limit figure's Δs do), optional value labels on the bars and a legend.

use std::path::Path;

use plotters::prelude::*;

use super::{FAMILY, PlotError, encode_png, ensure_font, write_atomic};

/// One series: a value per group (NaN draws no bar).
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    /// Legend name.
    pub name: String,
    /// One value per group.
    pub values: Vec<f64>,
}

/// One panel of bars.
#[derive(Debug, Clone, PartialEq)]
pub struct BarPanel {
    /// Caption.
    pub title: String,
    /// Y-axis description.
    pub y_label: String,
    /// Group names along x.
    pub groups: Vec<String>,
    /// Series, each drawn in its colour.
    pub series: Vec<BarSeries>,
    /// Top of the y axis (default: 15 % above the largest value).
    pub y_max: Option<f64>,
    /// Write each bar's value above it.
    pub value_labels: bool,
}

/// A chart of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// The panels, top to bottom.
    pub panels: Vec<BarPanel>,
    /// Image width (px).
    pub width: u32,
    /// Height of each panel (px).
    pub panel_height: u32,
}

/// Series colours, in order (colour-blind-friendly).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(80, 80, 80),
];

fn draw_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

impl BarPanel {
    fn check(&self) -> Result<(), PlotError> {
        if self.groups.is_empty() || self.series.is_empty() {
            return Err(PlotError::Shape(format!(
                "panel {:?} has no groups or no series",
                self.title
            )));
        }
        if let Some(s) = self
            .series
            .iter()
            .find(|s| s.values.len() != self.groups.len())
        {
            return Err(PlotError::Shape(format!(
                "series {:?} has {} values for {} groups",
                s.name,
                s.values.len(),
                self.groups.len()
            )));
        }
        Ok(())
    }

    fn finite(&self) -> impl Iterator<Item = f64> + '_ {
        self.series
            .iter()
            .flat_map(|s| s.values.iter().copied())
            .filter(|v| v.is_finite())
    }

    /// The bottom of the y axis: zero, or 15 % below the smallest value when it is negative.
    fn bottom(&self) -> f64 {
        let m = self.finite().fold(0.0, f64::min);
        if m < 0.0 { m * 1.15 } else { 0.0 }
    }

    fn top(&self) -> f64 {
        self.y_max.unwrap_or_else(|| {
            let m = self.finite().fold(0.0, f64::max);
            if m > 0.0 {
                m * 1.15
            } else if self.bottom() < 0.0 {
                -self.bottom() * 0.1
            } else {
                1.0
            }
        })
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        let n = self.groups.len();
        let (bottom, top) = (self.bottom(), self.top());
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FAMILY, 18))
            .margin(8)
            .margin_right(16)
            .x_label_area_size(28)
            .y_label_area_size(56)
            .build_cartesian_2d(0f64..n as f64, bottom..top)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_desc(&self.y_label)
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 14))
            .draw()
            .map_err(draw_err)?;
        if bottom < 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(0.0, 0.0), (n as f64, 0.0)],
                    BLACK.stroke_width(1),
                )))
                .map_err(draw_err)?;
        }
        let k = self.series.len() as f64;
        let width = 0.8 / k;
        for (j, s) in self.series.iter().enumerate() {
            let colour = PALETTE[j % PALETTE.len()];
            let bars = s
                .values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| {
                    let x0 = i as f64 + 0.1 + j as f64 * width;
                    Rectangle::new(
                        [(x0, 0.0), (x0 + width * 0.92, v.clamp(bottom, top))],
                        colour.filled(),
                    )
                });
            chart
                .draw_series(bars)
                .map_err(draw_err)?
                .label(&s.name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
            if self.value_labels {
                let labels = s
                    .values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(i, &v)| {
                        let x = i as f64 + 0.1 + (j as f64 + 0.1) * width;
                        let text = if v.fract() == 0.0 {
                            format!("{v:.0}")
                        } else {
                            format!("{v:.1}")
                        };
                        let span = top - bottom;
                        let y = if v >= 0.0 {
                            (v + span * 0.02).min(top - span * 0.03)
                        } else {
                            (v - span * 0.02).max(bottom + span * 0.08)
                        };
                        Text::new(text, (x, y), (FAMILY, 11).into_font())
                    });
                chart.draw_series(labels).map_err(draw_err)?;
            }
        }
        // Group names under the axis, centred on each group.
        for (i, g) in self.groups.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, bottom));
            let style = TextStyle::from((FAMILY, 13).into_font()).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Top,
                ),
            );
            area.draw(&Text::new(
                g.as_str(),
                (
                    px - area.get_base_pixel().0,
                    py - area.get_base_pixel().1 + 6,
                ),
                style,
            ))
            .map_err(draw_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(draw_err)?;
        Ok(())
    }
}

impl BarChart {
    /// The chart as RGB pixels, with its width and height.
    ///
    /// # Errors
    /// [`PlotError`] for an empty chart, a series of the wrong length, or a drawing failure.
    pub fn render_rgb(&self) -> Result<(Vec<u8>, u32, u32), PlotError> {
        if self.panels.is_empty() || self.width < 200 || self.panel_height < 120 {
            return Err(PlotError::Shape(format!(
                "{} panels of {}×{} px: need at least one of 200×120",
                self.panels.len(),
                self.width,
                self.panel_height
            )));
        }
        for p in &self.panels {
            p.check()?;
        }
        ensure_font()?;
        let (w, h) = (self.width, self.panel_height * self.panels.len() as u32);
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            let areas = root.split_evenly((self.panels.len(), 1));
            for (panel, area) in self.panels.iter().zip(&areas) {
                panel.draw(area)?;
            }
            root.present().map_err(draw_err)?;
        }
        Ok((buf, w, h))
    }

    /// The chart as a PNG file's bytes.
    ///
    /// # Errors
    /// As [`BarChart::render_rgb`].
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        let (rgb, w, h) = self.render_rgb()?;
        encode_png(&rgb, w, h)
    }

    /// Writes the chart to `path` as PNG, atomically.
    ///
    /// # Errors
    /// As [`BarChart::render_rgb`], and [`PlotError::Write`].
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        write_atomic(path, &self.to_png()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel() -> BarPanel {
        BarPanel {
            title: "accuracy".into(),
            y_label: "%".into(),
            groups: vec!["pedestrian".into(), "bicycle".into()],
            series: vec![
                BarSeries {
                    name: "object".into(),
                    values: vec![80.0, 40.0],
                },
                BarSeries {
                    name: "strategy".into(),
                    values: vec![100.0, f64::NAN],
                },
            ],
            y_max: Some(100.0),
            value_labels: true,
        }
    }

    #[test]
    fn bars_are_drawn_in_their_colours() {
        let chart = BarChart {
            panels: vec![panel(), panel()],
            width: 480,
            panel_height: 240,
        };
        let (rgb, w, h) = chart.render_rgb().unwrap();
        assert_eq!((w, h), (480, 480));
        let count = |c: RGBColor| {
            rgb.chunks_exact(3)
                .filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
                .count()
        };
        // Both series show; the first (three bars, two panels) has more area than none.
        assert!(count(PALETTE[0]) > 500, "{}", count(PALETTE[0]));
        assert!(count(PALETTE[1]) > 500);
        // Text was drawn: dark pixels that are not bars exist.
        assert!(
            rgb.chunks_exact(3)
                .any(|p| p[0] < 60 && p[1] < 60 && p[2] < 60)
        );
        let png = chart.to_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn negative_values_hang_below_a_zero_line() {
        let chart = BarChart {
            panels: vec![BarPanel {
                title: "delta".into(),
                y_label: "Δ".into(),
                groups: vec!["up".into(), "down".into()],
                series: vec![BarSeries {
                    name: "ΔDS".into(),
                    values: vec![40.0, -40.0],
                }],
                y_max: None,
                value_labels: true,
            }],
            width: 400,
            panel_height: 400,
        };
        let (rgb, w, h) = chart.render_rgb().unwrap();
        let c = PALETTE[0];
        let (mut above, mut below) = (0, 0);
        for (k, p) in rgb.chunks_exact(3).enumerate() {
            if (p[0], p[1], p[2]) == (c.0, c.1, c.2) {
                let (x, y) = (k as u32 % w, k as u32 / w);
                if y < h / 2 {
                    above += 1;
                } else {
                    below += 1;
                }
                assert!(x > 0);
            }
        }
        // The zero line is at mid-height: one bar above it, one as large below it.
        assert!(above > 1000, "{above}");
        assert!(below > 1000, "{below}");
        let ratio = f64::from(above) / f64::from(below);
        assert!((0.8..1.25).contains(&ratio), "{above} against {below}");
    }

    #[cfg(unix)]
    #[test]
    fn a_chart_file_takes_the_umask_like_any_new_file() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain");
        std::fs::write(&plain, b"x").unwrap();
        let png = dir.path().join("chart.png");
        let chart = BarChart {
            panels: vec![panel()],
            width: 300,
            panel_height: 200,
        };
        chart.write_png(&png).unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&png), mode(&plain));
    }

    #[test]
    fn bad_shapes_are_refused() {
        let mut p = panel();
        p.series[0].values.pop();
        let chart = BarChart {
            panels: vec![p],
            width: 480,
            panel_height: 240,
        };
        assert!(matches!(chart.render_rgb(), Err(PlotError::Shape(m)) if m.contains("object")));
        let empty = BarChart {
            panels: vec![],
            width: 480,
            panel_height: 240,
        };
        assert!(empty.render_rgb().is_err());
    }
}

//! Plots of an ensemble: the paper's Figure 2 (max depth vs impact speed, with 95 % CIs) and
//! Figure 3 (the same in log-log with the power-law fits), as SVG or PNG by file extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figure_file::{write_figure, DrawResult, Figure, FigureFormat};
use crate::stats::{GroupStats, SpeedPoint};

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {message}")]
pub struct PlotError {
    /// The output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Writes `figure` to `path`, as PNG for a `.png` name and SVG otherwise.
fn render(path: &Path, figure: &impl Figure) -> Result<(), PlotError> {
    let format = FigureFormat::of_path(path).unwrap_or(FigureFormat::Svg);
    write_figure(path, format, (900, 640), figure).map_err(|message| PlotError { path: path.display().to_string(), message })
}

/// Draws Figure 2 (`log_axes == false`) or Figure 3 (`true`) of `groups` into `path`.
pub fn depth_vs_speed(groups: &[GroupStats], path: &Path, log_axes: bool) -> Result<(), PlotError> {
    struct DepthVsSpeed<'a>(&'a [GroupStats], bool);
    impl Figure for DepthVsSpeed<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw(root, self.0, self.1)
        }
    }
    render(path, &DepthVsSpeed(groups, log_axes))
}

/// One labelled series of a [`loglog_curves`] plot; a `reference` is drawn as a thin line
/// without markers in the colour of the curve before it (e.g. that curve's tolerance or
/// spread).
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// (x, y) points, both > 0.
    pub points: Vec<(f64, f64)>,
    /// Draw as a reference line.
    pub reference: bool,
}

/// Draws `curves` in log-log axes into `path` (SVG or PNG by extension); points with a
/// coordinate ≤ 0 are left out (they have no place on log axes).
pub fn loglog_curves(path: &Path, caption: &str, x_desc: &str, y_desc: &str, curves: &[Curve]) -> Result<(), PlotError> {
    struct LogLog<'a>(&'a str, &'a str, &'a str, &'a [Curve]);
    impl Figure for LogLog<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw_loglog(root, self.0, self.1, self.2, self.3)
        }
    }
    render(path, &LogLog(caption, x_desc, y_desc, curves))
}


fn draw_loglog<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let positive = |c: &Curve| c.points.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect::<Vec<_>>();
    let all: Vec<(f64, f64)> = curves.iter().flat_map(positive).collect();
    let range = |values: Vec<f64>| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(0.0, f64::max);
        if lo.is_finite() && hi > lo { (lo / 1.5)..(hi * 1.5) } else { 0.1..10.0 }
    };
    let xs = range(all.iter().map(|p| p.0).collect());
    let ys = range(all.iter().map(|p| p.1).collect());
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xs.log_scale(), ys.log_scale())?;
    chart.configure_mesh().x_desc(x_desc).y_desc(y_desc).draw()?;
    let mut series: usize = 0;
    for curve in curves {
        // A reference line takes the colour of the curve before it.
        if !curve.reference {
            series += 1;
        }
        let colour = COLOURS[series.saturating_sub(1) % COLOURS.len()];
        let points = positive(curve);
        if curve.reference {
            chart
                .draw_series(LineSeries::new(points, colour.mix(0.6).stroke_width(1)))?
                .label(curve.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.mix(0.6)));
        } else {
            chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?;
            chart
                .draw_series(points.iter().map(|(x, y)| Circle::new((*x, *y), 4, colour.filled())))?
                .label(curve.label.clone())
                .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
        }
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(())
}

/// The points of `g` with a mean (at least one run counted): (point, mean, CI half-width), in mm.
fn measured(g: &GroupStats) -> Vec<(&SpeedPoint, f64, Option<f64>)> {
    g.points.iter().filter_map(|p| Some((p, p.mean_max_depth_m? * 1e3, p.ci95_max_depth_m.map(|c| c * 1e3)))).collect()
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, groups: &[GroupStats], log_axes: bool) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let all: Vec<_> = groups.iter().flat_map(measured).collect();
    let v_max = all.iter().map(|(p, ..)| p.impact_speed_m_per_s).fold(1.0, f64::max) * 1.1;
    let v_min = all.iter().map(|(p, ..)| p.impact_speed_m_per_s).fold(f64::INFINITY, f64::min).min(v_max / 2.0) / 1.2;
    let d_max = all.iter().map(|(_, m, c)| m + c.unwrap_or(0.0)).fold(1.0, f64::max) * 1.1;
    let d_min = all.iter().map(|(_, m, _)| m.max(1e-3)).fold(f64::INFINITY, f64::min).min(d_max / 2.0) / 1.5;
    let caption = if log_axes { "Max depth vs impact speed (log-log, power-law fits)" } else { "Max depth vs impact speed" };
    let mut builder = ChartBuilder::on(root);
    builder.caption(caption, ("sans-serif", 24)).margin(20).x_label_area_size(45).y_label_area_size(60);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc("impact speed v0 (m/s)")
                .y_desc("max depth (mm)")
                .draw()?;
            for (k, g) in groups.iter().enumerate() {
                let colour = COLOURS[k % COLOURS.len()];
                let points = measured(g);
                let series: Vec<(f64, f64)> = points.iter().map(|(p, m, _)| (p.impact_speed_m_per_s, *m)).collect();
                let label = match &g.fit {
                    Some(f) => match f.exponent_ci95 {
                        Some((lo, hi)) => format!("{}: b = {:.3} [{:.3}, {:.3}]", g.group, f.exponent, lo, hi),
                        None => format!("{}: b = {:.3}", g.group, f.exponent),
                    },
                    None => g.group.clone(),
                };
                chart
                    .draw_series(series.iter().map(|(x, y)| Circle::new((*x, *y), 4, colour.filled())))?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
                chart.draw_series(points.iter().filter_map(|(p, m, c)| {
                    let c = (*c)?;
                    let v = p.impact_speed_m_per_s;
                    Some(PathElement::new(vec![(v, (m - c).max(d_min)), (v, m + c)], colour))
                }))?;
                // n (and the runs left out as not arrested) beside every point.
                chart.draw_series(points.iter().map(|(p, m, _)| {
                    let text = if p.not_arrested > 0 && p.runs > 0 {
                        format!("{} (+{} n.a.)", p.runs, p.not_arrested)
                    } else {
                        p.runs.to_string()
                    };
                    Text::new(text, (p.impact_speed_m_per_s, *m), ("sans-serif", 11).into_font().color(&colour))
                }))?;
                if log_axes {
                    if let Some(f) = &g.fit {
                        // Over the fitted speeds only.
                        let (lo, hi) = f.speed_range_m_per_s;
                        let curve: Vec<(f64, f64)> = (0..=50)
                            .map(|i| {
                                let v = lo * (hi / lo).powf(i as f64 / 50.0);
                                (v, f.prefactor * v.powf(f.exponent) * 1e3)
                            })
                            .collect();
                        chart.draw_series(LineSeries::new(curve, colour.stroke_width(2)))?;
                    }
                } else {
                    chart.draw_series(LineSeries::new(series, colour))?;
                }
            }
            chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
        }};
    }
    if log_axes {
        body!(builder.build_cartesian_2d((v_min..v_max).log_scale(), (d_min..d_max).log_scale())?);
    } else {
        body!(builder.build_cartesian_2d(0.0..v_max, 0.0..d_max)?);
    }
    Ok(())
}

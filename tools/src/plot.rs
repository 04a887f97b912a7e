//! Plots of an ensemble: the paper's Figure 2 (max depth vs impact speed, with 95 % CIs) and
//! Figure 3 (the same in log-log with the power-law fits), as SVG or PNG by file extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::stats::GroupStats;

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

/// Draws Figure 2 (`log_axes == false`) or Figure 3 (`true`) of `groups` into `path`.
pub fn depth_vs_speed(groups: &[GroupStats], path: &Path, log_axes: bool) -> Result<(), PlotError> {
    let error = |e: &dyn std::fmt::Display| PlotError { path: path.display().to_string(), message: e.to_string() };
    let size = (900, 640);
    let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw(&root, groups, log_axes).map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))
    } else {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw(&root, groups, log_axes).map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, groups: &[GroupStats], log_axes: bool) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let points = || groups.iter().flat_map(|g| g.points.iter());
    let v_max = points().map(|p| p.impact_speed_m_per_s).fold(1.0, f64::max) * 1.1;
    let v_min = points().map(|p| p.impact_speed_m_per_s).fold(f64::INFINITY, f64::min).min(v_max / 2.0) / 1.2;
    let d_max = points().map(|p| (p.mean_max_depth_m + p.ci95_max_depth_m) * 1e3).fold(1.0, f64::max) * 1.1;
    let d_min = points().map(|p| (p.mean_max_depth_m * 1e3).max(1e-3)).fold(f64::INFINITY, f64::min).min(d_max / 2.0) / 1.5;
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
                let series: Vec<(f64, f64)> =
                    g.points.iter().map(|p| (p.impact_speed_m_per_s, p.mean_max_depth_m * 1e3)).collect();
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
                chart.draw_series(g.points.iter().filter(|p| p.ci95_max_depth_m > 0.0).map(|p| {
                    let (v, m, c) = (p.impact_speed_m_per_s, p.mean_max_depth_m * 1e3, p.ci95_max_depth_m * 1e3);
                    PathElement::new(vec![(v, (m - c).max(d_min)), (v, m + c)], colour)
                }))?;
                if log_axes {
                    if let Some(f) = &g.fit {
                        let curve: Vec<(f64, f64)> = (0..=50)
                            .map(|i| {
                                let v = v_min * (v_max / v_min).powf(i as f64 / 50.0);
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

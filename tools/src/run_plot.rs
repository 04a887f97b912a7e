//! The figure of one run: depth and vertical velocity against time, the deceleration against
//! the speed with the paper's eq. 1 fit, and the energy partition over time — from the
//! recording alone, through [`crate::analysis::analyse_in_full`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::Analysis;
use crate::figure_file::{write_figure, DrawResult, Figure, FigureFormat};
use crate::plot::{tick_label, COLOURS};

const FONT: &str = "sans-serif";
const SIZE_PX: (u32, u32) = (1300, 950);

/// Writes the four-panel figure of `analysis` to `path` in `format`.
pub fn write_run_figure(analysis: &Analysis, path: &Path, format: FigureFormat) -> Result<(), String> {
    write_figure(path, format, SIZE_PX, &RunFigure(analysis))
}

struct RunFigure<'a>(&'a Analysis);

impl Figure for RunFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let a = self.0;
        root.fill(&WHITE)?;
        let s = &a.stats;
        let title = format!(
            "{}: D = {} mm, v₀ = {} m/s, seed {} — max depth {:.3} mm, {}",
            Path::new(&s.file).file_name().map_or(s.file.clone(), |n| n.to_string_lossy().into_owned()),
            s.projectile_diameter_m * 1e3,
            s.impact_speed_m_per_s,
            s.seed,
            s.max_depth_m * 1e3,
            s.stop_reason.name()
        );
        let (header, body) = root.split_vertically(40);
        header.draw_text(&title, &(FONT, 20).into_font().color(&BLACK), (20, 10))?;
        let panels = body.split_evenly((2, 2));
        let t0 = a.projectile.first().map_or(0.0, |p| p.time_s);
        let ms = |t: f64| (t - t0) * 1e3;
        let depth: Vec<(f64, f64)> = a.projectile.iter().map(|p| (ms(p.time_s), p.depth_m * 1e3)).collect();
        let speed: Vec<(f64, f64)> = a.projectile.iter().map(|p| (ms(p.time_s), p.vy_m_per_s)).collect();
        time_panel(&panels[0], "depth of the projectile's lowest point below the surface", "depth (mm)", &depth, Some((s.time_of_max_depth_s * 1e3, s.max_depth_m * 1e3)))?;
        time_panel(&panels[1], "vertical velocity of the projectile", "v_y (m/s)", &speed, None)?;
        drag_panel(&panels[2], a)?;
        energy_panel(&panels[3], a, t0)
    }
}

/// (lo, hi) of `values` with a margin, never empty.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    (lo - pad, hi + pad)
}

fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    marked: Option<(f64, f64)>,
) -> DrawResult<DB> {
    let (x0, x1) = span(points.iter().map(|p| p.0));
    let (y0, y1) = span(points.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(area).caption(caption, (FONT, 17)).margin(12).x_label_area_size(45).y_label_area_size(65).build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().max_light_lines(1).x_desc("time since launch (ms)").y_desc(y_desc).axis_desc_style((FONT, 16)).label_style((FONT, 13)).x_label_formatter(&|v| tick_label(*v)).y_label_formatter(&|v| tick_label(*v)).draw()?;
    chart.draw_series(LineSeries::new(points.iter().copied(), COLOURS[0].stroke_width(2)))?;
    if let Some((t, d)) = marked {
        chart.draw_series(std::iter::once(Circle::new((t, d), 5, COLOURS[1].filled())))?;
        // In the lower right corner, which a depth curve leaves empty (it ends near its
        // deepest point), not beside the point, where the curve runs.
        let plot = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot.dim_in_pixel();
        let label = format!("● max {d:.3} mm at {t:.3} ms");
        plot.draw_text(&label, &(FONT, 14).into_font().color(&COLOURS[1]), (w as i32 - 230, h as i32 - 28))?;
    }
    Ok(())
}

fn drag_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult<DB> {
    let samples = &a.drag_samples;
    let (x0, x1) = span(samples.iter().map(|p| p.0).chain(std::iter::once(0.0)));
    let (y0, y1) = span(samples.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption("deceleration against speed over the first descent (eq. 1)", (FONT, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0.max(0.0)..x1, y0..y1)?;
    chart.configure_mesh().max_light_lines(1).x_desc("speed |v_y| (m/s)").y_desc("−dv/dt (m/s²)").axis_desc_style((FONT, 16)).label_style((FONT, 13)).x_label_formatter(&|v| tick_label(*v)).y_label_formatter(&|v| tick_label(*v)).draw()?;
    chart
        .draw_series(samples.iter().map(|&(v, d)| Circle::new((v, d), 2, COLOURS[0].mix(0.5).filled())))?
        .label(format!("samples ({})", samples.len()))
        .legend(|(x, y)| Circle::new((x + 8, y), 3, COLOURS[0].filled()));
    if let Some(f) = a.stats.drag {
        let curve = |law: &dyn Fn(f64) -> f64| (0..=60).map(|k| x0.max(0.0) + (x1 - x0.max(0.0)) * f64::from(k) / 60.0).map(|v| (v, law(v))).collect::<Vec<_>>();
        chart
            .draw_series(LineSeries::new(curve(&|v| f.alpha_per_m * v * v + f.beta_per_s * v + f.gamma_m_per_s2), COLOURS[1].stroke_width(2)))?
            .label(format!(
                "αv² + βv + γ: α = {} 1/m, β = {} 1/s, γ = {} m/s² (residual {:.0} %)",
                tick_label(f.alpha_per_m),
                tick_label(f.beta_per_s),
                tick_label(f.gamma_m_per_s2),
                100.0 * f.relative_residual
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], COLOURS[1].stroke_width(2)));
        let p = f.poncelet;
        chart
            .draw_series(LineSeries::new(curve(&|v| p.alpha_per_m * v * v + p.gamma_m_per_s2), COLOURS[2].stroke_width(2)))?
            .label(format!("Poncelet αv² + γ (residual {:.0} %)", 100.0 * p.relative_residual))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], COLOURS[2].stroke_width(2)));
    }
    chart.configure_series_labels().position(SeriesLabelPosition::UpperLeft).label_font((FONT, 12)).background_style(WHITE.mix(0.85)).border_style(BLACK).draw()?;
    Ok(())
}

fn energy_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, a: &Analysis, t0: f64) -> DrawResult<DB> {
    let launch = a.stats.launch_energy_j;
    let Some(e0) = a.energy.first() else { return Ok(()) };
    type Term = (&'static str, RGBColor, fn(&crate::analysis::samples::EnergySample) -> f64);
    let terms: [Term; 6] = [
        ("kinetic + rotational (all discs)", COLOURS[0], |e| e.kinetic_j + e.rotational_j),
        ("elastic (springs)", COLOURS[3], |e| e.elastic_j),
        ("gravitational", COLOURS[4], |e| e.gravitational_j),
        ("dissipated: normal damping", COLOURS[1], |e| e.dissipated_normal_j),
        ("dissipated: friction", COLOURS[2], |e| e.dissipated_friction_j),
        ("balance error", BLACK, |e| e.balance_error_j),
    ];
    let series: Vec<Vec<(f64, f64)>> = terms
        .iter()
        .map(|(_, _, value)| a.energy.iter().map(|e| ((e.time_s - t0) * 1e3, (value(e) - value(e0)) / launch)).collect())
        .collect();
    let (x0, x1) = span(a.energy.iter().map(|e| (e.time_s - t0) * 1e3));
    let (y0, y1) = span(series.iter().flatten().map(|p| p.1));
    // The legend in a strip of its own below the chart: inside, it covered curves.
    let (area, legend) = area.split_vertically(area.dim_in_pixel().1 - 44);
    for (k, (label, colour, _)) in terms.iter().enumerate() {
        let (x, y) = (70 + 210 * (k % 3) as i32, 4 + 20 * (k / 3) as i32);
        legend.draw(&PathElement::new(vec![(x, y + 7), (x + 18, y + 7)], colour.stroke_width(2)))?;
        legend.draw_text(label, &(FONT, 12).into_font().color(&BLACK), (x + 24, y))?;
    }
    let mut chart = ChartBuilder::on(&area)
        .caption("energy partition: change since launch / launch kinetic energy", (FONT, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().max_light_lines(1).x_desc("time since launch (ms)").y_desc("fraction of ½mv₀²").axis_desc_style((FONT, 16)).label_style((FONT, 13)).x_label_formatter(&|v| tick_label(*v)).y_label_formatter(&|v| tick_label(*v)).draw()?;
    for ((_, colour, _), points) in terms.iter().zip(series) {
        chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?;
    }
    Ok(())
}

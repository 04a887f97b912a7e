//! Plots of an ensemble: the paper's Figure 2 (max depth vs impact speed, with 95 % CIs) and
//! Figure 3 (the same in log-log with the power-law fits), as SVG or PNG by file extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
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

/// Series colours, readable on white (matplotlib's tab10, reordered: the first six are the
/// most distinct).
pub(crate) const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// Writes `figure` to `path`, as PNG for a `.png` name and SVG otherwise.
fn render(path: &Path, size_px: (u32, u32), figure: &impl Figure) -> Result<(), PlotError> {
    let format = FigureFormat::of_path(path).unwrap_or(FigureFormat::Svg);
    write_figure(path, format, size_px, figure).map_err(|message| PlotError { path: path.display().to_string(), message })
}

/// Draws Figure 2 (`log_axes == false`) or Figure 3 (`true`) of `groups` into `path`, each
/// group named in the legend by its entry of `names` (lines split at `\n`; e.g.
/// [`group_label`]s).
pub fn depth_vs_speed(groups: &[GroupStats], names: &[String], path: &Path, log_axes: bool) -> Result<(), PlotError> {
    struct DepthVsSpeed<'a>(&'a [GroupStats], &'a [String], bool);
    impl Figure for DepthVsSpeed<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw(root, self.0, self.1, self.2)
        }
    }
    // Tall enough for the legend: 80 px above it, each entry 52 px and 18 more a name line.
    let legend_px: usize = names.iter().map(|n| 52 + 18 * n.lines().count().saturating_sub(1)).sum();
    let height = (80 + legend_px + 70).max(700) as u32;
    render(path, (1150, height), &DepthVsSpeed(groups, names, log_axes))
}

/// One labelled series of a [`loglog_curves`] plot; a `reference` is drawn as a thin line
/// without markers in the colour of the curve before it (e.g. that curve's tolerance or
/// spread).
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// (x, y) points, both > 0.
    pub points: Vec<(f64, f64)>,
    /// A short label beside each point (`N = 50`), or none (empty).
    pub point_labels: Vec<String>,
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
    render(path, (1200, 680), &LogLog(caption, x_desc, y_desc, curves))
}


fn draw_loglog<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    // The legend beside the plot, not over it (inside, it covered points).
    let (width, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(width - 360);
    let positive = |c: &Curve| c.points.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect::<Vec<_>>();
    let all: Vec<(f64, f64)> = curves.iter().flat_map(positive).collect();
    let range = |values: Vec<f64>| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(0.0, f64::max);
        if lo.is_finite() && hi > lo { (lo / 1.5)..(hi * 1.5) } else { 0.1..10.0 }
    };
    let xs = range(all.iter().map(|p| p.0).collect());
    let ys = range(all.iter().map(|p| p.1).collect());
    let ((x_bold, x_light), (y_bold, y_light)) = (log_ticks(xs.start, xs.end), log_ticks(ys.start, ys.end));
    let mut chart = ChartBuilder::on(&plot)
        .caption(caption, (FONT, 24))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(
            xs.log_scale().with_key_points(x_bold).with_light_points(x_light),
            ys.log_scale().with_key_points(y_bold).with_light_points(y_light),
        )?;
    let format = |v: &f64| tick_label(*v);
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 17))
        .x_label_formatter(&format)
        .y_label_formatter(&format)
        .draw()?;
    let mut series: usize = 0;
    let mut y = 60;
    for curve in curves {
        // A reference line takes the colour of the curve before it.
        if !curve.reference {
            series += 1;
        }
        let colour = COLOURS[series.saturating_sub(1) % COLOURS.len()];
        let points = positive(curve);
        if curve.reference {
            chart.draw_series(LineSeries::new(points, colour.mix(0.6).stroke_width(1)))?;
            legend.draw(&PathElement::new(vec![(12, y + 8), (32, y + 8)], colour.mix(0.6).stroke_width(1)))?;
        } else {
            chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?;
            chart.draw_series(points.iter().map(|(x, y)| Circle::new((*x, *y), 4, colour.filled())))?;
            let font = (FONT, 13).into_font().color(&colour);
            chart.draw_series(curve.point_labels.iter().zip(&points).map(|(text, p)| EmptyElement::at(*p) + Text::new(text.clone(), (6, -16), font.clone())))?;
            legend.draw(&Circle::new((22, y + 8), 4, colour.filled()))?;
        }
        legend.draw_text(&curve.label, &(FONT, 15).into_font().color(&BLACK), (40, y))?;
        y += 24;
    }
    Ok(())
}

/// The points of `g` with a mean (at least one run counted): (point, mean, CI half-width), in mm.
fn measured(g: &GroupStats) -> Vec<(&SpeedPoint, f64, Option<f64>)> {
    g.points.iter().filter_map(|p| Some((p, p.mean_max_depth_m? * 1e3, p.ci95_half_width_max_depth_m.map(|c| c * 1e3)))).collect()
}

/// A group's name for a reader: `D = 2 mm` for a projectile diameter, `name = value` with
/// lengths (keys ending in `_m`) in mm otherwise.
pub fn group_label(group_by: &str, value: &str) -> String {
    let name = group_by.rsplit('.').next().unwrap_or(group_by);
    let parsed = value.parse::<f64>().ok();
    match (name, parsed) {
        ("projectile_diameter_m", Some(d)) => format!("D = {} mm", tick_label(d * 1e3)),
        (n, Some(x)) if n.ends_with("_m") => format!("{} = {} mm", n.trim_end_matches("_m"), tick_label(x * 1e3)),
        (n, _) => format!("{n} = {value}"),
    }
}

/// A tick or label number: at most four significant digits, without trailing zeros
/// (`5`, `20`, `0.5`, `1.25`), never two ticks of one axis with the same text for 1-2-5 ticks.
/// Below 10⁻³ in magnitude it has an exponent (`1.23e-5`); below 10⁻¹² it is a tick's
/// rounding error about zero (`0`).
pub(crate) fn tick_label(x: f64) -> String {
    if x.abs() < 1e-12 {
        return "0".into();
    }
    if x.abs() < 1e-3 {
        let text = format!("{x:.2e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        return format!("{}e{exponent}", mantissa.trim_end_matches('0').trim_end_matches('.'));
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
}

/// Ticks of a log axis over `lo..hi`: labelled ones at 1, 2 and 5 times the powers of ten
/// (only 1 over more than 2.5 decades; every grid line on an axis that would have fewer than
/// two), light grid lines at 1…9 times them. An axis of less than a decade gets evenly spaced
/// ticks instead (1, 2 or 5 × 10ᵏ apart, about six), each labelled: 20, 30, …, 70 m/s rather
/// than 20 and 50 alone.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let decades = (hi / lo).log10();
    if decades < 1.0 {
        let step = nice_step((hi - lo) / 6.0);
        let ticks: Vec<f64> = ((lo / step).ceil() as i64..=(hi / step).floor() as i64).map(|k| k as f64 * step).collect();
        return (ticks.clone(), ticks);
    }
    let mantissas: &[f64] = if decades > 2.5 { &[1.0] } else { &[1.0, 2.0, 5.0] };
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let mut power = 10f64.powf(lo.log10().floor());
    while power <= hi {
        for m in 1..=9 {
            let v = power * f64::from(m);
            if (lo..=hi).contains(&v) {
                light.push(v);
                if mantissas.contains(&f64::from(m)) {
                    bold.push(v);
                }
            }
        }
        power *= 10.0;
    }
    if bold.len() < 2 {
        // A narrow axis: label every grid line.
        bold.clone_from(&light);
    }
    (bold, light)
}

/// The step of 1, 2 or 5 × 10ᵏ nearest to `raw` (> 0).
fn nice_step(raw: f64) -> f64 {
    let power = 10f64.powf(raw.log10().floor());
    let mantissa = match raw / power {
        m if m < 1.5 => 1.0,
        m if m < 3.5 => 2.0,
        m if m < 7.5 => 5.0,
        _ => 10.0,
    };
    mantissa * power
}

/// How a point is marked: filled circle (n ≥ 2, with its CI bar), hollow circle (one run, no
/// CI), triangle where some runs are censored (not arrested: the mean is a lower bound).
fn marker<DB: DrawingBackend>(
    point: &SpeedPoint,
    colour: RGBColor,
) -> DynElement<'static, DB, (i32, i32)> {
    let style = if point.runs >= 2 { colour.filled() } else { colour.stroke_width(2) };
    match (point.not_arrested > 0, point.runs >= 2) {
        (true, true) => TriangleMarker::new((0, 0), 7, style).into_dyn(),
        // plotters fills every `TriangleMarker`: the hollow one as a closed path.
        (true, false) => PathElement::new(vec![(0, -7), (6, 4), (-6, 4), (0, -7)], style).into_dyn(),
        (false, _) => Circle::new((0, 0), 5, style).into_dyn(),
    }
}

const FONT: &str = "sans-serif";

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, groups: &[GroupStats], names: &[String], log_axes: bool) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (width, height) = root.dim_in_pixel();
    let (body, caption) = root.split_vertically(height - 56);
    let (plot, legend) = body.split_horizontally(width - 300);
    let all: Vec<_> = groups.iter().flat_map(measured).collect();
    let speeds = || groups.iter().flat_map(|g| g.points.iter().map(|p| p.impact_speed_m_per_s));
    let v_max = speeds().fold(1.0, f64::max) * 1.1;
    let v_min = speeds().fold(f64::INFINITY, f64::min).min(v_max / 2.0) / 1.2;
    let d_max = all.iter().map(|(_, m, c)| m + c.unwrap_or(0.0)).fold(1.0, f64::max) * 1.1;
    let d_min = all.iter().map(|(_, m, c)| (m - c.unwrap_or(0.0)).max(m / 2.0).max(1e-3)).fold(f64::INFINITY, f64::min).min(d_max / 2.0) / 1.2;
    let title = if log_axes { "Max depth vs impact speed (log-log, power-law fits)" } else { "Max depth vs impact speed" };
    let mut builder = ChartBuilder::on(&plot);
    builder.caption(title, (FONT, 24)).margin(20).x_label_area_size(55).y_label_area_size(75);
    if log_axes {
        let (x_bold, x_light) = log_ticks(v_min, v_max);
        let (y_bold, y_light) = log_ticks(d_min, d_max);
        let x = (v_min..v_max).log_scale().with_key_points(x_bold).with_light_points(x_light);
        let y = (d_min..d_max).log_scale().with_key_points(y_bold).with_light_points(y_light);
        // plotters' default limit of light lines; the key points' own (1…9 per decade) are fewer.
        axes_and_series(&mut builder.build_cartesian_2d(x, y)?, groups, d_min, true, 10)?;
    } else {
        axes_and_series(&mut builder.build_cartesian_2d(0.0..v_max, 0.0..d_max)?, groups, 0.0, false, 1)?;
    }
    legend_panel(&legend, groups, names)?;
    caption.draw_text(
        "Points: mean max depth of the runs at one speed; bars: 95 % CI of the mean (Student t);",
        &(FONT, 15).into_font().color(&BLACK),
        (20, 6),
    )?;
    caption.draw_text(
        "number beside a point: runs n (k censored). Hollow: one run, no CI; triangle: censored runs, the mean a lower bound \
         (not fitted); a chevron: a bar cut by the axis.",
        &(FONT, 15).into_font().color(&BLACK),
        (20, 28),
    )?;
    Ok(())
}

/// The axes (at most `light_lines` grid lines between labelled ones) and the groups' points,
/// CI bars, run counts and fits (log axes) or connecting lines (linear).
fn axes_and_series<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    groups: &[GroupStats],
    d_floor: f64,
    log_axes: bool,
    light_lines: usize,
) -> DrawResult<DB>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let format = |v: &f64| tick_label(*v);
    chart
        .configure_mesh()
        .max_light_lines(light_lines)
        .x_desc("impact speed v₀ (m/s)")
        .y_desc("max depth (mm)")
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 16))
        .x_label_formatter(&format)
        .y_label_formatter(&format)
        .draw()?;
    for (k, g) in groups.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let points = measured(g);
        chart.draw_series(points.iter().filter_map(|(p, m, c)| {
            let c = (*c)?;
            let v = p.impact_speed_m_per_s;
            Some(PathElement::new(vec![(v, (m - c).max(d_floor)), (v, m + c)], colour.stroke_width(1)))
        }))?;
        // A bar cut by the axis ends in a chevron at it.
        chart.draw_series(points.iter().filter(|(_, m, c)| c.is_some_and(|c| m - c < d_floor)).map(|(p, ..)| {
            EmptyElement::at((p.impact_speed_m_per_s, d_floor)) + PathElement::new(vec![(-4, -6), (0, 0), (4, -6)], colour.stroke_width(1))
        }))?;
        if log_axes {
            if let Some(f) = &g.fit {
                // Over the fitted speeds only; a power law is straight on log-log axes, so its
                // two ends draw it exactly (a polyline of many points snaps to a staircase).
                let (lo, hi) = f.speed_range_m_per_s;
                let at = |v: f64| (v, f.prefactor * v.powf(f.exponent) * 1e3);
                chart.draw_series(LineSeries::new([at(lo), at(hi)], colour.stroke_width(2)))?;
            }
        } else {
            let line: Vec<(f64, f64)> = points.iter().map(|(p, m, _)| (p.impact_speed_m_per_s, *m)).collect();
            chart.draw_series(LineSeries::new(line, colour.mix(0.5).stroke_width(1)))?;
        }
        chart.draw_series(points.iter().map(|(p, m, _)| EmptyElement::at((p.impact_speed_m_per_s, *m)) + marker(p, colour)))?;
        let font = (FONT, 12).into_font().color(&colour);
        chart.draw_series(points.iter().map(|(p, m, _)| {
            let text = if p.not_arrested > 0 { format!("{} ({} censored)", p.runs, p.not_arrested) } else { p.runs.to_string() };
            // Even groups' counts right of their points, odd groups' left, each pair a line
            // lower than the one before: coinciding points (the slowest speeds, where depths
            // are alike) keep readable labels.
            let row = 4 + 13 * (k / 2) as i32;
            let x = if k % 2 == 0 { 7 } else { -9 - 7 * text.chars().count() as i32 };
            EmptyElement::at((p.impact_speed_m_per_s, *m)) + Text::new(text, (x, row), font.clone())
        }))?;
    }
    Ok(())
}

/// The legend beside the plot: each group's marker, name (one line per line of it) and
/// fitted exponent.
fn legend_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, groups: &[GroupStats], names: &[String]) -> DrawResult<DB> {
    let mut y = 80;
    for (k, (g, name)) in groups.iter().zip(names).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        area.draw(&Circle::new((16, y + 8), 6, colour.filled()))?;
        let mut lines = name.lines();
        area.draw_text(lines.next().unwrap_or_default(), &(FONT, 18).into_font().color(&BLACK), (30, y))?;
        for line in lines {
            y += 18;
            area.draw_text(line, &(FONT, 13).into_font().color(&BLACK), (30, y + 4))?;
        }
        let fit = match &g.fit {
            Some(f) => {
                let (lo, hi) = f.speed_range_m_per_s;
                let ci = match f.exponent_ci95 {
                    Some(i) => format!(" [{:.2}, {:.2}]", i.low, i.high),
                    None => String::new(),
                };
                let two = if f.points == 2 { ", 2 points" } else { "" };
                format!("b = {:.3}{ci}, {}–{} m/s{two}", f.exponent, tick_label(lo), tick_label(hi))
            }
            None => "no fit".to_string(),
        };
        area.draw_text(&fit, &(FONT, 14).into_font().color(&colour), (30, y + 22))?;
        y += 52;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_groups_with_units_and_ticks_without_duplicates() {
        assert_eq!(group_label("projectile_diameter_m", "0.002"), "D = 2 mm");
        assert_eq!(group_label("projectile_diameter_m", "0.0025"), "D = 2.5 mm");
        assert_eq!(group_label("scene.bed.radius_m", "0.0005"), "radius = 0.5 mm");
        assert_eq!(group_label("scene.contact.bed_bed.friction_coefficient", "0.1"), "friction_coefficient = 0.1");
        let (bold, light) = log_ticks(4.0, 72.0);
        assert_eq!(bold, [5.0, 10.0, 20.0, 50.0]);
        assert_eq!(light.len(), 6 + 7, "4…9, 10…70");
        let labels: Vec<String> = bold.iter().map(|&v| tick_label(v)).collect();
        assert_eq!(labels, ["5", "10", "20", "50"]);
        let (bold, _) = log_ticks(0.8, 30.0);
        assert_eq!(bold.iter().map(|&v| tick_label(v)).collect::<Vec<_>>(), ["1", "2", "5", "10", "20"]);
        assert_eq!(log_ticks(6.0, 9.5).0, [6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5], "within a decade: evenly spaced");
        let (bold, light) = log_ticks(16.7, 71.5);
        assert_eq!(bold.iter().map(|&v| tick_label(v)).collect::<Vec<_>>(), ["20", "30", "40", "50", "60", "70"]);
        assert_eq!(bold, light, "each grid line labelled");
        assert_eq!(log_ticks(5.6, 19.0).0.iter().map(|&v| tick_label(v)).collect::<Vec<_>>(), ["6", "8", "10", "12", "14", "16", "18"]);
        assert_eq!(tick_label(0.05), "0.05");
        assert_eq!(tick_label(1.25), "1.25");
        assert_eq!(tick_label(15.0), "15");
        assert_eq!(tick_label(-2.2e-17), "0", "a tick's rounding error about zero");
        assert_eq!(tick_label(1.234e-5), "1.23e-5");
        assert_eq!(tick_label(5e-4), "5e-4");
    }
}

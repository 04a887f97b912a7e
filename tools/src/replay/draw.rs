//! The drawing itself, on any plotters backend (PNG and SVG share it).

use plotters::coord::Shift;
use plotters::prelude::{Circle, DrawingArea, DrawingBackend, Rectangle, RGBColor, ShapeStyle};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, IntoFont, TextStyle, BLACK, WHITE};

use super::colour::{projectile_rgb, SpeedScale};
use crate::figure_file::{DrawResult, Figure};
use super::decoded::ParticleFrame;
use super::geometry::BoxGeometry;
use super::layout::Layout;

/// One panel: a frame and its title.
pub struct Panel<'a> {
    /// The frame drawn.
    pub frame: &'a ParticleFrame,
    /// Its title (the time).
    pub title: String,
}

/// Everything the drawing needs.
pub struct Sketch<'a> {
    /// Pixel geometry.
    pub layout: Layout,
    /// The panels, left to right.
    pub panels: Vec<Panel<'a>>,
    /// Index of the projectile in each frame.
    pub projectile: Option<usize>,
    /// The box, if known.
    pub container: Option<BoxGeometry>,
    /// Disc colours.
    pub speed: SpeedScale,
    /// The fastest bed disc drawn (m/s): above the scale's top, the colour bar ends in "≥".
    pub fastest_m_per_s: f64,
    /// The slowest bed disc drawn (m/s): below the scale's bottom, it begins with "≤".
    pub slowest_m_per_s: f64,
    /// Length of the scale bar (m).
    pub scale_bar_m: f64,
}

const WALL: RGBColor = RGBColor(110, 110, 110);
const FONT: &str = "sans-serif";

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

fn rect<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: (i32, i32), b: (i32, i32), style: ShapeStyle) -> DrawResult<DB> {
    if a.0 >= b.0 || a.1 >= b.1 {
        return Ok(());
    }
    root.draw(&Rectangle::new([a, b], style))
}

fn text_style<'a>(size: f64, pos: Pos) -> TextStyle<'a> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK).pos(pos)
}

/// Draws the discs of panel `k` (bed first, projectile last and on top).
fn discs<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sketch<'_>, k: usize) -> DrawResult<DB> {
    let f = s.panels[k].frame;
    let l = &s.layout;
    let mut order: Vec<usize> = (0..f.len()).filter(|i| Some(*i) != s.projectile).collect();
    order.extend(s.projectile.filter(|p| *p < f.len()));
    for i in order {
        let (x, y, r) = (f64::from(f.x_m[i]), f64::from(f.y_m[i]), f64::from(f.radius_m[i]));
        if !(x.is_finite() && y.is_finite() && r.is_finite()) || y - r > l.world.y1 {
            continue;
        }
        let centre = l.to_px(k, x, y);
        let radius = l.length_px(r).round().max(1.0) as u32;
        if Some(i) == s.projectile {
            root.draw(&Circle::new(centre, radius, rgb(projectile_rgb()).filled()))?;
            root.draw(&Circle::new(centre, radius, BLACK.stroke_width(2)))?;
        } else {
            root.draw(&Circle::new(centre, radius, rgb(s.speed.colour(f.speed(i))).filled()))?;
        }
    }
    Ok(())
}

/// White bands over everything outside the panel windows: clips discs that reach past them.
fn masks<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &Layout) -> DrawResult<DB> {
    let (w, h) = (l.size_px.0 as i32, l.size_px.1 as i32);
    let (_, top) = l.view_origin(0);
    let bottom = top + l.view_px.1;
    let white = WHITE.filled();
    rect(root, (0, 0), (w, top), white)?;
    rect(root, (0, bottom), (w, h), white)?;
    let mut left = 0;
    for k in 0..l.panels {
        let (x, _) = l.view_origin(k);
        rect(root, (left, top), (x, bottom), white)?;
        left = x + l.view_px.0;
    }
    rect(root, (left, top), (w, bottom), white)
}

/// The box walls of panel `k`, drawn just outside the box.
fn walls<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sketch<'_>, k: usize) -> DrawResult<DB> {
    let Some(b) = s.container else {
        return Ok(());
    };
    let l = &s.layout;
    let t = l.wall_px;
    let (_, view_top) = l.view_origin(k);
    let (x_left, y_floor) = l.to_px(k, 0.0, 0.0);
    let (x_right, y_rim) = l.to_px(k, b.width_m, b.height_m.unwrap_or(l.world.y1));
    let y_rim = y_rim.max(view_top);
    let style = WALL.filled();
    if b.bottom {
        rect(root, (x_left - t, y_floor), (x_right + t, y_floor + t), style)?;
    }
    if b.left {
        rect(root, (x_left - t, y_rim), (x_left, y_floor), style)?;
    }
    if b.right {
        rect(root, (x_right, y_rim), (x_right + t, y_floor), style)?;
    }
    Ok(())
}

/// Titles above the panels.
fn titles<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sketch<'_>) -> DrawResult<DB> {
    let l = &s.layout;
    let style = text_style(19.0, Pos::new(HPos::Center, VPos::Bottom));
    for (k, panel) in s.panels.iter().enumerate() {
        let (x, y) = l.view_origin(k);
        root.draw_text(&panel.title, &style, (x + l.view_px.0 / 2, y - 8))?;
    }
    Ok(())
}

/// Formats a length in mm without trailing zeros ("2 mm", "0.5 mm").
fn mm(metres: f64) -> String {
    let v = metres * 1e3;
    let text = format!("{v:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    format!("{text} mm")
}

/// `v` with `digits` significant digits, in plain notation between 10⁻³ and 10⁵
/// ("16.8", "0.392"), in scientific notation otherwise ("3.92e-6").
fn significant(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let exponent = v.abs().log10().floor() as i32;
    if (-3..5).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = digits.saturating_sub(1))
    }
}

/// Scale bar, colour bar and projectile key, in the strip under the panels.
fn legend<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sketch<'_>) -> DrawResult<DB> {
    let l = &s.layout;
    let y = l.legend_top() + 14;
    let small = text_style(15.0, Pos::new(HPos::Left, VPos::Center));
    let under = text_style(14.0, Pos::new(HPos::Center, VPos::Top));

    // Scale bar under the first panel, with end ticks.
    let (x0, _) = l.view_origin(0);
    let bar = l.length_px(s.scale_bar_m).round().max(1.0) as i32;
    rect(root, (x0, y - 3), (x0 + bar, y + 3), BLACK.filled())?;
    rect(root, (x0, y - 8), (x0 + 2, y + 8), BLACK.filled())?;
    rect(root, (x0 + bar - 2, y - 8), (x0 + bar, y + 8), BLACK.filled())?;
    root.draw_text(&mm(s.scale_bar_m), &small, (x0 + bar + 10, y))?;

    // Colour bar: bottom → top speed.
    // Centred in a wide picture, right after the scale bar in a narrow one.
    let cx = (x0 + bar + 100).max(l.size_px.0 as i32 / 2 - 180);
    root.draw_text("speed", &small, (cx, y))?;
    let (bar_x, bar_w, steps) = (cx + 58, 220, 110);
    for j in 0..steps {
        let a = bar_x + j * bar_w / steps;
        let b = bar_x + (j + 1) * bar_w / steps;
        let (lo, hi) = (s.speed.min_m_per_s, s.speed.max_m_per_s);
        let colour = s.speed.colour(lo + (hi - lo) * (f64::from(j) + 0.5) / f64::from(steps));
        rect(root, (a, y - 8), (b, y + 8), rgb(colour).filled())?;
    }
    root.draw(&Rectangle::new([(bar_x, y - 8), (bar_x + bar_w, y + 8)], BLACK.stroke_width(1)))?;
    let bottom = if s.speed.min_m_per_s == 0.0 {
        "0".to_string()
    } else {
        let saturated = if s.slowest_m_per_s < s.speed.min_m_per_s { "≤ " } else { "" };
        format!("{saturated}{}", significant(s.speed.min_m_per_s, 3))
    };
    root.draw_text(&bottom, &under, (bar_x, y + 12))?;
    let saturated = if s.fastest_m_per_s > s.speed.max_m_per_s { "≥ " } else { "" };
    let top = format!("{saturated}{} m/s", significant(s.speed.max_m_per_s, 3));
    root.draw_text(&top, &under, (bar_x + bar_w, y + 12))?;

    // Projectile key.
    if s.projectile.is_some() {
        let px = bar_x + bar_w + 70;
        rect(root, (px, y - 8), (px + 16, y + 8), rgb(projectile_rgb()).filled())?;
        root.draw(&Rectangle::new([(px, y - 8), (px + 16, y + 8)], BLACK.stroke_width(2)))?;
        root.draw_text("projectile", &small, (px + 24, y))?;
    }
    Ok(())
}

impl Figure for Sketch<'_> {
    /// Draws the whole picture on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        draw(root, self)
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sketch<'_>) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    for k in 0..s.panels.len() {
        discs(root, s, k)?;
    }
    masks(root, &s.layout)?;
    for k in 0..s.panels.len() {
        walls(root, s, k)?;
    }
    titles(root, s)?;
    legend(root, s)
}

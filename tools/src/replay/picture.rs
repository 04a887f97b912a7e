//! `--picture`: a row of bed panels from the recording alone (the paper's Figure 1).
//!
//! One panel per requested simulated time, each drawn from the `/particles/state` frame at or
//! just before it: discs as filled circles at world size coloured by speed (one viridis scale
//! for all panels, from 0 to the 99th percentile of the bed discs' speeds in the panels, so that
//! a few ejected grains do not wash out the bed, or a fixed range given for comparing runs;
//! faster discs take the top colour; a colour bar gives the range), the projectile in the
//! viewer's orange with a black rim, the box walls (from the `scene` metadata) in grey, each panel titled with
//! its frame's time in ms, and a scale bar in mm. PNG and SVG come from the same drawing code.

use std::path::Path;

use crate::figure_file::{write_figure, FigureFormat};

use super::colour::SpeedScale;
use super::draw::{Panel, Sketch};
use super::{ReplayError, Result};
use super::McapFile;
use super::frames::{FrameCatalogue, RecordedFrame};
use super::geometry::{box_geometry, projectile_index, BoxGeometry, ProjectileChoice};
use super::layout::{scale_bar_m, Layout, World};

/// Panels drawn when no time is given, evenly spaced from the first frame to the last.
pub const DEFAULT_PANELS: usize = 5;

/// Most panels in one picture (a row of them: beyond this each is too narrow to read, and the
/// image's memory grows with their number).
pub const MAX_PANELS: usize = 24;

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct PictureOptions {
    /// Simulated times of the panels (s); `None` = [`DEFAULT_PANELS`] evenly spaced over the
    /// recorded frames.
    pub times_s: Option<Vec<f64>>,
    /// Width of each panel's window (px); `None` = fitted so that the smallest disc has a
    /// radius of at least [`MIN_DISC_RADIUS_PX`], within 320–640 px.
    pub panel_width_px: Option<u32>,
    /// Speeds at the bottom and top of the colour scale (m/s), the same for every picture
    /// drawn with them; `None` = 0 to the [`SPEED_SCALE_QUANTILE`] of this picture's bed discs.
    pub speed_range_m_per_s: Option<(f64, f64)>,
}

/// Radius of the smallest disc in a picture with the default width (px): smaller circles,
/// whose radii are whole pixels, would show rounding gaps between touching discs.
pub const MIN_DISC_RADIUS_PX: f64 = 5.0;

/// Quantile of the bed discs' speeds at the top of the colour scale.
pub const SPEED_SCALE_QUANTILE: f64 = 0.99;

impl Default for PictureOptions {
    fn default() -> Self {
        Self { times_s: None, panel_width_px: None, speed_range_m_per_s: None }
    }
}

/// One panel as drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelReport {
    /// The time asked for (s).
    pub requested_s: f64,
    /// The time of the frame drawn (s).
    pub frame_time_s: f64,
    /// Its step.
    pub step: u64,
    /// Its sequence number on `/particles/state`.
    pub sequence: u32,
    /// Discs drawn (projectile included).
    pub discs: usize,
}

/// What [`draw_picture`] drew.
#[derive(Clone, Debug, PartialEq)]
pub struct PictureReport {
    /// The panels, left to right.
    pub panels: Vec<PanelReport>,
    /// Speed of the bottom of the colour scale (m/s): 0 unless given.
    pub speed_min_m_per_s: f64,
    /// Speed of the top of the colour scale (m/s): as given, or the
    /// [`SPEED_SCALE_QUANTILE`] of the bed discs' speeds.
    pub speed_max_m_per_s: f64,
    /// The fastest bed disc drawn (m/s).
    pub fastest_m_per_s: f64,
    /// Which disc is the projectile, and why.
    pub projectile: ProjectileChoice,
    /// The box, if the metadata describes it.
    pub container: Option<BoxGeometry>,
    /// Length of the scale bar (m).
    pub scale_bar_m: f64,
    /// Picture width (px).
    pub width_px: u32,
    /// Picture height (px).
    pub height_px: u32,
    /// Doubts worth reporting (projectile radius mismatch, discs outside the window, …).
    pub warnings: Vec<String>,
}

/// `count` times evenly spaced from `first` to `last` (s).
fn evenly_spaced(first: f64, last: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![first],
        n => (0..n)
            .map(|k| if k + 1 == n { last } else { first + (last - first) * k as f64 / (n - 1) as f64 })
            .collect(),
    }
}

/// The world window: the box (if known) and every disc; the top is the highest disc, but no
/// higher than the side walls unless the projectile is above them.
fn world_window(frames: &[RecordedFrame], container: Option<BoxGeometry>, projectile: Option<usize>) -> Option<World> {
    let (mut x0, mut x1, mut y0) = container.map_or((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY), |b| (0.0, b.width_m, 0.0));
    let (mut top, mut projectile_top) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for f in frames.iter().map(|f| &f.frame) {
        for i in 0..f.len() {
            let (x, y, r) = (f64::from(f.x_m[i]), f64::from(f.y_m[i]), f64::from(f.radius_m[i]));
            if !(x.is_finite() && y.is_finite() && r.is_finite()) {
                continue;
            }
            x0 = x0.min(x - r);
            x1 = x1.max(x + r);
            y0 = y0.min(y - r);
            top = top.max(y + r);
            if Some(i) == projectile {
                projectile_top = projectile_top.max(y + r);
            }
        }
    }
    if let Some(h) = container.and_then(|b| b.height_m) {
        top = if top.is_finite() { top.min(h.max(projectile_top)) } else { h };
    }
    let width = x1 - x0;
    if !(width.is_finite() && width > 0.0 && top.is_finite() && top > y0) {
        return None;
    }
    Some(World { x0, x1, y0, y1: top + 0.03 * width })
}

/// The `q` quantile of sorted `values` (the smallest value with at least a fraction `q` of
/// the values at or below it); 0 for no value.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// A panel width giving the smallest disc a radius of [`MIN_DISC_RADIUS_PX`], within 320–640 px.
fn fitted_width_px(frames: &[RecordedFrame], world: World) -> u32 {
    let smallest = frames
        .iter()
        .flat_map(|f| f.frame.radius_m.iter().map(|r| f64::from(*r)))
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    let wanted = MIN_DISC_RADIUS_PX / smallest * world.width();
    if wanted.is_finite() { wanted.ceil().clamp(320.0, 640.0) as u32 } else { 320 }
}

/// Draws the picture at `out` (format from its extension) and reports what it drew.
pub fn draw_picture(file: &McapFile, out: &Path, options: &PictureOptions) -> Result<PictureReport> {
    let format = FigureFormat::of_path(out)
        .ok_or_else(|| ReplayError::Invalid(format!("picture {}: the name must end in .png or .svg", out.display())))?;
    let unavailable = |reason: String| ReplayError::Unavailable { path: file.name().to_string(), reason };
    let catalogue = FrameCatalogue::new(file)?;
    let times = match &options.times_s {
        Some(t) if t.is_empty() => return Err(ReplayError::Invalid("--times: no time given".into())),
        Some(t) if t.len() > MAX_PANELS => {
            return Err(ReplayError::Invalid(format!("--times: {} times given; a picture has at most {MAX_PANELS} panels", t.len())))
        }
        Some(t) => t.clone(),
        None => {
            let (first, last) =
                catalogue.first_and_last()?.ok_or_else(|| unavailable("no /particles/state frame to draw".into()))?;
            evenly_spaced(first.frame.time_s, last.frame.time_s, DEFAULT_PANELS)
        }
    };
    let frames = times.iter().map(|t| catalogue.at_or_before(*t)).collect::<Result<Vec<_>>>()?;
    let first = &frames[0].frame;
    let projectile = projectile_index(file, first.len(), first.radius_m.last().map(|r| f64::from(*r)))?;
    let mut warnings = projectile.warnings.clone();
    if frames.iter().any(|f| f.frame.len() != first.len()) {
        warnings.push("the frames drawn do not all have the same number of discs".into());
    }
    let container = box_geometry(file);
    if container.is_none() {
        warnings.push("no box.width_m in the scene metadata: no walls drawn, window fitted to the discs".into());
    }
    let world = world_window(&frames, container, projectile.index)
        .ok_or_else(|| unavailable("the frames have no finite disc to frame the picture".into()))?;
    let mut speeds: Vec<f64> = frames
        .iter()
        .flat_map(|f| (0..f.frame.len()).filter(|i| Some(*i) != projectile.index).map(move |i| f.frame.speed(i)))
        .filter(|v| v.is_finite())
        .collect();
    speeds.sort_by(f64::total_cmp);
    let fastest = speeds.last().copied().unwrap_or(0.0);
    let slowest = speeds.first().copied().unwrap_or(0.0);
    let speed = match options.speed_range_m_per_s {
        None => SpeedScale::up_to(quantile(&speeds, SPEED_SCALE_QUANTILE)),
        Some((lo, hi)) => SpeedScale::between(lo, hi).ok_or_else(|| {
            ReplayError::Invalid(format!("speed range {lo}–{hi} m/s: it needs 0 ≤ lowest < highest, both finite"))
        })?,
    };
    let width_px = options.panel_width_px.unwrap_or_else(|| fitted_width_px(&frames, world));
    let layout = Layout::new(world, frames.len(), width_px);
    let clipped: usize = frames
        .iter()
        .map(|f| (0..f.frame.len()).filter(|i| f64::from(f.frame.y_m[*i]) - f64::from(f.frame.radius_m[*i]) > world.y1).count())
        .sum();
    if clipped > 0 {
        warnings.push(format!("{clipped} disc images lie above the window (over the side walls) and are not shown"));
    }
    let sketch = Sketch {
        layout,
        panels: frames.iter().map(|f| Panel { frame: &f.frame, title: format!("t = {:.3} ms", f.frame.time_s * 1e3) }).collect(),
        projectile: projectile.index,
        container,
        speed,
        fastest_m_per_s: fastest,
        slowest_m_per_s: slowest,
        scale_bar_m: scale_bar_m(world.width()),
    };
    let draw_error = |reason: String| ReplayError::Draw { path: out.display().to_string(), reason };
    write_figure(out, format, layout.size_px, &sketch).map_err(draw_error)?;
    Ok(PictureReport {
        panels: times
            .iter()
            .zip(&frames)
            .map(|(t, f)| PanelReport {
                requested_s: *t,
                frame_time_s: f.frame.time_s,
                step: f.frame.step,
                sequence: f.sequence,
                discs: f.frame.len(),
            })
            .collect(),
        speed_min_m_per_s: speed.min_m_per_s,
        speed_max_m_per_s: speed.max_m_per_s,
        fastest_m_per_s: fastest,
        projectile,
        container,
        scale_bar_m: sketch.scale_bar_m,
        width_px: layout.size_px.0,
        height_px: layout.size_px.1,
        warnings,
    })
}

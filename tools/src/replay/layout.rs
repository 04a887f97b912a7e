//! Where things go in a picture: the world window shown, its scale, and the pixel boxes of
//! the panels, titles and legend.

/// The world rectangle every panel shows (m; the box's inner bottom-left corner is the
/// origin, +y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct World {
    /// Left edge (m).
    pub x0: f64,
    /// Right edge (m).
    pub x1: f64,
    /// Bottom edge (m).
    pub y0: f64,
    /// Top edge (m).
    pub y1: f64,
}

impl World {
    /// Width (m).
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height (m).
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
}

/// Pixel geometry of a row of panels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// The world window of each panel.
    pub world: World,
    /// Number of panels.
    pub panels: usize,
    /// Pixels per metre.
    pub px_per_m: f64,
    /// Width and height of a panel's window (px).
    pub view_px: (i32, i32),
    /// Thickness of the drawn walls, outside the window (px).
    pub wall_px: i32,
    /// Outer margin (px).
    pub margin_px: i32,
    /// Height of the title strip above the panels (px).
    pub title_px: i32,
    /// Gap between panels, walls included (px).
    pub gap_px: i32,
    /// Height of the legend strip under the panels (px).
    pub legend_px: i32,
    /// Whole picture (px).
    pub size_px: (u32, u32),
}

/// Width of the legend beyond the scale bar (px): its label, the colour bar with its labels,
/// the projectile key.
const LEGEND_WIDTH_PX: i32 = 600;

impl Layout {
    /// Lays out `panels` panels showing `world`, each `view_width_px` wide.
    pub fn new(world: World, panels: usize, view_width_px: u32) -> Self {
        let view_w = view_width_px.clamp(40, 4000) as i32;
        let px_per_m = f64::from(view_w) / world.width();
        let view_h = ((world.height() * px_per_m).round() as i32).clamp(20, 8000);
        let wall_px = (view_w / 80).clamp(2, 6);
        let (margin_px, title_px, gap_px, legend_px) = (14, 34, 18, 78);
        let n = panels.max(1) as i32;
        let panel_w = view_w + 2 * wall_px;
        // The scale bar is at most a quarter of the window; the legend follows it.
        let legend_w = 2 * margin_px + wall_px + view_w / 4 + LEGEND_WIDTH_PX;
        let width = (2 * margin_px + n * panel_w + (n - 1) * gap_px).max(legend_w);
        let height = margin_px + title_px + view_h + wall_px + legend_px + margin_px;
        Self {
            world,
            panels: panels.max(1),
            px_per_m,
            view_px: (view_w, view_h),
            wall_px,
            margin_px,
            title_px,
            gap_px,
            legend_px,
            size_px: (width as u32, height as u32),
        }
    }

    /// Top-left pixel of panel `k`'s window.
    pub fn view_origin(&self, k: usize) -> (i32, i32) {
        let panel_w = self.view_px.0 + 2 * self.wall_px;
        (self.margin_px + self.wall_px + k as i32 * (panel_w + self.gap_px), self.margin_px + self.title_px)
    }

    /// Pixel of world point `(x, y)` in panel `k`.
    pub fn to_px(&self, k: usize, x: f64, y: f64) -> (i32, i32) {
        let (ox, oy) = self.view_origin(k);
        let px = f64::from(ox) + (x - self.world.x0) * self.px_per_m;
        let py = f64::from(oy) + (self.world.y1 - y) * self.px_per_m;
        (px.round() as i32, py.round() as i32)
    }

    /// A world length in pixels.
    pub fn length_px(&self, metres: f64) -> f64 {
        metres * self.px_per_m
    }

    /// Top of the legend strip (px).
    pub fn legend_top(&self) -> i32 {
        self.margin_px + self.title_px + self.view_px.1 + self.wall_px + 10
    }
}

/// A round length (1, 2 or 5 × 10^k m) close to a quarter of `width_m`, for a scale bar.
pub fn scale_bar_m(width_m: f64) -> f64 {
    let target = 0.25 * width_m;
    if !(target.is_finite() && target > 0.0) {
        return 1e-3;
    }
    let decade = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * decade).find(|l| *l <= target).unwrap_or(decade)
}

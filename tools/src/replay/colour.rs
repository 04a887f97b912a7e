//! The speed colour scale of the pictures (viridis: dark purple at rest → yellow when fast;
//! perceptually uniform and readable in grey scale).

/// Viridis at 9 evenly spaced stops (sRGB).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Colour of the projectile: the viewer's orange (`plunge_schemas::viewer`), absent from viridis.
pub fn projectile_rgb() -> (u8, u8, u8) {
    let [r, g, b] = plunge_schemas::viewer::PROJECTILE_RGB.map(|c| (c * 255.0).round() as u8);
    (r, g, b)
}

/// Viridis at `t` in [0, 1] (clamped), interpolated linearly between stops.
pub fn viridis(t: f64) -> (u8, u8, u8) {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Maps speeds in `[min_m_per_s, max_m_per_s]` linearly onto viridis; slower discs get the
/// bottom colour, faster ones the top colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedScale {
    /// Speed of the bottom colour (m/s, ≥ 0).
    pub min_m_per_s: f64,
    /// Speed of the top colour (m/s, > `min_m_per_s`).
    pub max_m_per_s: f64,
}

impl SpeedScale {
    /// A scale from 0 to `max_m_per_s` (a non-positive or non-finite value becomes 1 m/s).
    pub fn up_to(max_m_per_s: f64) -> Self {
        Self { min_m_per_s: 0.0, max_m_per_s: if max_m_per_s.is_finite() && max_m_per_s > 0.0 { max_m_per_s } else { 1.0 } }
    }

    /// A scale over `min_m_per_s..max_m_per_s`, if 0 ≤ min < max, both finite.
    pub fn between(min_m_per_s: f64, max_m_per_s: f64) -> Option<Self> {
        (min_m_per_s >= 0.0 && min_m_per_s < max_m_per_s && max_m_per_s.is_finite()).then_some(Self { min_m_per_s, max_m_per_s })
    }

    /// Colour of a disc moving at `speed_m_per_s`.
    pub fn colour(&self, speed_m_per_s: f64) -> (u8, u8, u8) {
        viridis((speed_m_per_s - self.min_m_per_s) / (self.max_m_per_s - self.min_m_per_s))
    }
}

//! The speed colour scale of the pictures (viridis: dark purple at rest → yellow when fast;
//! perceptually uniform and readable in grey scale).

/// Colour of the projectile: the viewer's orange (`plunge_schemas::viewer`), absent from viridis.
pub fn projectile_rgb() -> (u8, u8, u8) {
    let [r, g, b] = plunge_schemas::viewer::PROJECTILE_RGB.map(|c| (c * 255.0).round() as u8);
    (r, g, b)
}

/// Viridis at `t` in [0, 1] (clamped; NaN is 0), from the colorous crate's table.
pub fn viridis(t: f64) -> (u8, u8, u8) {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let c = colorous::VIRIDIS.eval_continuous(t);
    (c.r, c.g, c.b)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_runs_from_viridis_purple_to_yellow_getting_lighter() {
        // Viridis's published end colours: #440154 and #fde725.
        assert_eq!(viridis(0.0), (0x44, 0x01, 0x54));
        assert_eq!(viridis(1.0), (0xfd, 0xe7, 0x25));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(viridis(2.0), viridis(1.0));
        let luma = |(r, g, b): (u8, u8, u8)| 0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b);
        let l: Vec<f64> = (0..=20).map(|k| luma(viridis(k as f64 / 20.0))).collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]), "lightness rises along the scale: {l:?}");
        let scale = SpeedScale::between(10.0, 20.0).expect("scale");
        assert_eq!((scale.colour(5.0), scale.colour(15.0), scale.colour(30.0)), (viridis(0.0), viridis(0.5), viridis(1.0)));
    }
}

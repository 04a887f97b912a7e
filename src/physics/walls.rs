//! Half-plane walls: a point on the boundary and the unit normal pointing into the domain.

use glam::DVec2;

/// A half-plane wall; discs live on the side its normal points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// Short name for messages and recordings ("bottom", "left", "right").
    pub name: &'static str,
    /// A point on the wall's boundary line (m).
    pub point_m: DVec2,
    /// Unit normal pointing into the domain.
    pub inward_normal: DVec2,
}

impl Wall {
    /// Signed distance of `position_m` from the wall line, positive inside the domain (m).
    #[inline(always)]
    pub fn distance_m(&self, position_m: DVec2) -> f64 {
        (position_m - self.point_m).dot(self.inward_normal)
    }

    /// The three walls of an open-top box `[0, width_m]` with its floor at y = 0.
    pub fn open_box(width_m: f64) -> [Wall; 3] {
        [
            Wall { name: "bottom", point_m: DVec2::ZERO, inward_normal: DVec2::Y },
            Wall { name: "left", point_m: DVec2::ZERO, inward_normal: DVec2::X },
            Wall { name: "right", point_m: DVec2::new(width_m, 0.0), inward_normal: DVec2::NEG_X },
        ]
    }
}

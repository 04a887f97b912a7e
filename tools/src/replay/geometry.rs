//! What a picture needs besides the discs, from the recording's metadata: the box and which
//! disc is the projectile.

use plunge_schemas::topics;

use super::decode::decode_payload;
use super::decode::DecodeOptions;
use super::decoded::Decoded;
use super::Result;
use super::McapFile;
use super::MessageFilter;

/// The container, from the `scene` metadata (`box.width_m`, `box.height_m`, `box.walls`).
/// Its inner bottom-left corner is the origin, +y up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxGeometry {
    /// Inner width (m).
    pub width_m: f64,
    /// Side-wall height (m), if recorded.
    pub height_m: Option<f64>,
    /// Whether there is a bottom wall (at y = 0).
    pub bottom: bool,
    /// Whether there is a left wall (at x = 0).
    pub left: bool,
    /// Whether there is a right wall (at x = width).
    pub right: bool,
}

/// Reads the box from the `scene` metadata; `None` without `box.width_m`. Walls default to
/// bottom, left and right when `box.walls` is absent or unreadable.
pub fn box_geometry(file: &McapFile) -> Option<BoxGeometry> {
    let width_m = file.metadata_f64("scene", "box.width_m").filter(|w| w.is_finite() && *w > 0.0)?;
    let height_m = file.metadata_f64("scene", "box.height_m").filter(|h| h.is_finite() && *h > 0.0);
    let walls: Option<Vec<String>> = file.metadata_value("scene", "box.walls").and_then(|w| serde_json::from_str(w).ok());
    let has = |name: &str| walls.as_ref().is_none_or(|w| w.iter().any(|x| x == name));
    Some(BoxGeometry { width_m, height_m, bottom: has("bottom"), left: has("left"), right: has("right") })
}

/// Which disc of a `/particles/state` frame is the projectile, and how that was decided.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectileChoice {
    /// Index into the frame's arrays, if there is a projectile.
    pub index: Option<usize>,
    /// How it was found (for diagnostics).
    pub reason: String,
    /// Doubts (e.g. the radius disagrees with the `scene` metadata).
    pub warnings: Vec<String>,
}

/// Finds the projectile among `disc_count` discs: the last one when the `run` metadata says
/// `kind = impact`; otherwise the first `/checkpoint`'s `projectile_index`; otherwise none.
/// `last_radius_m`, the last disc's radius, is checked against `projectile.radius_m` from the
/// `scene` metadata.
pub fn projectile_index(file: &McapFile, disc_count: usize, last_radius_m: Option<f64>) -> Result<ProjectileChoice> {
    let mut warnings = Vec::new();
    let kind = file.metadata_value("run", "kind");
    let (index, reason) = if kind == Some("impact") && disc_count > 0 {
        (Some(disc_count - 1), "run metadata kind = impact: the last disc".to_string())
    } else {
        match first_checkpoint_projectile(file)? {
            Some(i) if i >= 0 && (i as usize) < disc_count => {
                (Some(i as usize), format!("/checkpoint projectile_index = {i}"))
            }
            Some(i) if i >= 0 => {
                warnings.push(format!("/checkpoint projectile_index {i} is beyond the frame's {disc_count} discs"));
                (None, "no projectile".to_string())
            }
            Some(_) => (None, "/checkpoint projectile_index = -1: no projectile".to_string()),
            None => (None, format!("run kind {:?} and no /checkpoint: no projectile", kind.unwrap_or("(absent)"))),
        }
    };
    if let (Some(i), Some(expected), Some(r)) =
        (index, file.metadata_f64("scene", "projectile.radius_m"), last_radius_m.filter(|_| index == disc_count.checked_sub(1)))
    {
        if (r - expected).abs() > 1e-6 * expected.abs().max(1e-12) {
            warnings.push(format!(
                "disc {i} (taken as the projectile) has radius {r:e} m, the scene's projectile.radius_m is {expected:e} m"
            ));
        }
    }
    Ok(ProjectileChoice { index, reason, warnings })
}

/// `projectile_index` of the first `/checkpoint` message, if there is one (reads one chunk).
fn first_checkpoint_projectile(file: &McapFile) -> Result<Option<i32>> {
    let filter = MessageFilter::topic(topics::CHECKPOINT);
    let Some(message) = file.messages(&filter).next() else {
        return Ok(None);
    };
    let message = message?;
    match decode_payload(&message, DecodeOptions::default()) {
        Ok(Decoded::Checkpoint(c)) => Ok(Some(c.projectile_index)),
        _ => Ok(None),
    }
}

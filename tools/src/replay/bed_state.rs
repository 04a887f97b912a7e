//! `--at T`: the whole bed at a simulated time, as CSV.

use std::io::Write;

use super::decoded::ParticleFrame;
use super::Result;
use super::McapFile;
use super::frames::{FrameCatalogue, RecordedFrame};

/// Header of the bed-state CSV.
pub const BED_STATE_HEADER: &str = "id,x_m,y_m,vx_m_per_s,vy_m_per_s,angle_rad,omega_rad_per_s,radius_m";

/// The `/particles/state` frame at or just before simulated time `time_s` (s).
pub fn bed_state_at(file: &McapFile, time_s: f64, nearest: bool) -> Result<RecordedFrame> {
    FrameCatalogue::new(file)?.at(time_s, nearest)
}

/// Writes `frame` as CSV: [`BED_STATE_HEADER`], then one row per disc (f32 values as the
/// shortest text that reads back to the same f32). A frame whose columns differ in length
/// is an [`std::io::ErrorKind::InvalidData`] error.
pub fn write_bed_state_csv(out: &mut impl Write, frame: &ParticleFrame) -> std::io::Result<()> {
    frame.check_columns().map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    writeln!(out, "{BED_STATE_HEADER}")?;
    for i in 0..frame.len() {
        writeln!(
            out,
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            frame.id[i],
            frame.x_m[i],
            frame.y_m[i],
            frame.vx_m_per_s[i],
            frame.vy_m_per_s[i],
            frame.angle_rad[i],
            frame.omega_rad_per_s[i],
            frame.radius_m[i]
        )?;
    }
    Ok(())
}

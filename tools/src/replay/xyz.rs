//! Extended XYZ output (the format OVITO, ASE and VMD read): one frame per
//! `/particles/state` message, SI units.
//!
//! Each frame is the disc count, a comment line of `key=value` pairs (`Lattice` — the box,
//! its thickness as the third vector —, `Properties`, `Time` in s, `step`, `pbc`), then one
//! line per disc: `id type radius_m x_m y_m 0 vx vy 0 0 0 ω` (`type` `projectile` or `bed`;
//! positions and velocities as 3-vectors in the plane z = 0, the angular velocity about z). Values are the recorded f32 numbers in
//! their shortest exact form (positional from 10⁻³ to 10⁶, with an exponent outside).

use std::io::Write;

use super::decoded::ParticleFrame;
use plunge_format::number::number_f32;

/// The columns of every frame, in extended XYZ's `name:type:count` form; OVITO maps `id`,
/// `type`, `radius`, `pos`, `velo` and `omega` to its particle identifier, (named) particle
/// type, radius, position, velocity and angular velocity.
pub const PROPERTIES: &str = "id:I:1:type:S:1:radius:R:1:pos:R:3:velo:R:3:omega:R:3";

/// The `type` of the projectile's line; every other disc is [`BED_TYPE`].
pub const PROJECTILE_TYPE: &str = "projectile";
/// The `type` of a bed disc's line.
pub const BED_TYPE: &str = "bed";

/// The box of the frames: width, height and thickness (m), for the `Lattice` key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct XyzCell {
    /// Inner width (m).
    pub width_m: f64,
    /// Height of the side walls (m).
    pub height_m: f64,
    /// Disc thickness (m).
    pub thickness_m: f64,
}

/// Writes `frame` as one extended XYZ frame; the disc whose id is `projectile_id` (an impact
/// recording's last) is typed `projectile`, the others `bed`.
pub fn write_xyz_frame(out: &mut impl Write, frame: &ParticleFrame, cell: Option<XyzCell>, projectile_id: Option<u32>) -> std::io::Result<()> {
    writeln!(out, "{}", frame.id.len())?;
    if let Some(c) = cell {
        write!(out, "Lattice=\"{} 0 0 0 {} 0 0 0 {}\" ", c.width_m, c.height_m, c.thickness_m)?;
    }
    writeln!(out, "Properties={PROPERTIES} Time={} step={} pbc=\"F F F\"", frame.time_s, frame.step)?;
    for k in 0..frame.id.len() {
        let n = |column: &[f32]| number_f32(column[k]);
        writeln!(
            out,
            "{} {} {} {} {} 0 {} {} 0 0 0 {}",
            frame.id[k],
            if Some(frame.id[k]) == projectile_id { PROJECTILE_TYPE } else { BED_TYPE },
            n(&frame.radius_m),
            n(&frame.x_m),
            n(&frame.y_m),
            n(&frame.vx_m_per_s),
            n(&frame.vy_m_per_s),
            n(&frame.omega_rad_per_s)
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_its_count_a_comment_and_one_line_per_disc() {
        let frame = ParticleFrame {
            step: 7,
            time_s: 0.00025,
            id: vec![0, 4],
            x_m: vec![0.001, 0.0025],
            y_m: vec![0.002, 0.1],
            vx_m_per_s: vec![0.0, -1.5],
            vy_m_per_s: vec![3.25, 0.0],
            angle_rad: vec![0.0, 0.0],
            omega_rad_per_s: vec![10.0, -0.5],
            radius_m: vec![0.0005, 0.0015],
        };
        let mut out = Vec::new();
        write_xyz_frame(&mut out, &frame, Some(XyzCell { width_m: 0.05, height_m: 0.08, thickness_m: 0.001 }), Some(4)).expect("write");
        let text = String::from_utf8(out).expect("utf-8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], "2");
        assert_eq!(lines[1], format!("Lattice=\"0.05 0 0 0 0.08 0 0 0 0.001\" Properties={PROPERTIES} Time=0.00025 step=7 pbc=\"F F F\""));
        assert_eq!(lines[2], "0 bed 5e-4 0.001 0.002 0 0 3.25 0 0 0 10");
        assert_eq!(lines[3], "4 projectile 0.0015 0.0025 0.1 0 -1.5 0 0 0 0 -0.5");
        // As many columns as the properties declare.
        let columns: usize = PROPERTIES.split(':').skip(2).step_by(3).map(|n| n.parse::<usize>().expect("count")).sum();
        assert!(lines[2..].iter().all(|l| l.split(' ').count() == columns));
    }
}

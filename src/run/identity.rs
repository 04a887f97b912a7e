//! What an impact physically starts from, as a content hash: the bed at launch, every disc's
//! state and every spring as f64 bits, in the launch's numbering (a function of the bed's
//! content, `bed::order`). Two recordings of one impact on one bed share it whatever the
//! bytes of their bed files (a bed re-prepared with other metadata, a CSV of the same discs
//! and springs); `plunge-stats` counts them once.

use sha2::{Digest, Sha256};

use crate::physics::World;

/// The SHA-256 (hex) of the bed discs (all but `projectile`) and springs of `world`.
pub fn launch_bed_sha256(world: &World, projectile: usize) -> String {
    let p = &world.particles;
    let mut hash = Sha256::new();
    for i in (0..p.len()).filter(|&i| i != projectile) {
        for v in [
            p.position_m[i].x,
            p.position_m[i].y,
            p.velocity_m_per_s[i].x,
            p.velocity_m_per_s[i].y,
            p.angle_rad[i],
            p.omega_rad_per_s[i],
            p.radius_m[i],
            p.mass_kg[i],
        ] {
            hash.update(v.to_bits().to_le_bytes());
        }
    }
    for (a, b, spring) in world.contacts.springs(Some(projectile)) {
        hash.update(a.to_le_bytes());
        hash.update(b.to_le_bytes());
        hash.update(spring.to_bits().to_le_bytes());
    }
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

//! The radii of a bed's discs (`bed.diameter_spread`): all equal, or drawn uniformly in
//! [r(1 − s), r(1 + s)] with the scene's seed, on a random stream of their own (so the
//! positions a protocol draws do not depend on the sizes' draw, and equal discs draw nothing).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scene::Scene;

/// The ChaCha8 stream the sizes are drawn from (the positions use stream 0).
const SIZES_STREAM: u64 = 2;

/// The radius of each of `scene`'s bed discs, in the order the protocols place them (m).
/// The same scene and seed give the same radii, bit for bit.
pub fn radii(scene: &Scene) -> Vec<f64> {
    let (r, s) = (scene.bed.radius_m, scene.bed.diameter_spread);
    if s == 0.0 {
        return vec![r; scene.bed.count];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    rng.set_stream(SIZES_STREAM);
    (0..scene.bed.count).map(|_| r * (1.0 + s * rng.random_range(-1.0..=1.0))).collect()
}

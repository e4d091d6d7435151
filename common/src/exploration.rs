//! Exploration, the same in `geonav train` and in the distributed actors: uniform random
//! actions during the warm-up, then the policy's action plus Gaussian noise, clipped to the
//! action box. Also the standard normal sample TD3's target smoothing draws.

use rand::{Rng, RngExt};

/// A standard normal sample (Box-Muller). Written here rather than taken from `rand_distr`
/// so that the random streams, and with them every recorded seed's results, stay as they are.
pub fn gaussian<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A uniform random action in [-1, 1] per dimension (the warm-up).
pub fn random_action<R: Rng + ?Sized>(action: &mut [f32], rng: &mut R) {
    for a in action.iter_mut() {
        *a = rng.random_range(-1.0f32..=1.0);
    }
}

/// Adds Gaussian noise of standard deviation `std` to the policy's `action`, within [-1, 1].
pub fn add_noise<R: Rng + ?Sized>(action: &mut [f32], std: f64, rng: &mut R) {
    for a in action.iter_mut() {
        *a = (*a + (gaussian(rng) * std) as f32).clamp(-1.0, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_gaussian_has_mean_zero_and_unit_variance_and_noise_stays_in_the_box() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.02, "mean {mean} variance {var}");
        let mut a = [0.99f32, -0.99];
        for _ in 0..1000 {
            add_noise(&mut a, 0.5, &mut rng);
            assert!(a.iter().all(|v| (-1.0..=1.0).contains(v)), "{a:?}");
        }
        random_action(&mut a, &mut rng);
        assert!(a.iter().all(|v| (-1.0..=1.0).contains(v)) && a[0] != a[1], "{a:?}");
    }
}

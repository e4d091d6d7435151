//! The vehicle's sensors: a three-axis magnetometer with white noise and a bias drawn per
//! episode, a heading reference with a bias drawn per episode (it turns the vehicle's track and
//! its declination reading alike), and a dead-reckoning scale error drawn per episode.
//!
//! The noise of reading `k` of an episode is a function of the episode's seed and `k` alone
//! (a counter-based stream), so the env's state stays `Copy` and two methods flying the same
//! task read the same noise at their `k`-th reading.

use crate::task::derive_seed;

/// A standard normal number from a seed and a counter (SplitMix64 twice, then Box-Muller).
pub fn counter_gaussian(seed: u64, counter: u64) -> f64 {
    let unit = |bits: u64| ((bits >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u1 = unit(derive_seed(seed, counter));
    let u2 = unit(derive_seed(seed ^ 0x5DEE_CE66_D1CE_5EED, counter));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The field components north, east, down of a grid cell's D (deg), I (deg) and B_H (nT).
pub fn components(d_deg: f64, i_deg: f64, bh_nt: f64) -> [f64; 3] {
    let (s, c) = d_deg.to_radians().sin_cos();
    [bh_nt * c, bh_nt * s, bh_nt * i_deg.to_radians().tan()]
}

/// D (deg), I (deg) and B_H (nT) of north, east, down components.
pub fn parameters(b: [f64; 3]) -> [f64; 3] {
    let h = b[0].hypot(b[1]);
    [b[1].atan2(b[0]).to_degrees(), b[2].atan2(h).to_degrees(), h]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_and_parameters_are_inverse() {
        let p = [-1.2, -52.3, 31_000.0];
        let back = parameters(components(p[0], p[1], p[2]));
        for k in 0..3 {
            assert!((back[k] - p[k]).abs() < 1e-9 * p[k].abs().max(1.0), "{back:?}");
        }
    }

    #[test]
    fn the_counter_stream_is_standard_normal_and_repeatable() {
        let xs: Vec<f64> = (0..20_000).map(|k| counter_gaussian(42, k)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean} var {var}");
        assert_eq!(counter_gaussian(42, 7), counter_gaussian(42, 7));
        assert_ne!(counter_gaussian(42, 7), counter_gaussian(43, 7));
    }
}

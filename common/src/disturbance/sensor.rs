//! The vehicle's sensors: a three-axis magnetometer with white noise and a bias drawn per
//! episode, a heading reference with a bias drawn per episode (it turns the vehicle's track and
//! its declination reading alike), and a dead-reckoning scale error drawn per episode.
//!
//! The noise of reading `k` of an episode is a function of the episode's seed and `k` alone
//! (a counter-based stream), so the env's state stays `Copy` and two methods flying the same
//! task read the same noise at their `k`-th reading.

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

use crate::config::WorldEvaluation;
use crate::task::derive_seed;

/// A standard normal number from a seed and a counter (SplitMix64 twice, then Box-Muller).
pub fn counter_gaussian(seed: u64, counter: u64) -> f64 {
    let unit = |bits: u64| ((bits >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u1 = unit(derive_seed(seed, counter));
    let u2 = unit(derive_seed(seed ^ 0x5DEE_CE66_D1CE_5EED, counter));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The three standard normal numbers of reading `reading` of the episode seeded `seed`, drawn as
/// `world.evaluation` says: `fast` by `rand_distr`'s ziggurat on a generator seeded from both,
/// `reference` by [`counter_gaussian`] of counters `3 reading`, `3 reading + 1`, `3 reading + 2`.
pub fn reading_noise(evaluation: WorldEvaluation, seed: u64, reading: u64) -> [f64; 3] {
    match evaluation {
        WorldEvaluation::Fast => {
            let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, reading));
            std::array::from_fn(|_| rng.sample::<f64, _>(StandardNormal))
        }
        WorldEvaluation::Reference => std::array::from_fn(|k| counter_gaussian(seed, 3 * reading + k as u64)),
    }
}

/// The field components north, east, down of a grid cell's D (deg), I (deg) and B_H (nT).
pub fn components(d_deg: f64, i_deg: f64, bh_nt: f64) -> [f64; 3] {
    components_and_trig(d_deg, i_deg, bh_nt).0
}

/// [`components`], with the sine and cosine of D and the tangent of I it took.
pub fn components_and_trig(d_deg: f64, i_deg: f64, bh_nt: f64) -> ([f64; 3], (f64, f64), f64) {
    let (s, c) = d_deg.to_radians().sin_cos();
    let tan_i = i_deg.to_radians().tan();
    ([bh_nt * c, bh_nt * s, bh_nt * tan_i], (s, c), tan_i)
}

/// D (deg), I (deg) and B_H (nT) of components `b` near a field whose D and I (deg) are
/// `near`, the sine and cosine of whose D are `d_sin_cos` and the tangent of whose I is
/// `tan_i` (what [`components`] computed it from): [`parameters`], each angle as the
/// known one plus its small difference, whose arctangent a short series gives (a tenth of the
/// cost of `atan2`). Where the difference is not small (a tenth of a radian or more) it is
/// [`parameters`] itself.
pub fn parameters_near(b: [f64; 3], near: [f64; 2], (sd, cd): (f64, f64), tan_i: f64) -> [f64; 3] {
    let h = (b[0] * b[0] + b[1] * b[1]).sqrt();
    // The horizontal field turned into the known D's frame: along it, and across it to the east.
    let (along, across) = (b[0] * cd + b[1] * sd, b[1] * cd - b[0] * sd);
    // tan(I - I_near), from tan I = z / h and tan I_near.
    let (up, over) = (b[2] - h * tan_i, h + b[2] * tan_i);
    if along <= 0.0 || over <= 0.0 || across.abs() >= 0.1 * along || up.abs() >= 0.1 * over {
        return parameters(b);
    }
    [near[0] + small_atan(across / along).to_degrees(), near[1] + small_atan(up / over).to_degrees(), h]
}

/// `atan x` for `|x| < 0.1`, by its series: to `x^9` under 0.01 (what a calibrated sensor's
/// differences are), to `x^17` above; the first omitted term is under `1e-20 |x|` either way.
fn small_atan(x: f64) -> f64 {
    /// `x` times the series' first `TERMS` terms in `x^2`, by Horner's rule.
    fn series<const TERMS: usize>(x: f64) -> f64 {
        let x2 = x * x;
        let mut sum = 0.0;
        for k in (0..TERMS).rev() {
            sum = 1.0 / (2 * k + 1) as f64 - x2 * sum;
        }
        x * sum
    }
    if x.abs() < 0.01 { series::<5>(x) } else { series::<9>(x) }
}

/// D (deg), I (deg) and B_H (nT) of north, east, down components.
pub fn parameters(b: [f64; 3]) -> [f64; 3] {
    // (A square root, not `hypot`: fields of nT neither overflow nor underflow.)
    let h = (b[0] * b[0] + b[1] * b[1]).sqrt();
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
    fn parameters_near_a_known_field_are_parameters() {
        // Differences from a known field small (tens of nT) and large (a reversed field, where
        // the series is not used), with and against the known field's own sines.
        let near = [-1.2, -52.3, 31_000.0];
        let (b0, sc, tan_i) = components_and_trig(near[0], near[1], near[2]);
        for delta in [[0.0, 0.0, 0.0], [35.0, -20.0, 60.0], [-900.0, 700.0, -1500.0], [-2.0 * b0[0], 0.0, 0.0]] {
            let b: [f64; 3] = std::array::from_fn(|k| b0[k] + delta[k]);
            let (got, want) = (parameters_near(b, [near[0], near[1]], sc, tan_i), parameters(b));
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-11 * want[k].abs().max(1.0), "{delta:?}: {got:?} vs {want:?}");
            }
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

    #[test]
    fn both_noise_draws_are_standard_normal_and_repeatable() {
        for evaluation in [WorldEvaluation::Fast, WorldEvaluation::Reference] {
            let xs: Vec<f64> = (0..10_000).flat_map(|k| reading_noise(evaluation, 42, k)).collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
            let tail = xs.iter().filter(|x| x.abs() > 2.0).count() as f64 / xs.len() as f64;
            assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "{evaluation:?}: mean {mean} var {var}");
            assert!((tail - 0.0455).abs() < 0.01, "{evaluation:?}: {tail} beyond 2 sigma");
            assert_eq!(reading_noise(evaluation, 42, 7), reading_noise(evaluation, 42, 7));
            assert_ne!(reading_noise(evaluation, 42, 7), reading_noise(evaluation, 43, 7));
        }
        assert_eq!(reading_noise(WorldEvaluation::Reference, 42, 7)[1], counter_gaussian(42, 22), "the counters of before");
    }
}

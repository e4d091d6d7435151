//! Principal components of a set of vectors: their mean and the leading eigenvectors of their
//! scatter matrix, by cyclic Jacobi rotations.
//!
//! Written by hand: no dependency of the workspace decomposes a matrix, and the one use (Sq's
//! spatial modes over a map, [`crate::disturbance::sq_modes`]) is a symmetric matrix of a
//! couple of hundred rows, decomposed once per map, for which Jacobi's method is exact to
//! rounding, short, and fast enough (well under a second).

/// The mean of `rows` (each `dim` long) and their `rank` leading principal directions, as unit
/// vectors, the largest variance first, with the variance along each (the scatter's eigenvalue
/// over the number of rows).
pub struct PrincipalComponents {
    pub mean: Vec<f64>,
    pub directions: Vec<Vec<f64>>,
    pub variances: Vec<f64>,
}

impl PrincipalComponents {
    /// The principal components of the rows of `data` (`data.len()` a multiple of `dim`).
    pub fn of(data: &[f64], dim: usize, rank: usize) -> Self {
        assert!(dim > 0 && data.len().is_multiple_of(dim) && !data.is_empty(), "rows of {dim} numbers");
        let n = data.len() / dim;
        let mut mean = vec![0.0; dim];
        for row in data.chunks_exact(dim) {
            mean.iter_mut().zip(row).for_each(|(m, v)| *m += v);
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut scatter = vec![0.0; dim * dim];
        let mut centred = vec![0.0; dim];
        for row in data.chunks_exact(dim) {
            centred.iter_mut().zip(row.iter().zip(&mean)).for_each(|(c, (v, m))| *c = v - m);
            for i in 0..dim {
                let ci = centred[i];
                for j in i..dim {
                    scatter[i * dim + j] += ci * centred[j];
                }
            }
        }
        for i in 0..dim {
            for j in 0..i {
                scatter[i * dim + j] = scatter[j * dim + i];
            }
        }
        let (values, vectors) = symmetric_eigen(scatter, dim);
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        let rank = rank.min(dim);
        let directions = order[..rank].iter().map(|&k| (0..dim).map(|i| vectors[i * dim + k]).collect()).collect();
        let variances = order[..rank].iter().map(|&k| values[k].max(0.0) / n as f64).collect();
        Self { mean, directions, variances }
    }
}

/// The eigenvalues and eigenvectors (as the columns of a row-major `n` x `n` matrix) of the
/// symmetric row-major matrix `a`, by cyclic Jacobi sweeps until every off-diagonal element is
/// negligible against the diagonal.
fn symmetric_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; n * n];
    (0..n).for_each(|i| v[i * n + i] = 1.0);
    for _sweep in 0..100 {
        let off: f64 = (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i * n + j].powi(2)).sum();
        let diagonal: f64 = (0..n).map(|i| a[i * n + i].powi(2)).sum();
        if off <= 1e-30 * diagonal.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i * n + i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_leading_direction_of_points_along_a_line_is_the_line() {
        // Points along (3, 4) / 5 with a small spread across it, as many either side.
        let mut data = Vec::new();
        for k in -10..10 {
            let (along, across) = (k as f64, if k % 2 == 0 { 0.01 } else { -0.01 });
            data.extend([1.0 + 0.6 * along - 0.8 * across, 2.0 + 0.8 * along + 0.6 * across]);
        }
        let pc = PrincipalComponents::of(&data, 2, 2);
        let mean = [1.0 - 0.6 * 0.5, 2.0 - 0.8 * 0.5];
        assert!((pc.mean[0] - mean[0]).abs() < 1e-12 && (pc.mean[1] - mean[1]).abs() < 1e-12, "{:?}", pc.mean);
        let d = &pc.directions[0];
        assert!((d[0].abs() - 0.6).abs() < 1e-3 && (d[1].abs() - 0.8).abs() < 1e-3, "{d:?}");
        assert!(pc.variances[0] > 1000.0 * pc.variances[1], "{:?}", pc.variances);
    }

    #[test]
    fn the_eigenvectors_reconstruct_a_symmetric_matrix() {
        let n = 6;
        let a: Vec<f64> = (0..n * n).map(|k| ((k / n + 1) * (k % n + 1)) as f64 + if k / n == k % n { 3.0 } else { 0.0 }).collect();
        let (values, v) = symmetric_eigen(a.clone(), n);
        for i in 0..n {
            for j in 0..n {
                let r: f64 = (0..n).map(|k| v[i * n + k] * values[k] * v[j * n + k]).sum();
                assert!((r - a[i * n + j]).abs() < 1e-9, "({i}, {j}): {r} vs {}", a[i * n + j]);
            }
        }
    }
}

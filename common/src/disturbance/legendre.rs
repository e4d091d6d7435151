//! Schmidt semi-normalised associated Legendre functions of any degree, with their derivatives
//! in colatitude: what the crust (degree 133) and the daily variation (degree 60) are
//! synthesised with. The main field's fixed-size synthesis (`field::synthesis`) stays apart, so
//! that its numbers do not change.

/// `P_n^m(cos theta)` and `dP_n^m / d theta` for `n <= nmax`, `m <= min(n, mmax)`.
pub struct Legendre {
    nmax: usize,
    mmax: usize,
    p: Vec<f64>,
    dp: Vec<f64>,
}

impl Legendre {
    /// The functions at colatitude `theta` (radians), by the standard recursions (the diagonal,
    /// then up in degree at fixed order). Stable to degree 133 away from the poles.
    pub fn new(theta: f64, nmax: usize, mmax: usize) -> Self {
        let (sin_t, cos_t) = theta.sin_cos();
        let w = mmax + 1;
        let mut p = vec![0.0; (nmax + 1) * w];
        let mut dp = vec![0.0; (nmax + 1) * w];
        let at = |n: usize, m: usize| n * w + m;
        p[at(0, 0)] = 1.0;
        // The diagonal up to mmax: P_n^n = sqrt((2n-1)/(2n)) sin theta P_{n-1}^{n-1} (P_1^1 = sin theta).
        for n in 1..=mmax.min(nmax) {
            let k = if n == 1 { 1.0 } else { ((2 * n - 1) as f64 / (2 * n) as f64).sqrt() };
            p[at(n, n)] = k * sin_t * p[at(n - 1, n - 1)];
            dp[at(n, n)] = k * (cos_t * p[at(n - 1, n - 1)] + sin_t * dp[at(n - 1, n - 1)]);
        }
        for m in 0..=mmax.min(nmax) {
            for n in (m + 1)..=nmax {
                let (nf, mf) = (n as f64, m as f64);
                let denom = (nf * nf - mf * mf).sqrt();
                let k2 = ((nf - 1.0) * (nf - 1.0) - mf * mf).max(0.0).sqrt();
                let (p2, dp2) = if n >= m + 2 { (p[at(n - 2, m)], dp[at(n - 2, m)]) } else { (0.0, 0.0) };
                p[at(n, m)] = ((2.0 * nf - 1.0) * cos_t * p[at(n - 1, m)] - k2 * p2) / denom;
                dp[at(n, m)] = ((2.0 * nf - 1.0) * (cos_t * dp[at(n - 1, m)] - sin_t * p[at(n - 1, m)]) - k2 * dp2) / denom;
            }
        }
        Self { nmax, mmax, p, dp }
    }

    pub fn nmax(&self) -> usize {
        self.nmax
    }

    /// `P_n^m`.
    #[inline]
    pub fn p(&self, n: usize, m: usize) -> f64 {
        self.p[n * (self.mmax + 1) + m]
    }

    /// `dP_n^m / d theta`.
    #[inline]
    pub fn dp(&self, n: usize, m: usize) -> f64 {
        self.dp[n * (self.mmax + 1) + m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_degrees_match_their_closed_forms() {
        let theta: f64 = 0.7;
        let (s, c) = theta.sin_cos();
        let l = Legendre::new(theta, 3, 3);
        assert!((l.p(1, 0) - c).abs() < 1e-15);
        assert!((l.p(1, 1) - s).abs() < 1e-15);
        assert!((l.p(2, 0) - (1.5 * c * c - 0.5)).abs() < 1e-15);
        // Schmidt: P_2^1 = sqrt(3) cos sin, P_2^2 = sqrt(3)/2 sin^2.
        assert!((l.p(2, 1) - 3f64.sqrt() * c * s).abs() < 1e-14);
        assert!((l.p(2, 2) - 3f64.sqrt() / 2.0 * s * s).abs() < 1e-14);
        assert!((l.dp(2, 0) - (-3.0 * c * s)).abs() < 1e-14);
    }

    #[test]
    fn derivatives_match_finite_differences_at_high_degree() {
        let (t, h) = (1.1, 1e-6);
        let (a, b, l) = (Legendre::new(t - h, 133, 133), Legendre::new(t + h, 133, 133), Legendre::new(t, 133, 133));
        for (n, m) in [(133, 0), (133, 60), (100, 99), (133, 133), (17, 3)] {
            let fd = (b.p(n, m) - a.p(n, m)) / (2.0 * h);
            assert!((fd - l.dp(n, m)).abs() < 1e-5 * (1.0 + l.dp(n, m).abs()), "n={n} m={m}: {fd} vs {}", l.dp(n, m));
        }
    }
}

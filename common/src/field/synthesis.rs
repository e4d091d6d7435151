//! Spherical-harmonic synthesis of the main field (hand-written: the only IGRF-14 crate,
//! `tobari` 0.2.0, has a wrong Schmidt recursion for the sub-diagonal terms P_n^{n-1}, which puts
//! its F off by about 20%; `igrf` 0.2 is IGRF-13 only; see docs/world.md).
//!
//! The potential `V = a sum_n (a/r)^(n+1) sum_m (g cos m phi + h sin m phi) P_n^m(cos theta)`
//! with Schmidt semi-normalised associated Legendre functions, evaluated in geocentric spherical
//! coordinates and rotated into the local geodetic (WGS-84) north-east-down frame.
//!
//! Latitude and altitude fix `r`, `theta` and every `P_n^m`, so [`LatitudeRow`] computes those
//! once and then evaluates any longitude cheaply: a whole grid row costs one Legendre recursion.

use super::shc::{Gauss, MAX_DEGREE};

/// IGRF reference radius, km.
pub const REFERENCE_RADIUS_KM: f64 = 6371.2;
/// WGS-84 semi-major axis, km, and flattening.
const WGS84_A_KM: f64 = 6378.137;
const WGS84_F: f64 = 1.0 / 298.257_223_563;

const N: usize = MAX_DEGREE + 1;

/// A geodetic latitude and altitude as geocentric radius and colatitude.
#[derive(Clone, Copy, Debug)]
pub struct Geocentric {
    /// Distance from the Earth's centre, km.
    pub r: f64,
    /// cos and sin of the geocentric colatitude theta.
    pub cos_theta: f64,
    pub sin_theta: f64,
    /// Geodetic minus geocentric latitude, radians (rotates geocentric components to geodetic).
    pub delta: f64,
}

/// The geocentric position of geodetic (WGS-84) latitude `lat_deg` at `alt_km` above the ellipsoid.
pub fn geocentric(lat_deg: f64, alt_km: f64) -> Geocentric {
    let lat = lat_deg.to_radians();
    let (sin_lat, cos_lat) = lat.sin_cos();
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let nu = WGS84_A_KM / (1.0 - e2 * sin_lat * sin_lat).sqrt();
    let rho = (nu + alt_km) * cos_lat;
    let z = (nu * (1.0 - e2) + alt_km) * sin_lat;
    let r = rho.hypot(z);
    let lat_gc = z.atan2(rho);
    let (cos_theta, sin_theta) = lat_gc.sin_cos(); // theta = 90 deg - geocentric latitude
    Geocentric { r, cos_theta, sin_theta, delta: lat - lat_gc }
}

/// Geocentric spherical components (B_r, B_theta, B_phi) as geodetic north, east, down.
#[inline]
pub fn to_north_east_down(b_r: f64, b_theta: f64, b_phi: f64, cos_delta: f64, sin_delta: f64) -> (f64, f64, f64) {
    let north = -cos_delta * b_theta - sin_delta * b_r;
    let down = -(cos_delta * b_r - sin_delta * b_theta);
    (north, b_phi, down)
}

/// Everything that depends only on geodetic latitude and altitude.
pub struct LatitudeRow {
    /// `(a/r)^(n+2)` per degree.
    radial: [f64; N],
    p: [[f64; N]; N],
    dp: [[f64; N]; N],
    sin_theta: f64,
    /// Geodetic minus geocentric latitude, as cos and sin.
    cos_delta: f64,
    sin_delta: f64,
}

impl LatitudeRow {
    /// Precomputes the row at geodetic latitude `lat_deg` and altitude `alt_km`.
    pub fn new(lat_deg: f64, alt_km: f64) -> Self {
        let Geocentric { r, cos_theta, sin_theta, delta } = geocentric(lat_deg, alt_km);

        let mut p = [[0.0; N]; N];
        let mut dp = [[0.0; N]; N];
        p[0][0] = 1.0;
        for n in 1..N {
            // Diagonal: P_1^1 = sin theta; P_n^n = sqrt((2n-1)/(2n)) sin theta P_{n-1}^{n-1}.
            let k = if n == 1 { 1.0 } else { ((2 * n - 1) as f64 / (2 * n) as f64).sqrt() };
            p[n][n] = k * sin_theta * p[n - 1][n - 1];
            dp[n][n] = k * (cos_theta * p[n - 1][n - 1] + sin_theta * dp[n - 1][n - 1]);
            // Below the diagonal: P_n^m = ((2n-1) cos theta P_{n-1}^m - sqrt((n-1)^2 - m^2) P_{n-2}^m) / sqrt(n^2 - m^2).
            for m in 0..n {
                let nf = n as f64;
                let mf = m as f64;
                let denom = (nf * nf - mf * mf).sqrt();
                let k2 = ((nf - 1.0) * (nf - 1.0) - mf * mf).max(0.0).sqrt();
                let (p2, dp2) = if n >= 2 { (p[n - 2][m], dp[n - 2][m]) } else { (0.0, 0.0) };
                p[n][m] = ((2.0 * nf - 1.0) * cos_theta * p[n - 1][m] - k2 * p2) / denom;
                dp[n][m] = ((2.0 * nf - 1.0) * (cos_theta * dp[n - 1][m] - sin_theta * p[n - 1][m]) - k2 * dp2) / denom;
            }
        }
        let ratio = REFERENCE_RADIUS_KM / r;
        let mut radial = [0.0; N];
        let mut power = ratio * ratio;
        for slot in radial.iter_mut().skip(1) {
            power *= ratio;
            *slot = power;
        }
        radial[0] = ratio * ratio;
        Self { radial, p, dp, sin_theta, cos_delta: delta.cos(), sin_delta: delta.sin() }
    }

    /// North, east and down components (nT) at longitude `lon_deg` of this row.
    pub fn field(&self, coeffs: &Gauss, lon_deg: f64) -> (f64, f64, f64) {
        let (sin_phi, cos_phi) = lon_deg.to_radians().sin_cos();
        let (mut b_r, mut b_theta, mut b_phi) = (0.0, 0.0, 0.0);
        for n in 1..N {
            let (mut cos_m, mut sin_m) = (1.0, 0.0);
            let (mut sr, mut st, mut sp) = (0.0, 0.0, 0.0);
            for m in 0..=n {
                let (g, h) = (coeffs.g[n][m], coeffs.h[n][m]);
                let gh = g * cos_m + h * sin_m;
                sr += gh * self.p[n][m];
                st += gh * self.dp[n][m];
                sp += m as f64 * (g * sin_m - h * cos_m) * self.p[n][m];
                // cos/sin of (m+1) phi by the angle-addition recurrence.
                let next_cos = cos_m * cos_phi - sin_m * sin_phi;
                sin_m = sin_m * cos_phi + cos_m * sin_phi;
                cos_m = next_cos;
            }
            let rp = self.radial[n];
            b_r += (n as f64 + 1.0) * rp * sr;
            b_theta -= rp * st;
            b_phi += rp * sp;
        }
        // Poles are outside any map geonav accepts (|lat| <= 89), so sin theta > 0.
        b_phi /= self.sin_theta;
        // Geocentric (r, theta, phi) to geodetic north-east-down.
        to_north_east_down(b_r, b_theta, b_phi, self.cos_delta, self.sin_delta)
    }
}

//! The crust's long wavelengths: degrees 16-133 of WMMHR-2025 (NOAA/NCEI), static in time
//! (the model's secular variation is zero above degree 15), synthesised with geonav's own
//! spherical-harmonic code.
//!
//! Degree 133 has no wavelength shorter than about 300 km, so the crust is synthesised on nodes
//! `world.lithosphere.synthesis_cell_deg` apart and interpolated bilinearly onto the grid
//! ([`CrustGrid`]); docs/world.md states the interpolation error against direct synthesis.

use std::sync::OnceLock;

use rayon::prelude::*;

use super::legendre::Legendre;
use crate::field::synthesis::{REFERENCE_RADIUS_KM, geocentric, to_north_east_down};
use crate::region::Bounds;

/// The WMMHR-2025 coefficient file, compiled in (see common/data/README.md).
const WMMHR_COF: &str = include_str!("../../data/WMMHR.COF");
/// The highest degree of WMMHR-2025.
pub const WMMHR_MAX_DEGREE: usize = 133;

/// Spherical-harmonic coefficients of a static internal field, nT, degrees `1..=nmax`.
#[derive(Clone, Debug)]
pub struct InternalCoefficients {
    pub nmax: usize,
    /// `g[n * (nmax + 1) + m]`.
    g: Vec<f64>,
    h: Vec<f64>,
}

/// What is wrong with a WMM-format coefficient file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CofError {
    #[error("line {line}: expected `n m g h dg dh`, got {text:?}")]
    BadRow { line: usize, text: String },
    #[error("line {line}: degree {n} order {m} is out of range")]
    OutOfRange { line: usize, n: usize, m: usize },
    #[error("the file ends before degree {0} is complete")]
    Incomplete(usize),
}

impl InternalCoefficients {
    /// Parses a WMM-format file (a header line, then `n m g h dg dh` rows, ended by a line of
    /// 9s), keeping degrees up to `nmax`.
    pub fn parse_cof(text: &str, nmax: usize) -> Result<Self, CofError> {
        let w = nmax + 1;
        let (mut g, mut h) = (vec![0.0; w * w], vec![0.0; w * w]);
        let mut seen = vec![false; w * w];
        for (i, line) in text.lines().enumerate().skip(1) {
            let t = line.trim();
            if t.is_empty() || t.starts_with("9999") {
                break;
            }
            let bad = || CofError::BadRow { line: i + 1, text: t.to_string() };
            let f: Vec<&str> = t.split_whitespace().collect();
            if f.len() < 4 {
                return Err(bad());
            }
            let (n, m): (usize, usize) = (f[0].parse().map_err(|_| bad())?, f[1].parse().map_err(|_| bad())?);
            let (gv, hv): (f64, f64) = (f[2].parse().map_err(|_| bad())?, f[3].parse().map_err(|_| bad())?);
            if n == 0 || m > n || n > WMMHR_MAX_DEGREE {
                return Err(CofError::OutOfRange { line: i + 1, n, m });
            }
            if n <= nmax {
                g[n * w + m] = gv;
                h[n * w + m] = hv;
                seen[n * w + m] = true;
            }
        }
        if let Some(n) = (1..=nmax).find(|&n| (0..=n).any(|m| !seen[n * w + m])) {
            return Err(CofError::Incomplete(n));
        }
        Ok(Self { nmax, g, h })
    }

    /// WMMHR-2025's degrees `min_degree..=max_degree` (the others zero).
    pub fn wmmhr_band(min_degree: usize, max_degree: usize) -> Self {
        static FULL: OnceLock<InternalCoefficients> = OnceLock::new();
        let full = FULL.get_or_init(|| {
            Self::parse_cof(WMMHR_COF, WMMHR_MAX_DEGREE).expect("the WMMHR-2025 coefficient file compiled into geonav is well formed")
        });
        let mut band = Self { nmax: max_degree, g: vec![0.0; (max_degree + 1).pow(2)], h: vec![0.0; (max_degree + 1).pow(2)] };
        for n in min_degree..=max_degree {
            for m in 0..=n {
                band.g[n * (max_degree + 1) + m] = full.g[n * (WMMHR_MAX_DEGREE + 1) + m];
                band.h[n * (max_degree + 1) + m] = full.h[n * (WMMHR_MAX_DEGREE + 1) + m];
            }
        }
        band
    }

    /// North, east and down components, nT, along one row of latitude: one Legendre recursion
    /// for the row, then a sum per longitude.
    pub fn row(&self, lat_deg: f64, alt_km: f64, lons_deg: &[f64]) -> Vec<[f64; 3]> {
        let gc = geocentric(lat_deg.clamp(-89.999, 89.999), alt_km);
        let theta = gc.sin_theta.atan2(gc.cos_theta);
        let leg = Legendre::new(theta, self.nmax, self.nmax);
        let ratio = REFERENCE_RADIUS_KM / gc.r;
        let radial: Vec<f64> = (0..=self.nmax).map(|n| ratio.powi(n as i32 + 2)).collect();
        let (cos_d, sin_d) = (gc.delta.cos(), gc.delta.sin());
        let w = self.nmax + 1;
        let mut cos_m = vec![0.0; w];
        let mut sin_m = vec![0.0; w];
        lons_deg
            .iter()
            .map(|&lon| {
                let (s1, c1) = lon.to_radians().sin_cos();
                (cos_m[0], sin_m[0]) = (1.0, 0.0);
                for m in 1..w {
                    cos_m[m] = cos_m[m - 1] * c1 - sin_m[m - 1] * s1;
                    sin_m[m] = sin_m[m - 1] * c1 + cos_m[m - 1] * s1;
                }
                let (mut b_r, mut b_t, mut b_p) = (0.0, 0.0, 0.0);
                for (n, &rp) in radial.iter().enumerate().skip(1) {
                    let (mut sr, mut st, mut sp) = (0.0, 0.0, 0.0);
                    for m in 0..=n {
                        let (g, h) = (self.g[n * w + m], self.h[n * w + m]);
                        let gh = g * cos_m[m] + h * sin_m[m];
                        sr += gh * leg.p(n, m);
                        st += gh * leg.dp(n, m);
                        sp += m as f64 * (g * sin_m[m] - h * cos_m[m]) * leg.p(n, m);
                    }
                    b_r += (n as f64 + 1.0) * rp * sr;
                    b_t -= rp * st;
                    b_p += rp * sp;
                }
                let (x, y, z) = to_north_east_down(b_r, b_t, b_p / gc.sin_theta, cos_d, sin_d);
                [x, y, z]
            })
            .collect()
    }

    /// The components at one point, nT.
    pub fn at(&self, lon_deg: f64, lat_deg: f64, alt_km: f64) -> [f64; 3] {
        self.row(lat_deg, alt_km, &[lon_deg])[0]
    }
}

/// A field synthesised on coarse nodes over some bounds and interpolated bilinearly.
pub struct CrustGrid {
    lon0: f64,
    lat0: f64,
    cell_deg: f64,
    nx: usize,
    ny: usize,
    values: Vec<[f32; 3]>,
}

impl CrustGrid {
    /// `coeffs` on nodes `cell_deg` apart covering `bounds` (one node beyond each edge), rows in
    /// parallel.
    pub fn synthesise(coeffs: &InternalCoefficients, bounds: Bounds, cell_deg: f64, alt_km: f64) -> Self {
        // Nodes on one global lattice, so that grids of different bounds agree where they overlap.
        let lon0 = ((bounds.lon[0] - cell_deg) / cell_deg).floor() * cell_deg;
        let lat0 = (((bounds.lat[0] - cell_deg) / cell_deg).floor() * cell_deg).max(-89.9);
        let nx = ((bounds.lon[1] + cell_deg - lon0) / cell_deg).ceil() as usize + 1;
        let ny = (((bounds.lat[1] + cell_deg).min(89.9) - lat0) / cell_deg).ceil() as usize + 1;
        let lons: Vec<f64> = (0..nx).map(|i| lon0 + i as f64 * cell_deg).collect();
        let rows: Vec<Vec<[f64; 3]>> = (0..ny).into_par_iter().map(|j| coeffs.row(lat0 + j as f64 * cell_deg, alt_km, &lons)).collect();
        let values = rows.into_iter().flatten().map(|v| v.map(|c| c as f32)).collect();
        Self { lon0, lat0, cell_deg, nx, ny, values }
    }

    /// The interpolated components at a point, nT (clamped onto the nodes outside them).
    pub fn at(&self, lon_deg: f64, lat_deg: f64) -> [f64; 3] {
        let fx = ((lon_deg - self.lon0) / self.cell_deg).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((lat_deg - self.lat0) / self.cell_deg).clamp(0.0, (self.ny - 1) as f64);
        let (ix, iy) = ((fx as usize).min(self.nx - 2), (fy as usize).min(self.ny - 2));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let v = |i: usize, j: usize| self.values[j * self.nx + i];
        let (a, b, c, d) = (v(ix, iy), v(ix + 1, iy), v(ix, iy + 1), v(ix + 1, iy + 1));
        std::array::from_fn(|k| {
            let south = a[k] as f64 * (1.0 - tx) + b[k] as f64 * tx;
            let north = c[k] as f64 * (1.0 - tx) + d[k] as f64 * tx;
            south * (1.0 - ty) + north * ty
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compiled_file_parses_and_bad_rows_are_named() {
        let c = InternalCoefficients::wmmhr_band(16, 133);
        assert_eq!(c.nmax, 133);
        let err = InternalCoefficients::parse_cof("hdr\n 1 0 x 0 0 0\n", 1).unwrap_err();
        assert!(matches!(err, CofError::BadRow { line: 2, .. }), "{err}");
        assert_eq!(InternalCoefficients::parse_cof("hdr\n 1 0 1 0 0 0\n", 1).unwrap_err(), CofError::Incomplete(1));
    }

    #[test]
    fn degree_one_of_wmmhr_is_the_dipole_of_the_main_field() {
        // WMMHR's degrees 1..=1 alone: a dipole of g10 = -29351.8 nT, so Z at the equator is ~0
        // and X is about -g10 (north, positive).
        let c = InternalCoefficients::wmmhr_band(1, 1);
        let [x, _, z] = c.at(0.0, 0.0, 0.0);
        assert!((x - 29_351.8).abs() < 1500.0 && z.abs() < 3000.0, "x {x} z {z}");
    }

    #[test]
    fn the_interpolated_crust_stays_near_direct_synthesis() {
        let c = InternalCoefficients::wmmhr_band(16, 133);
        let b = Bounds::new([100.0, 102.0], [-20.0, -18.0]);
        let grid = CrustGrid::synthesise(&c, b, 0.05, 0.0);
        let mut worst: f64 = 0.0;
        for (lon, lat) in [(100.013, -19.987), (101.234, -18.5555), (101.99, -18.01)] {
            let (a, d) = (grid.at(lon, lat), c.at(lon, lat, 0.0));
            worst = worst.max((0..3).map(|k| (a[k] - d[k]).abs()).fold(0.0, f64::max));
        }
        assert!(worst < 0.5, "interpolation error {worst} nT");
    }
}

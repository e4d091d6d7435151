//! The solar-quiet daily variation (Sq): DIFI-8, the Swarm Dedicated Ionospheric Field
//! Inversion (Chulliat et al. 2016; version 8, 2024), evaluated as its reference code in the
//! PyPI package `pyDIFI` 8.1.5 does (`forward_Sq_d_Re.py` and the files it calls), ported here:
//! no other Rust implementation exists.
//!
//! The model is a spherical-harmonic expansion in dipole coordinates (degree 60, order 12) of a
//! primary field from currents at 110 km and its part induced in the Earth, each coefficient a
//! Fourier series in season (wavenumbers -2..2) and magnetic universal time (0..4), scaled by
//! `1 + N F10.7`. Below the current layer the primary part is external and the induced part
//! internal.
//!
//! DIFI-8 is fitted to 2014-2024. geonav evaluates it at any date with the F10.7 of the config
//! (`world.sq.f107`): the seasonal and daily phases are the model's, the solar activity is the
//! config's. The check against pyDIFI itself is in `python/tests/test_world_reference.py`.

use std::sync::OnceLock;

use chrono::{Datelike, NaiveDate};

use super::legendre::Legendre;
use crate::field::synthesis::{REFERENCE_RADIUS_KM, geocentric, to_north_east_down};

const DIFI8_DBL: &str = include_str!("../../data/DIFI8.DBL");

/// A DIFI-format Sq model.
pub struct SqModel {
    nmax: usize,
    mmax: usize,
    p_vec: Vec<i32>,
    s_vec: Vec<i32>,
    /// The dipole's north pole: the sine and cosine of its colatitude (the header's `theta_NGP`,
    /// which the dipole frame and every reading's magnetic universal time need as such), and its
    /// longitude, degrees.
    ngp_sin_cos: (f64, f64),
    phi_ngp: f64,
    /// Altitude of the current layer, km.
    h_km: f64,
    /// The Wolf ratio `N` of the F10.7 dependence.
    wolf_n: f64,
    /// Per coefficient (n, m, g then h), the primary and the induced model's Fourier rows.
    primary: Vec<Vec<f64>>,
    induced: Vec<Vec<f64>>,
}

/// What is wrong with a DIFI coefficient file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DifiError {
    #[error("no header line")]
    NoHeader,
    #[error("header {0:?}: expected nmax mmax pmin pmax smin smax theta_NGP phi_NGP h N")]
    BadHeader(String),
    #[error(
        "header {0:?}: at most {MAX_HARMONICS} daily (pmin..pmax) and {MAX_HARMONICS} seasonal (smin..smax) harmonics, each of order {MAX_HARMONICS} at most"
    )]
    TooManyHarmonics(String),
    #[error("coefficient row {row}: expected {expected} numbers after n and m")]
    BadRow { row: usize, expected: usize },
}

impl SqModel {
    /// DIFI-8, compiled in (see common/data/README.md).
    pub fn difi8() -> &'static SqModel {
        static MODEL: OnceLock<SqModel> = OnceLock::new();
        MODEL.get_or_init(|| SqModel::parse(DIFI8_DBL).expect("the DIFI-8 coefficient file compiled into geonav is well formed"))
    }

    /// Parses a DIFI `.DBL` file: `#` comments, a header line, then the primary and the
    /// induced model's rows `n m c_1 .. c_{2 N_sp}`.
    pub fn parse(text: &str) -> Result<Self, DifiError> {
        let mut lines = text.lines().filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty());
        let header = lines.next().ok_or(DifiError::NoHeader)?;
        let f: Vec<f64> =
            header.split_whitespace().map(str::parse).collect::<Result<_, _>>().map_err(|_| DifiError::BadHeader(header.into()))?;
        if f.len() < 10 || f[..6].iter().any(|v| v.fract() != 0.0 || *v < -100.0) || f[0] < 1.0 || f[1] > f[0] {
            return Err(DifiError::BadHeader(header.into()));
        }
        let (nmax, mmax) = (f[0] as usize, f[1] as usize);
        let p_vec: Vec<i32> = (f[2] as i32..=f[3] as i32).collect();
        let s_vec: Vec<i32> = (f[4] as i32..=f[5] as i32).collect();
        let order = |v: &[i32]| v.iter().map(|k| k.unsigned_abs() as usize).max().unwrap_or(0);
        if p_vec.len() > MAX_HARMONICS || s_vec.len() > MAX_HARMONICS || order(&p_vec) > MAX_HARMONICS || order(&s_vec) > MAX_HARMONICS {
            return Err(DifiError::TooManyHarmonics(header.into()));
        }
        let n_nm = mmax * (mmax + 2) + (nmax - mmax) * (2 * mmax + 1);
        let width = 2 * p_vec.len() * s_vec.len();
        let mut rows = Vec::with_capacity(2 * n_nm);
        for (row, line) in lines.take(2 * n_nm).enumerate() {
            let v: Vec<f64> = line
                .split_whitespace()
                .skip(2)
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|_| DifiError::BadRow { row: row + 1, expected: width })?;
            if v.len() < width {
                return Err(DifiError::BadRow { row: row + 1, expected: width });
            }
            rows.push(v[..width].to_vec());
        }
        if rows.len() != 2 * n_nm {
            return Err(DifiError::BadRow { row: rows.len() + 1, expected: width });
        }
        let induced = rows.split_off(n_nm);
        let ngp_sin_cos = (f[6] * (std::f64::consts::PI / 180.0)).sin_cos();
        Ok(Self { nmax, mmax, p_vec, s_vec, ngp_sin_cos, phi_ngp: f[7], h_km: f[8], wolf_n: f[9], primary: rows, induced })
    }

    /// The Sq field (primary plus induced), geodetic north-east-down, nT, at geodetic `lat_deg`,
    /// `lon_deg`, `alt_km` (below the current layer), at `mjd2000` (days since 2000-01-01 00:00
    /// UT) and solar flux `f107`.
    pub fn field(&self, lon_deg: f64, lat_deg: f64, alt_km: f64, mjd2000: f64, f107: f64) -> [f64; 3] {
        let spatial = self.spatial_terms(lon_deg, lat_deg, alt_km);
        self.combine(&self.time_terms(mjd2000), &spatial, f107)
    }

    /// The field from the time terms of [`Self::time_terms`] and spatial terms of
    /// [`Self::spatial_terms`] (or their interpolation): `(1 + N F10.7) sum_j T_j G_j`.
    pub fn combine(&self, time: &[f64], spatial: &[[f64; 3]], f107: f64) -> [f64; 3] {
        let mut b = [0.0; 3];
        for (t, g) in time.iter().zip(spatial) {
            (0..3).for_each(|c| b[c] += t * g[c]);
        }
        let w = self.wolf_factor(f107);
        b.map(|v| v * w)
    }

    /// The solar-activity factor `1 + N F10.7` all terms are scaled by.
    pub fn wolf_factor(&self, f107: f64) -> f64 {
        1.0 + self.wolf_n * f107
    }

    /// The number of time terms (and of spatial terms).
    pub fn terms(&self) -> usize {
        2 * self.p_vec.len() * self.s_vec.len()
    }

    /// The model's spatial part at a point: for each time term `j` (in [`Self::time_terms`]'s
    /// order), the geodetic north-east-down field, nT, of that term's coefficients alone, before
    /// the F10.7 factor. The field is linear in them: `B = (1 + N F10.7) sum_j T_j(t) G_j(x)`.
    pub fn spatial_terms(&self, lon_deg: f64, lat_deg: f64, alt_km: f64) -> Vec<[f64; 3]> {
        let rad = std::f64::consts::PI / 180.0;
        let gc = geocentric(lat_deg.clamp(-89.999, 89.999), alt_km);
        let theta = gc.sin_theta.atan2(gc.cos_theta) / rad;
        let rho = gc.r / REFERENCE_RADIUS_KM;
        debug_assert!(rho < (REFERENCE_RADIUS_KM + self.h_km) / REFERENCE_RADIUS_KM, "below the Sq currents only");
        let (theta_d, phi_d, rot) = self.to_dipole(theta, lon_deg);
        let leg = Legendre::new(theta_d * rad, self.nmax, self.mmax);
        let sin_td = (theta_d * rad).sin();
        // Per term, (r, theta, phi) in dipole coordinates.
        let mut g = vec![[0.0f64; 3]; self.terms()];
        let mut k = 0;
        for n in 1..=self.nmax {
            let nf = n as f64;
            let ext = rho.powi(n as i32 - 1);
            let int = rho.powi(-(n as i32 + 2));
            for m in 0..=n.min(self.mmax) {
                let (p, dp) = (leg.p(n, m), leg.dp(n, m));
                let (s, c) = (m as f64 * phi_d * rad).sin_cos();
                // The cos (g) term, then for m > 0 the sin (h) term.
                let terms: &[(f64, f64)] = if m == 0 { &[(1.0, 0.0)] } else { &[(c, -(m as f64) * s), (s, m as f64 * c)] };
                for &(trig, dtrig) in terms {
                    // The primary (external) and the induced (internal) part of a unit coefficient.
                    let primary = [-nf * ext * p * trig, -ext * dp * trig, -ext * p / sin_td * dtrig];
                    let induced = [(nf + 1.0) * int * p * trig, -int * dp * trig, -int * p / sin_td * dtrig];
                    for (j, gj) in g.iter_mut().enumerate() {
                        let (e, i) = (self.primary[k][j], self.induced[k][j]);
                        (0..3).for_each(|c| gj[c] += e * primary[c] + i * induced[c]);
                    }
                    k += 1;
                }
            }
        }
        let (cos_d, sin_d) = (gc.delta.cos(), gc.delta.sin());
        g.iter()
            .map(|&[br, bt, bp]| {
                // (theta, phi) from dipole back to geographic: the transpose of the rotation.
                let bt_g = rot[0][0] * bt + rot[1][0] * bp;
                let bp_g = rot[0][1] * bt + rot[1][1] * bp;
                let (x, y, z) = to_north_east_down(br, bt_g, bp_g, cos_d, sin_d);
                [x, y, z]
            })
            .collect()
    }

    /// Geographic colatitude and longitude (degrees) as dipole colatitude and longitude, and the
    /// 2 x 2 rotation of (theta, phi) components from geographic to dipole.
    fn to_dipole(&self, theta: f64, phi: f64) -> (f64, f64, [[f64; 2]; 2]) {
        let rad = std::f64::consts::PI / 180.0;
        let (stb, ctb) = self.ngp_sin_cos;
        let (spb, cpb) = (self.phi_ngp * rad).sin_cos();
        let a = [[ctb * cpb, ctb * spb, -stb], [-spb, cpb, 0.0], [stb * cpb, stb * spb, ctb]];
        let (st, ct) = (theta * rad).sin_cos();
        let (sp, cp) = (phi * rad).sin_cos();
        let v = [st * cp, st * sp, ct];
        let o: [f64; 3] = std::array::from_fn(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2]);
        let theta_d = 90.0 - o[2].atan2(o[0].hypot(o[1])) / rad;
        let phi_d = o[1].atan2(o[0]).rem_euclid(2.0 * std::f64::consts::PI) / rad;
        // R_3 = R_2 A R_1: geographic (r, theta, phi) -> Cartesian -> dipole Cartesian -> dipole (r, theta, phi).
        let r1 = [[st * cp, ct * cp, -sp], [st * sp, ct * sp, cp], [ct, -st, 0.0]];
        let (st2, ct2) = (theta_d * rad).sin_cos();
        let (sp2, cp2) = (phi_d * rad).sin_cos();
        let r2 = [[st2 * cp2, st2 * sp2, ct2], [ct2 * cp2, ct2 * sp2, -st2], [-sp2, cp2, 0.0]];
        let mul = |x: &[[f64; 3]; 3], y: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| x[i][k] * y[k][j]).sum()))
        };
        let r3 = mul(&r2, &mul(&a, &r1));
        (theta_d, phi_d, [[r3[1][1], r3[1][2]], [r3[2][1], r3[2][2]]])
    }

    /// The Fourier terms in season and magnetic universal time, in the coefficient rows' order
    /// (season outer, daily inner; cos then sin).
    pub fn time_terms(&self, mjd2000: f64) -> Vec<f64> {
        self.time_terms_given(mjd2000, season(mjd2000), sun_declination(mjd2000))
    }

    /// [`Self::time_terms`] with the season (the fraction of the year elapsed) and the sun's
    /// declination (radians) given, as a caller that keeps them per day does.
    pub fn time_terms_given(&self, mjd2000: f64, t_season: f64, declination: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.terms()];
        let phase = SqPhase { season: (2.0 * std::f64::consts::PI * t_season).sin_cos(), declination: declination.sin_cos() };
        self.time_terms_into(mjd2000, phase, 1.0, &mut out);
        out
    }

    /// [`Self::time_terms_given`] from the season's and the declination's sines and cosines,
    /// written into `out` (of [`Self::terms`] numbers), without allocating: what an env does at
    /// every reading.
    /// Every term is multiplied by `scale` (the F10.7 factor, for a caller that folds it in).
    pub fn time_terms_into(&self, mjd2000: f64, phase: SqPhase, scale: f64, out: &mut [f64]) {
        // cos and sin of beta = s a + p b from those of a and b by angle addition: one sine and
        // cosine a reading (the season's; the daily phase's come as such) instead of one per term.
        let season = powers(phase.season, &self.s_vec);
        let daily = powers(daily_phase(mjd2000, phase.declination, self.ngp_sin_cos, self.phi_ngp), &self.p_vec);
        // A row of terms (one season harmonic, every daily one) is `cs along + ss across`, with
        // the daily harmonics laid out as the row is, cos then sin: `along = (cp, sp)` and
        // `across = (-sp, cp)` (a loop the compiler vectorises).
        let n = 2 * self.p_vec.len();
        let (mut along, mut across) = ([0.0; 2 * MAX_HARMONICS], [0.0; 2 * MAX_HARMONICS]);
        for (k, &p) in self.p_vec.iter().enumerate() {
            let (cp, sp) = signed(daily[p.unsigned_abs() as usize], p);
            (along[2 * k], along[2 * k + 1], across[2 * k], across[2 * k + 1]) = (cp, sp, -sp, cp);
        }
        for (&s, row) in self.s_vec.iter().zip(out.chunks_exact_mut(n)) {
            let (cs, ss) = signed(season[s.unsigned_abs() as usize], s);
            for ((o, &a), &b) in row.iter_mut().zip(&along[..n]).zip(&across[..n]) {
                *o = (cs * a + ss * b) * scale;
            }
        }
    }
}

/// The most daily or seasonal harmonics a model may have (DIFI-8 has 5 of each).
const MAX_HARMONICS: usize = 16;

/// What the time terms need of the calendar at one time, as `(sin, cos)`: the season's angle
/// (`2 pi` times the fraction of the year elapsed) and the sun's declination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SqPhase {
    pub season: (f64, f64),
    pub declination: (f64, f64),
}

/// `(cos n x, sin n x)` for `n` from 0 to the largest `|k|` of `ks` (at most [`MAX_HARMONICS`],
/// as parsing ensures), by repeated rotation of `(cos x, sin x)`, given as `(sin x, cos x)`.
#[inline]
fn powers((s, c): (f64, f64), ks: &[i32]) -> [(f64, f64); MAX_HARMONICS + 1] {
    let top = ks.iter().map(|k| k.unsigned_abs() as usize).max().unwrap_or(0);
    let mut out = [(0.0, 0.0); MAX_HARMONICS + 1];
    out[0] = (1.0, 0.0);
    for n in 1..=top {
        let (a, b) = out[n - 1];
        out[n] = (a * c - b * s, b * c + a * s);
    }
    out
}

/// `(cos k x, sin k x)` from `(cos |k| x, sin |k| x)`: for a negative `k` the conjugate, which is
/// to the bit what rotating by `(cos x, -sin x)` `|k|` times gives.
#[inline]
fn signed((c, s): (f64, f64), k: i32) -> (f64, f64) {
    if k < 0 { (c, -s) } else { (c, s) }
}

/// 2000-01-01 00:00 UT.
fn epoch() -> NaiveDate {
    NaiveDate::from_ymd_opt(2000, 1, 1).expect("a valid date")
}

/// The fraction of the year elapsed at `mjd2000`.
pub(super) fn season(mjd2000: f64) -> f64 {
    let [start, days] = year_of(mjd2000.floor());
    (mjd2000 - start) / days
}

/// The year holding day `day` (days since 2000-01-01): its first day, and its length in days.
pub fn year_of(day: f64) -> [f64; 2] {
    let year = (epoch() + chrono::Duration::days(day as i64)).year();
    let first = NaiveDate::from_ymd_opt(year, 1, 1).expect("a valid date");
    let next = NaiveDate::from_ymd_opt(year + 1, 1, 1).expect("a valid date");
    [(first - epoch()).num_days() as f64, (next - first).num_days() as f64]
}

/// The sun's direction seen from the dipole's pole, `(opposite, adjacent)`: the sun's magnetic
/// longitude from the midnight meridian is `atan2(opposite, adjacent)`. `decl`: the sun's
/// declination as `(sin, cos)`; the sun's colatitude is its complement.
fn sun_from_pole(mjd2000: f64, (sin_decl, cos_decl): (f64, f64), ngp_sin_cos: (f64, f64), phi_ngp: f64) -> (f64, f64) {
    let ut = (mjd2000 - mjd2000.floor()) * 24.0;
    let phi_s = 15.0 * (12.0 - ut);
    let dphi = (phi_s - phi_ngp).to_radians();
    let ((s0, c0), (ss, cs), (sd, cd)) = (ngp_sin_cos, (cos_decl, sin_decl), dphi.sin_cos());
    (ss * sd, c0 * ss * cd - s0 * cs)
}

/// Magnetic universal time, hours: the sun's magnetic longitude as an hour of the day, for the
/// sun's declination `decl` (radians) and a dipole whose north pole is at longitude `phi_ngp`
/// and at the colatitude whose sine and cosine are `ngp_sin_cos`.
#[cfg(test)]
fn magnetic_universal_time(mjd2000: f64, decl: f64, ngp_sin_cos: (f64, f64), phi_ngp: f64) -> f64 {
    let (opposite, adjacent) = sun_from_pole(mjd2000, decl.sin_cos(), ngp_sin_cos, phi_ngp);
    12.0 - opposite.atan2(adjacent).to_degrees() / 15.0
}

/// The daily phase `2 pi MUT / 24` as `(sin, cos)`, without the angle: it is `pi` less the sun's
/// magnetic longitude `atan2(opposite, adjacent)`, so its cosine and sine are `-adjacent / r`
/// and `opposite / r`.
fn daily_phase(mjd2000: f64, decl: (f64, f64), ngp_sin_cos: (f64, f64), phi_ngp: f64) -> (f64, f64) {
    let (opposite, adjacent) = sun_from_pole(mjd2000, decl, ngp_sin_cos, phi_ngp);
    let r = (opposite * opposite + adjacent * adjacent).sqrt();
    // With the sun on the axis the longitude is atan2(0, 0) = 0, as the angle would have it.
    if r > 0.0 { (opposite / r, -adjacent / r) } else { (0.0, -1.0) }
}

/// The sun's declination, radians (the low-precision series DIFI uses, after Celestial
/// Computing with MATLAB).
pub fn sun_declination(mjd2000: f64) -> f64 {
    let atr = std::f64::consts::PI / 648_000.0;
    let r2r = |x: f64| 2.0 * std::f64::consts::PI * x.rem_euclid(1.0);
    let djd = mjd2000 - 0.5;
    let t = djd / 36525.0 + 1.0;
    let gs = r2r(0.993126 + 0.0027377785 * djd);
    let lm = r2r(0.606434 + 0.03660110129 * djd);
    let ls = r2r(0.779072 + 0.00273790931 * djd);
    let g2 = r2r(0.140023 + 0.00445036173 * djd);
    let g4 = r2r(0.053856 + 0.00145561327 * djd);
    let g5 = r2r(0.056531 + 0.00023080893 * djd);
    let rm = r2r(0.347343 - 0.00014709391 * djd);
    let mut plon = 6910.0 * gs.sin() + 72.0 * (2.0 * gs).sin() - 17.0 * t * gs.sin();
    plon = plon - 7.0 * (gs - g5).cos() + 6.0 * (lm - ls).sin() + 5.0 * (4.0 * gs - 8.0 * g4 + 3.0 * g5).sin();
    plon = plon - 5.0 * (2.0 * (gs - g2)).cos() - 4.0 * ((gs - g2).sin() - (4.0 * gs - 8.0 * g4 + 3.0 * g5).cos());
    plon += 3.0 * ((2.0 * (gs - g2)).sin() - g5.sin() - (2.0 * (gs - g5)).sin());
    plon = ls + atr * (plon - 17.0 * rm.sin());
    let obliq = atr * (84428.0 - 47.0 * t + 9.0 * rm.cos());
    (obliq.sin() * plon.sin()).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compiled_model_parses_with_its_header() {
        let m = SqModel::difi8();
        assert_eq!((m.nmax, m.mmax, m.p_vec.len(), m.s_vec.len()), (60, 12, 5, 5));
        assert_eq!(m.primary.len(), 1368);
        assert_eq!(SqModel::parse("# only a comment\n").err(), Some(DifiError::NoHeader));
        assert!(matches!(SqModel::parse("1 1 0 0 0 0 9 287 110 0.01\n001 +00 1\n"), Err(DifiError::BadRow { row: 1, .. })));
        // 17 daily harmonics (0..16): more than a reading's fixed-size tables hold.
        assert!(matches!(SqModel::parse("1 1 0 16 0 0 9 287 110 0.01\n"), Err(DifiError::TooManyHarmonics(_))));
    }

    #[test]
    fn the_time_terms_by_angle_addition_are_the_direct_cosines_and_sines() {
        let m = SqModel::difi8();
        let (mjd2000, season, declination) = (9205.3, 0.2, 0.05);
        let mut out = vec![f64::NAN; m.terms()];
        let phase = SqPhase { season: (2.0 * std::f64::consts::PI * season).sin_cos(), declination: f64::sin_cos(declination) };
        m.time_terms_into(mjd2000, phase, 1.0, &mut out);
        let t_mut = magnetic_universal_time(mjd2000, declination, m.ngp_sin_cos, m.phi_ngp);
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut k = 0;
        for &sk in &m.s_vec {
            for &pk in &m.p_vec {
                let beta = sk as f64 * two_pi * season + pk as f64 * two_pi / 24.0 * t_mut;
                assert!((out[k] - beta.cos()).abs() < 1e-12 && (out[k + 1] - beta.sin()).abs() < 1e-12, "s {sk} p {pk}");
                k += 2;
            }
        }
    }

    #[test]
    fn the_daily_range_at_mid_latitudes_is_tens_of_nt_and_grows_with_f107() {
        // A day in March at 30 S, 115 E: DIFI's Sq range is tens of nT (Yamazaki & Maute 2017).
        let m = SqModel::difi8();
        let day = 9205.0; // 2025-03-15
        let range = |f107: f64| {
            let xs: Vec<f64> = (0..48).map(|h| m.field(115.0, -30.0, 0.0, day + h as f64 / 48.0, f107)[0]).collect();
            xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min)
        };
        let (quiet, active) = (range(70.0), range(150.0));
        assert!((5.0..80.0).contains(&quiet), "X range {quiet} nT at F10.7 = 70");
        assert!(active > quiet, "{active} <= {quiet}");
    }
}

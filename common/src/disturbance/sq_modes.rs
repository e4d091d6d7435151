//! DIFI-8 over one map as a few time modes, each mode's series tabulated: what a disturbed env
//! reads by default (`world.evaluation = "fast"`, `world.sq.modes` above 0), several times
//! cheaper a reading than the full lattice ([`super::sq_lattice`]).
//!
//! The lattice's nodes over the map hold DIFI-8's spatial terms: for each component, 50
//! numbers (one per time term `T_j`), and the field is their sum against the time terms. Over
//! one map these rows of 50 (one per node and component) lie close to a few directions in the
//! space of time terms, so they are written as their mean plus `modes` principal directions
//! `w_k` ([`crate::principal_components`]) with `modes` coefficients per node and component.
//! Each direction then needs one time series, `s_k(t) = sum_j w_kj T_j(t)`, shared by every
//! node and component. The series are smooth (their shortest period is DIFI-8's 6 hours) and
//! are tabulated hourly, with their rates of change, for cubic Hermite interpolation, day by
//! day as readings first need each day. A reading is then a look-up of two knots (some 500
//! bytes), the bilinear blend of its four nodes' coefficients, and per component a sum of
//! `modes + 1` products.
//!
//! The price is fidelity: the directions left out. Its size, measured over the map against the
//! full lattice at random places and times, is asserted by the tests below and given in
//! docs/disturbed-world.md. Outside the map's nodes, or past the calendar's span, a reading
//! falls back to the lattice or computes the series outright.

use std::sync::{Arc, OnceLock};

use super::sq_lattice::{CELL_DEG, SqCalendar, SqLattice};
use crate::geo::within_circle_deg;
use crate::principal_components::PrincipalComponents;

/// Knots a day (hourly), and the spacing, days.
const KNOTS_A_DAY: usize = 24;
const KNOT_DAYS: f64 = 1.0 / KNOTS_A_DAY as f64;
/// The half-width of the central difference that gives a knot's rate of change, days (some 9 s;
/// the difference's error is some 1e-6 of the rate, its rounding some 1e-10 nT).
const RATE_STEP_DAYS: f64 = 1e-4;
/// Lanes a row is padded to.
const LANES: usize = 8;
/// The most modes a map may keep (with the mean, one row of [`MAX_ROW`] numbers).
pub const MAX_MODES: usize = 63;
const MAX_ROW: usize = MAX_MODES + 1;

/// DIFI-8 over one map, as modes.
pub struct SqModes {
    lattice: Arc<SqLattice>,
    calendar: SqCalendar,
    f107: f64,
    /// The south-west node's place, degrees (its longitude east of 180 W), and the nodes along
    /// each side.
    west_deg: f64,
    south_deg: f64,
    nodes_lon: usize,
    nodes_lat: usize,
    /// The modes kept, and the numbers in a row: the mean's (1), then the modes', padded to
    /// [`LANES`].
    modes: usize,
    row: usize,
    /// Per node (latitude outer), per component, its row of coefficients: 1, then its
    /// coordinates along each direction, then zeros.
    coefficients: Box<[f32]>,
    /// The mean and each direction in the space of time terms (`row` of them, each the
    /// lattice's padded length, zeros past the modes).
    directions: Box<[f64]>,
    /// The first day of the calendar's span (days since 2000-01-01), and per day from it its
    /// table, filled when a reading first needs it.
    first_day: f64,
    days: Box<[OnceLock<Box<[f32]>>]>,
}

/// The modes' series at one time (a row: the mean's, then each direction's).
pub struct SqModesNow {
    series: [f32; MAX_ROW],
}

impl SqModes {
    /// The modes of `lattice` over `lon` x `lat` (degrees, the map; nodes on or just outside
    /// it are kept), `modes` of them (1 to [`MAX_MODES`]), tabulated at solar flux `f107` over
    /// the days of `calendar_span`.
    pub fn over(lattice: Arc<SqLattice>, lon: [f64; 2], lat: [f64; 2], modes: usize, f107: f64, calendar_span: [f64; 2]) -> Self {
        assert!((1..=MAX_MODES).contains(&modes), "1 to {MAX_MODES} modes");
        let i0 = ((lon[0] + 180.0) / CELL_DEG).floor().max(0.0) as usize;
        let i1 = ((lon[1] + 180.0) / CELL_DEG).ceil() as usize;
        let j0 = ((lat[0] + 90.0) / CELL_DEG).floor().max(0.0) as usize;
        let j1 = (((lat[1] + 90.0) / CELL_DEG).ceil() as usize).min((180.0 / CELL_DEG) as usize);
        let (nodes_lon, nodes_lat) = (i1.max(i0 + 1) - i0 + 1, j1.max(j0 + 1) - j0 + 1);
        let padded = lattice.padded();
        // One row of time terms per node and component, as the lattice lays them out.
        let mut data = Vec::with_capacity(nodes_lon * nodes_lat * 3 * padded);
        for j in j0..j0 + nodes_lat {
            for i in i0..i0 + nodes_lon {
                data.extend(lattice.node(i, j).iter().map(|&v| v as f64));
            }
        }
        let pc = PrincipalComponents::of(&data, padded, modes);
        let row = (pc.directions.len() + 1).div_ceil(LANES) * LANES;
        let mut directions = vec![0.0; row * padded];
        directions[..padded].copy_from_slice(&pc.mean);
        for (r, d) in pc.directions.iter().enumerate() {
            directions[(r + 1) * padded..][..padded].copy_from_slice(d);
        }
        let mut coefficients = vec![0.0f32; nodes_lon * nodes_lat * 3 * row];
        for (terms, out) in data.chunks_exact(padded).zip(coefficients.chunks_exact_mut(row)) {
            out[0] = 1.0;
            for (r, d) in pc.directions.iter().enumerate() {
                out[r + 1] = terms.iter().zip(&pc.mean).zip(d).map(|((v, m), d)| (v - m) * d).sum::<f64>() as f32;
            }
        }
        let first_day = calendar_span[0].floor();
        let days = (calendar_span[1].floor() - first_day).max(0.0) as usize + 1;
        Self {
            lattice,
            calendar: SqCalendar::covering(calendar_span[0], calendar_span[1]),
            f107,
            west_deg: i0 as f64 * CELL_DEG,
            south_deg: j0 as f64 * CELL_DEG - 90.0,
            nodes_lon,
            nodes_lat,
            modes: pc.directions.len(),
            row,
            coefficients: coefficients.into(),
            directions: directions.into(),
            first_day,
            days: (0..days).map(|_| OnceLock::new()).collect(),
        }
    }

    /// Whether a point is within the map's nodes (where [`Self::field_at`] reads the modes).
    pub fn contains(&self, lon_deg: f64, lat_deg: f64) -> bool {
        self.grid_place(lon_deg, lat_deg).is_some()
    }

    /// A point's place on the nodes (fractional node indices east and north of the south-west
    /// node), or `None` outside them.
    fn grid_place(&self, lon_deg: f64, lat_deg: f64) -> Option<(f64, f64)> {
        let east = within_circle_deg(lon_deg + 180.0 - self.west_deg);
        let (u, v) = (east / CELL_DEG, (lat_deg - self.south_deg) / CELL_DEG);
        let inside = (0.0..(self.nodes_lon - 1) as f64).contains(&u) && (0.0..(self.nodes_lat - 1) as f64).contains(&v);
        inside.then_some((u, v))
    }

    /// The number of modes kept.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// The modes' series at `mjd2000` (days since 2000-01-01 00:00 UT): interpolated from the
    /// day's table, or computed outright past the calendar's span.
    pub fn now(&self, mjd2000: f64) -> SqModesNow {
        let mut series = [0.0; MAX_ROW];
        match self.knots(mjd2000) {
            Some((knots, s)) => interpolate(hermite(s), knots, &mut series[..self.row]),
            None => {
                let mut outright = [0.0; MAX_ROW];
                self.series_into(mjd2000, &mut outright[..self.row]);
                series.iter_mut().zip(outright).for_each(|(s, v)| *s = v as f32);
            }
        }
        SqModesNow { series }
    }

    /// Asks the CPU to fetch what a reading at `mjd2000` at a point will read (the two knots
    /// and the four nodes' coefficients, some 50 cache lines), so that their loads overlap the
    /// work before the reading: the tables run to megabytes, and a step moves hours along them
    /// and tens of kilometres over the nodes. Changes nothing else.
    pub fn prefetch(&self, mjd2000: f64, lon_deg: f64, lat_deg: f64) {
        if let Some((knots, _)) = self.knots(mjd2000) {
            prefetch_lines(knots);
        }
        if let Some((u, v)) = self.grid_place(lon_deg, lat_deg) {
            let (i, j, n) = (u as usize, v as usize, 3 * self.row);
            for b in [j, j + 1] {
                prefetch_lines(&self.coefficients[(b * self.nodes_lon + i) * n..][..2 * n]);
            }
        }
    }

    /// The two knots around `mjd2000` (their values and rates, as [`Self::day_table`] lays
    /// them out) and the fraction of the hour elapsed, from the day's table (filled now if it
    /// is not yet), or `None` past the calendar's span.
    fn knots(&self, mjd2000: f64) -> Option<(&[f32], f64)> {
        let day = mjd2000.floor();
        let k = day - self.first_day;
        if !(k >= 0.0 && (k as usize) < self.days.len()) {
            return None;
        }
        let table = self.days[k as usize].get_or_init(|| self.day_table(day));
        let hours = (mjd2000 - day) * KNOTS_A_DAY as f64;
        let knot = (hours as usize).min(KNOTS_A_DAY - 1);
        Some((&table[knot * 2 * self.row..][..4 * self.row], hours - knot as f64))
    }

    /// The Sq field at a point at the time of `now`, geodetic north-east-down, nT, or `None`
    /// outside the map's nodes.
    pub fn field_at(&self, now: &SqModesNow, lon_deg: f64, lat_deg: f64) -> Option<[f64; 3]> {
        let (u, v) = self.grid_place(lon_deg, lat_deg)?;
        let (i, j) = (u as usize, v as usize);
        let (fu, fv) = (u - i as f64, v - j as f64);
        let w = [(1.0 - fu) * (1.0 - fv), fu * (1.0 - fv), (1.0 - fu) * fv, fu * fv].map(|w| w as f32);
        let n = 3 * self.row;
        let node = |a: usize, b: usize| &self.coefficients[(b * self.nodes_lon + a) * n..][..n];
        let corners = [node(i, j), node(i + 1, j), node(i, j + 1), node(i + 1, j + 1)];
        Some(blend_and_sum(w, corners, &now.series[..self.row]))
    }

    /// One day's table: at each hour `0..=24`, the series (a row), then their rates of change
    /// times the knots' spacing.
    fn day_table(&self, day: f64) -> Box<[f32]> {
        let row = self.row;
        let mut table = vec![0.0f32; (KNOTS_A_DAY + 1) * 2 * row];
        let (mut at, mut before, mut after) = ([0.0; MAX_ROW], [0.0; MAX_ROW], [0.0; MAX_ROW]);
        for (h, knot) in table.chunks_exact_mut(2 * row).enumerate() {
            let t = day + h as f64 * KNOT_DAYS;
            self.series_into(t, &mut at[..row]);
            self.series_into(t - RATE_STEP_DAYS, &mut before[..row]);
            self.series_into(t + RATE_STEP_DAYS, &mut after[..row]);
            for k in 0..row {
                knot[k] = at[k] as f32;
                knot[row + k] = ((after[k] - before[k]) / (2.0 * RATE_STEP_DAYS) * KNOT_DAYS) as f32;
            }
        }
        table.into()
    }

    /// The series at `mjd2000` outright: the lattice's time terms against the mean and each
    /// direction, into `out` (a row).
    fn series_into(&self, mjd2000: f64, out: &mut [f64]) {
        let padded = self.lattice.padded();
        let now = self.lattice.now(&self.calendar, mjd2000, self.f107);
        let terms = now.terms(padded);
        for (r, o) in out.iter_mut().enumerate() {
            *o = terms.iter().zip(&self.directions[r * padded..][..padded]).map(|(t, v)| t * v).sum();
        }
    }
}

/// Asks the CPU to fetch every cache line of `data` into its nearest cache (a hint: it reads
/// nothing and changes nothing).
fn prefetch_lines(data: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    for line in data.chunks(16) {
        // SAFETY: a prefetch is a hint; it reads nothing and faults on no address.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line.as_ptr().cast()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = data;
}

/// The cubic Hermite basis at `s` in [0, 1): the weights of the knot's value, its scaled rate,
/// the next knot's value and its scaled rate.
fn hermite(s: f64) -> [f32; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, 3.0 * s2 - 2.0 * s3, s3 - s2].map(|w| w as f32)
}

/// `out[k] = w0 v0[k] + w1 m0[k] + w2 v1[k] + w3 m1[k]`, from two knots laid out as
/// [`SqModes::day_table`] writes them (`knots`: values, rates, values, rates).
#[multiversion::multiversion(targets = "simd")]
fn interpolate(w: [f32; 4], knots: &[f32], out: &mut [f32]) {
    let n = out.len();
    let (v0, m0, v1, m1) = (&knots[..n], &knots[n..2 * n], &knots[2 * n..3 * n], &knots[3 * n..4 * n]);
    for k in 0..n {
        out[k] = w[0] * v0[k] + w[1] * m0[k] + w[2] * v1[k] + w[3] * m1[k];
    }
}

/// The four corners' coefficients (a row per component) blended with `w`, each component's
/// row summed against `series`, in [`LANES`] partial sums added in a fixed tree.
#[multiversion::multiversion(targets = "simd")]
fn blend_and_sum(w: [f32; 4], corners: [&[f32]; 4], series: &[f32]) -> [f64; 3] {
    // (Written as two loops on fixed-size chunks, the blend and then the sums, and without
    // closures, so that every target's compiler keeps whole vectors: fused in one loop, or in
    // a closure, which is compiled for the baseline target, it kept two floats a register.)
    let row = series.len();
    let n = 3 * row;
    let mut blended = [[0.0f32; LANES]; 3 * MAX_ROW / LANES];
    let (c0, _) = corners[0][..n].as_chunks::<LANES>();
    let (c1, _) = corners[1][..n].as_chunks::<LANES>();
    let (c2, _) = corners[2][..n].as_chunks::<LANES>();
    let (c3, _) = corners[3][..n].as_chunks::<LANES>();
    for ((((b, a), x), y), z) in blended.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
        for l in 0..LANES {
            b[l] = w[0] * a[l] + w[1] * x[l] + w[2] * y[l] + w[3] * z[l];
        }
    }
    let (s, _) = series.as_chunks::<LANES>();
    let per_component = s.len();
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut lanes = [0.0f32; LANES];
        for (b, t) in blended[c * per_component..(c + 1) * per_component].iter().zip(s) {
            for l in 0..LANES {
                lanes[l] += b[l] * t[l];
            }
        }
        let [a, b, c, d, e, f, g, h] = lanes;
        *o = f64::from(((a + e) + (c + g)) + ((b + f) + (d + h)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The largest and the RMS difference between the modes and the full lattice, over `n`
    /// random places of the map (lon 90-135, lat -35 to -10) and times of 2025, F10.7 = 150.
    fn against_the_lattice(modes: usize, n: usize) -> (f64, f64, f64) {
        let lattice = SqLattice::shared_difi8(0.0);
        let span = [9131.0, 9131.0 + 400.0];
        let m = SqModes::over(lattice.clone(), [90.0, 135.0], [-35.0, -10.0], modes, 150.0, span);
        let calendar = SqCalendar::covering(span[0], span[1]);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        let (mut worst, mut sum_sq, mut size) = (0.0f64, 0.0, 0.0f64);
        for _ in 0..n {
            let (x, y, t) = (rng.random_range(90.0..135.0), rng.random_range(-35.0..-10.0), rng.random_range(9131.0..9496.0));
            let a = m.field_at(&m.now(t), x, y).expect("inside the map");
            let b = lattice.field_at(&lattice.now(&calendar, t, 150.0), x, y);
            for c in 0..3 {
                worst = worst.max((a[c] - b[c]).abs());
                sum_sq += (a[c] - b[c]).powi(2);
                size = size.max(b[c].abs());
            }
        }
        (worst, (sum_sq / (3 * n) as f64).sqrt(), size)
    }

    #[test]
    fn the_default_modes_read_within_4_nt_of_the_lattice_over_the_map_and_31_within_0_5() {
        let (worst, rms, size) = against_the_lattice(crate::config::world::DEFAULT_SQ_MODES, 400);
        eprintln!("the default modes against the lattice over the map: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        assert!(size > 10.0, "the field itself is tens of nT ({size})");
        assert!(worst < 4.0 && rms < 0.5, "at most {worst} nT off, RMS {rms}");
        let (worst, rms, _) = against_the_lattice(31, 400);
        assert!(worst < 0.5 && rms < 0.1, "31 modes: at most {worst} nT off, RMS {rms}");
    }

    #[test]
    #[ignore = "prints the modes' error by their number; run by hand (docs/disturbed-world.md)"]
    fn the_modes_error_by_their_number() {
        for modes in [7, 15, 23, 31, 39, 47, 63] {
            let (worst, rms, size) = against_the_lattice(modes, 2000);
            eprintln!("{modes} modes: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        }
    }

    #[test]
    fn the_table_interpolates_the_series_computed_outright() {
        let lattice = SqLattice::shared_difi8(0.0);
        let m = SqModes::over(lattice, [110.0, 115.0], [-25.0, -20.0], 7, 100.0, [9131.0, 9140.0]);
        let mut worst: f64 = 0.0;
        for k in 0..500 {
            let t = 9131.0 + k as f64 * 0.0173;
            let mut outright = vec![0.0; m.row];
            m.series_into(t, &mut outright);
            let tabled = m.now(t);
            for (a, b) in tabled.series.iter().zip(&outright) {
                worst = worst.max((*a as f64 - b).abs());
            }
        }
        assert!(worst < 0.05, "the table is {worst} nT off the series");
    }

    #[test]
    fn past_the_map_or_the_span_a_reading_is_not_the_modes_or_is_computed_outright() {
        let lattice = SqLattice::shared_difi8(0.0);
        let m = SqModes::over(lattice, [110.0, 115.0], [-25.0, -20.0], 7, 100.0, [9131.0, 9140.0]);
        assert_eq!(m.modes(), 7);
        let now = m.now(9200.25);
        assert!(m.field_at(&now, 112.0, -22.0).is_some());
        assert!(m.field_at(&now, 120.0, -22.0).is_none());
        assert!(m.field_at(&now, 112.0, -40.0).is_none());
        let mut outright = vec![0.0; m.row];
        m.series_into(9200.25, &mut outright);
        let outright: Vec<f32> = outright.iter().map(|&v| v as f32).collect();
        assert_eq!(&now.series[..m.row], &outright[..]);
    }
}

//! DIFI-8 as an env reads it, at every step: the model's time terms once per reading time
//! ([`SqNow`], shared by every place read then), its spatial part ([`SqModel::spatial_terms`])
//! interpolated bilinearly from nodes `CELL_DEG` apart.
//!
//! Direct evaluation costs some 300 us a reading (1368 coefficients, each a 50-term Fourier
//! series), three hundred times an ideal env step. The field is linear in its time terms,
//! `B = (1 + N F10.7) sum_j T_j(t) G_j(x)`, and the spatial terms `G_j` are static and smooth
//! (degree 60: no wavelength under some 660 km), so they are computed once per node, tile by
//! tile (those over a map at once, [`SqLattice::prepare`]), and shared by every env of the
//! world. The time terms need the sun's declination, a 16-term series; the world's
//! [`SqCalendar`] keeps it per day and interpolates. The error of the whole against direct
//! evaluation is measured by a test below. A place that does not move (a reference station)
//! keeps its blended terms ([`SqLattice::place`]), so that reading it at a new time is only the
//! sum against the time terms.

use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;

use super::sq::{SqModel, SqPhase, sun_declination, year_of};
use crate::geo::{add_angles, within_circle_deg};

/// Node spacing, degrees.
pub(super) const CELL_DEG: f64 = 0.5;
/// Nodes along a tile's side, less one: a tile spans `TILE * CELL_DEG` degrees.
const TILE: usize = 10;
const TILE_DEG: f64 = TILE as f64 * CELL_DEG;
const TILES_LON: usize = (360.0 / TILE_DEG) as usize;
const TILES_LAT: usize = (180.0 / TILE_DEG) as usize;
/// Time terms a lattice's model may have, at most (DIFI-8 has 50).
const MAX_TERMS: usize = 64;
/// The sum against the time terms runs in this many lanes (a multiple of every SIMD width the
/// blend is compiled for), each node's terms padded with zeros to a multiple of it.
const LANES: usize = 8;

/// DIFI-8's spatial terms on a global lattice at one altitude, filled tile by tile.
pub struct SqLattice {
    model: &'static SqModel,
    altitude_km: f64,
    /// Per tile (latitude outer), its `(TILE + 1)^2` nodes' terms, row by row from the
    /// south-west, each node's as its x terms, then its y terms, then its z terms, each
    /// [`Self::padded`] long. Single precision (7 digits, well under the interpolation's error)
    /// halves the memory each reading draws from.
    tiles: Vec<OnceLock<Box<[f32]>>>,
    /// The model's time terms rounded up to a multiple of [`LANES`].
    padded: usize,
}

/// What DIFI-8's time terms need of the calendar, per day over a span: the year's first day and
/// length, and the sun's declination (radians) at midnight, interpolated linearly between
/// midnights (DIFI's own series is good to about 0.01 degree; the interpolation adds under
/// 0.001). Each day also keeps the sines and cosines of its midnight's season angle and
/// declination: a reading turns them by the day's elapsed part, an angle under 0.02 radians
/// whose sine and cosine a short series gives to the last bit or so, instead of calling the
/// sine twice. Outside the span the day's values are computed at each reading.
pub struct SqCalendar {
    first_day: f64,
    /// Per day from `first_day`; one more day than the span, for the last day's interpolation.
    days: Vec<CalendarDay>,
}

/// One day of a [`SqCalendar`], at its midnight (00 UT).
#[derive(Clone, Copy, Debug)]
struct CalendarDay {
    /// The year's length in days.
    year_len: f64,
    declination: f64,
    /// The midnight's [`SqPhase`].
    phase: SqPhase,
}

impl CalendarDay {
    fn of(day: f64) -> Self {
        let [year_start, year_len] = year_of(day);
        let declination = sun_declination(day);
        let season = (day - year_start) / year_len;
        let phase = SqPhase { season: (std::f64::consts::TAU * season).sin_cos(), declination: declination.sin_cos() };
        Self { year_len, declination, phase }
    }
}

/// `(sin x, cos x)` of a small angle (|x| under 0.02) by its series: the first omitted terms are
/// under 1e-19.
fn small_sin_cos(x: f64) -> (f64, f64) {
    let x2 = x * x;
    let sin = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
    let cos = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    (sin, cos)
}

impl SqCalendar {
    /// The calendar of days `first_day..=last_day` (days since 2000-01-01).
    pub fn covering(first_day: f64, last_day: f64) -> Self {
        let (first_day, n) = (first_day.floor(), (last_day.floor() - first_day.floor()).max(0.0) as usize + 2);
        Self { first_day, days: (0..n).map(|k| CalendarDay::of(first_day + k as f64)).collect() }
    }

    /// The season (the fraction of the year elapsed) and the sun's declination at `mjd2000`.
    #[cfg(test)]
    fn at(&self, mjd2000: f64) -> (f64, f64) {
        let day = mjd2000.floor();
        let (today, tomorrow) = self.day_and_next(day);
        let [year_start, _] = year_of(day);
        ((mjd2000 - year_start) / today.year_len, today.declination + (mjd2000 - day) * (tomorrow - today.declination))
    }

    /// The day holding `day` and the next midnight's declination, from the table or computed.
    fn day_and_next(&self, day: f64) -> (CalendarDay, f64) {
        let k = day - self.first_day;
        if k >= 0.0 && (k as usize) + 1 < self.days.len() {
            (self.days[k as usize], self.days[k as usize + 1].declination)
        } else {
            (CalendarDay::of(day), sun_declination(day + 1.0))
        }
    }

    /// The time terms' [`SqPhase`] at `mjd2000`: the midnight's, turned by the day's part.
    fn phase(&self, mjd2000: f64) -> SqPhase {
        let day = mjd2000.floor();
        let (today, tomorrow) = self.day_and_next(day);
        let elapsed = mjd2000 - day;
        let season_turn = std::f64::consts::TAU * elapsed / today.year_len;
        let declination_turn = elapsed * (tomorrow - today.declination);
        SqPhase {
            season: add_angles(today.phase.season, small_sin_cos(season_turn)),
            declination: add_angles(today.phase.declination, small_sin_cos(declination_turn)),
        }
    }
}

/// DIFI-8's time terms at one time, with its F10.7 factor folded in, zeros past the model's.
pub struct SqNow {
    terms: [f64; MAX_TERMS],
}

impl SqNow {
    /// The terms, as many as a node's terms of one component ([`SqLattice::padded`]).
    pub(super) fn terms(&self, padded: usize) -> &[f64] {
        &self.terms[..padded]
    }
}

impl SqLattice {
    /// An empty lattice of DIFI-8 at `altitude_km`.
    pub fn difi8(altitude_km: f64) -> Self {
        let model = SqModel::difi8();
        let padded = model.terms().div_ceil(LANES) * LANES;
        assert!(padded <= MAX_TERMS, "the compiled-in DIFI-8 has at most MAX_TERMS time terms, padded");
        Self { model, altitude_km, tiles: (0..TILES_LON * TILES_LAT).map(|_| OnceLock::new()).collect(), padded }
    }

    /// The process's one lattice of DIFI-8 at `altitude_km`, shared by every world of the
    /// process (a run's training levels read the same Sq).
    pub fn shared_difi8(altitude_km: f64) -> Arc<Self> {
        static SHARED: Mutex<Vec<Arc<SqLattice>>> = Mutex::new(Vec::new());
        let mut shared = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(l) = shared.iter().find(|l| l.altitude_km == altitude_km) {
            return l.clone();
        }
        let l = Arc::new(Self::difi8(altitude_km));
        shared.push(l.clone());
        l
    }

    /// Fills every tile over `lon` x `lat` (degrees) now, on the thread pool, so that no reading
    /// there waits for one.
    pub fn prepare(&self, lon: [f64; 2], lat: [f64; 2]) {
        let ((_, x), (_, y)) = (Self::locate(lon[0], lat[0]), Self::locate(lon[1], lat[1]));
        let tiles: Vec<(usize, usize)> =
            (x.1.min(y.1)..=x.1.max(y.1)).flat_map(|ty| (x.0.min(y.0)..=x.0.max(y.0)).map(move |tx| (tx, ty))).collect();
        tiles.par_iter().for_each(|&(tx, ty)| {
            self.tile(tx, ty);
        });
    }

    /// The time terms at `mjd2000` for solar flux `f107`, through a `calendar`.
    pub fn now(&self, calendar: &SqCalendar, mjd2000: f64, f107: f64) -> SqNow {
        let w = self.model.wolf_factor(f107);
        let len = self.model.terms();
        let mut terms = [0.0; MAX_TERMS];
        self.model.time_terms_into(mjd2000, calendar.phase(mjd2000), w, &mut terms[..len]);
        SqNow { terms }
    }

    /// The Sq field at a point at the time of `now`, geodetic north-east-down, nT (see
    /// [`SqModel::field`]).
    pub fn field_at(&self, now: &SqNow, lon_deg: f64, lat_deg: f64) -> [f64; 3] {
        let mut blended = [0.0; 3 * MAX_TERMS];
        let blended = &mut blended[..3 * self.padded];
        self.blend_into(lon_deg, lat_deg, blended);
        sum_against(blended, &now.terms[..self.padded])
    }

    /// The spatial terms at a point that does not move (a reference station), blended from
    /// its nodes once: [`Self::field_of`] of them at any time is [`Self::field_at`] there, to
    /// the bit, without the blend.
    pub fn place(&self, lon_deg: f64, lat_deg: f64) -> SqPlace {
        let mut blended = vec![0.0; 3 * self.padded];
        self.blend_into(lon_deg, lat_deg, &mut blended);
        SqPlace { blended: blended.into() }
    }

    /// The Sq field at a [`SqPlace`] at the time of `now`.
    pub fn field_of(&self, now: &SqNow, place: &SqPlace) -> [f64; 3] {
        sum_against(&place.blended, &now.terms[..self.padded])
    }

    /// How many terms a node keeps per component: the model's time terms, padded.
    pub(super) fn padded(&self) -> usize {
        self.padded
    }

    /// The terms of node `(i, j)`: `i` nodes east of 180 W (modulo the circle), `j` nodes north
    /// of 90 S (at most `180 / CELL_DEG`), each component's [`Self::padded`] terms in turn.
    pub(super) fn node(&self, i: usize, j: usize) -> &[f32] {
        let i = i % (TILES_LON * TILE);
        let (tx, ty) = (i / TILE, (j / TILE).min(TILES_LAT - 1));
        let (a, b) = (i - tx * TILE, j - ty * TILE);
        let n3 = 3 * self.padded;
        &self.tile(tx, ty)[((b * (TILE + 1)) + a) * n3..][..n3]
    }

    /// The four nodes' terms around a point, blended bilinearly, into `out` (each component's
    /// [`Self::padded`] terms in turn).
    fn blend_into(&self, lon_deg: f64, lat_deg: f64, out: &mut [f64]) {
        let ((lon, lat), (tx, ty)) = Self::locate(lon_deg, lat_deg);
        let tile = self.tile(tx, ty);
        let (u, v) = ((lon - tx as f64 * TILE_DEG) / CELL_DEG, (lat - ty as f64 * TILE_DEG) / CELL_DEG);
        let (i, j) = ((u as usize).min(TILE - 1), (v as usize).min(TILE - 1));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let n3 = 3 * self.padded;
        let node = |a: usize, b: usize| &tile[((b * (TILE + 1)) + a) * n3..][..n3];
        let w = [(1.0 - fu) * (1.0 - fv), fu * (1.0 - fv), (1.0 - fu) * fv, fu * fv];
        blend(w, [node(i, j), node(i + 1, j), node(i, j + 1), node(i + 1, j + 1)], out);
    }

    /// The Sq field at a point and time as an env reads it: [`Self::now`] through a calendar
    /// of that day, then [`Self::field_at`].
    pub fn field(&self, lon_deg: f64, lat_deg: f64, mjd2000: f64, f107: f64) -> [f64; 3] {
        self.field_at(&self.now(&SqCalendar::covering(mjd2000, mjd2000), mjd2000, f107), lon_deg, lat_deg)
    }

    /// A point as degrees east of 180 W and north of 90 S, and the tile holding it.
    fn locate(lon_deg: f64, lat_deg: f64) -> ((f64, f64), (usize, usize)) {
        let lon = within_circle_deg(lon_deg + 180.0);
        let lat = (lat_deg + 90.0).clamp(0.0, 180.0 - 1e-9);
        ((lon, lat), (((lon / TILE_DEG) as usize).min(TILES_LON - 1), ((lat / TILE_DEG) as usize).min(TILES_LAT - 1)))
    }

    fn tile(&self, tx: usize, ty: usize) -> &[f32] {
        self.tiles[ty * TILES_LON + tx].get_or_init(|| {
            let (lon0, lat0) = (tx as f64 * TILE_DEG - 180.0, ty as f64 * TILE_DEG - 90.0);
            let n3 = 3 * self.padded;
            let mut terms = vec![0.0f32; (TILE + 1) * (TILE + 1) * n3];
            for (k, node) in terms.chunks_exact_mut(n3).enumerate() {
                let (a, b) = (k % (TILE + 1), k / (TILE + 1));
                let (lon, lat) = (lon0 + a as f64 * CELL_DEG, lat0 + b as f64 * CELL_DEG);
                for (j, g) in self.model.spatial_terms(lon, lat, self.altitude_km).iter().enumerate() {
                    (0..3).for_each(|m| node[m * self.padded + j] = g[m] as f32);
                }
            }
            terms.into_boxed_slice()
        })
    }
}

/// A point's spatial terms, blended from its nodes once ([`SqLattice::place`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SqPlace {
    blended: Arc<[f64]>,
}

/// `sum_c w[c] corners[c][k]` for every term `k`, in double precision, into `out`.
/// Compiled for several instruction sets, the best one the CPU has picked at run time (the
/// `multiversion` crate; the workspace itself targets the baseline x86-64). Every target makes
/// the same products and additions in the same order (nothing is fused), so every target gives
/// the same bits.
/// (Written without closures: a closure is compiled for the baseline target, not the function's.)
#[multiversion::multiversion(targets = "simd")]
fn blend(w: [f64; 4], corners: [&[f32]; 4], out: &mut [f64]) {
    let n = out.len();
    let (c0, c1, c2, c3) = (&corners[0][..n], &corners[1][..n], &corners[2][..n], &corners[3][..n]);
    for k in 0..n {
        out[k] = w[0] * c0[k] as f64 + w[1] * c1[k] as f64 + w[2] * c2[k] as f64 + w[3] * c3[k] as f64;
    }
}

/// `sum_j t[j] blended[m][j]` for each component `m` (`blended` holds each component's terms in
/// turn, as long as `t`, zeros past the model's). Each component's sum runs in [`LANES`] partial
/// sums, added in a fixed tree at the end, the same on every target (as [`blend`]).
#[multiversion::multiversion(targets = "simd")]
fn sum_against(blended: &[f64], t: &[f64]) -> [f64; 3] {
    let n = t.len();
    let mut out = [0.0; 3];
    for (m, o) in out.iter_mut().enumerate() {
        let b = &blended[m * n..][..n];
        let mut lanes = [0.0f64; LANES];
        for (tk, bk) in t.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
            for l in 0..LANES {
                lanes[l] += tk[l] * bk[l];
            }
        }
        let [a, b, c, d, e, f, g, h] = lanes;
        *o = ((a + b) + (c + d)) + ((e + f) + (g + h));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The largest and the RMS error of the lattice against direct evaluation, per component,
    /// at `n` random points of `lon` x `lat` at any time of 2025, F10.7 = 150, and the largest
    /// component of the field itself.
    fn error_over(lattice: &SqLattice, lon: std::ops::Range<f64>, lat: std::ops::Range<f64>, n: usize) -> (f64, f64, f64) {
        let model = SqModel::difi8();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let (mut worst, mut sum_sq, mut size) = (0.0f64, 0.0, 0.0f64);
        for _ in 0..n {
            let (x, y, t) = (rng.random_range(lon.clone()), rng.random_range(lat.clone()), rng.random_range(9131.0..9496.0));
            let (a, b) = (lattice.field(x, y, t, 150.0), model.field(x, y, 0.0, t, 150.0));
            for c in 0..3 {
                worst = worst.max((a[c] - b[c]).abs());
                sum_sq += (a[c] - b[c]).powi(2);
                size = size.max(b[c].abs());
            }
        }
        (worst, (sum_sq / (3 * n) as f64).sqrt(), size)
    }

    #[test]
    fn the_lattice_reads_within_0_15_nt_of_direct_evaluation_over_the_map() {
        // The map (10-35 S, 105-125 E) and a margin; the dip equator's electrojet, sharper, is
        // measured by `the_lattice_error_by_area`.
        let lattice = SqLattice::difi8(0.0);
        let (worst, rms, size) = error_over(&lattice, 105.0..125.0, -35.0..-10.0, 200);
        eprintln!("Sq lattice against direct evaluation over the map: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        assert!(size > 10.0, "the field itself is tens of nT ({size})");
        assert!(worst < 0.15, "at most {worst} nT off");
    }

    #[test]
    #[ignore = "prints the lattice's error over the map, the Atlantic regions and the dip equator; run by hand (docs/disturbed-world.md)"]
    fn the_lattice_error_by_area() {
        let lattice = SqLattice::difi8(0.0);
        for (name, lon, lat) in [
            ("map", 105.0..125.0, -35.0..-10.0),
            ("Atlantic", -60.0..-10.0, -10.0..40.0),
            ("dip equator, 110-130 E", 110.0..130.0, -15.0..5.0),
        ] {
            let (worst, rms, size) = error_over(&lattice, lon, lat, 500);
            eprintln!("{name}: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        }
    }

    #[test]
    fn the_calendar_keeps_the_suns_declination_within_a_thousandth_of_a_degree_and_the_season_and_its_sines_exact() {
        // 2025 and the turn into 2026 inside the span, the rest of 2026 outside it.
        let calendar = SqCalendar::covering(9131.0, 9500.0);
        let mut worst: f64 = 0.0;
        for k in 0..(730 * 24) {
            let t = 9131.0 + k as f64 / 24.0 + 0.013;
            let (season, declination) = calendar.at(t);
            assert_eq!(season, super::super::sq::season(t), "at {t}");
            worst = worst.max((declination - sun_declination(t)).abs());
            // The phase turned from midnight is the angles' own sine and cosine, to rounding.
            let phase = calendar.phase(t);
            let (season_sc, declination_sc) = ((std::f64::consts::TAU * season).sin_cos(), declination.sin_cos());
            for (got, want) in [(phase.season, season_sc), (phase.declination, declination_sc)] {
                assert!((got.0 - want.0).abs() < 1e-14 && (got.1 - want.1).abs() < 1e-14, "at {t}: {got:?} vs {want:?}");
            }
        }
        eprintln!("the calendar's declination: at most {:.5} degrees off the series", worst.to_degrees());
        assert!(worst.to_degrees() < 0.001, "{} degrees", worst.to_degrees());
    }

    #[test]
    fn a_kept_place_reads_what_the_lattice_reads_there_to_the_bit() {
        let lattice = SqLattice::difi8(0.0);
        let calendar = SqCalendar::covering(9131.0, 9200.0);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut largest: f64 = 0.0;
        for _ in 0..50 {
            let (x, y) = (rng.random_range(105.0..125.0), rng.random_range(-35.0..-10.0));
            let place = lattice.place(x, y);
            for _ in 0..4 {
                let now = lattice.now(&calendar, rng.random_range(9131.0..9200.0), 150.0);
                let (kept, read) = (lattice.field_of(&now, &place), lattice.field_at(&now, x, y));
                largest = read.iter().fold(largest, |m, v| m.max(v.abs()));
                assert_eq!(kept.map(f64::to_bits), read.map(f64::to_bits), "at {x} {y}");
            }
        }
        assert!(largest > 10.0, "the field read is tens of nT at some time ({largest})");
    }

    #[test]
    fn the_lattice_wraps_in_longitude() {
        let lattice = SqLattice::difi8(0.0);
        let (a, b) = (lattice.field(179.99, -20.0, 9200.3, 100.0), lattice.field(-180.0, -20.0, 9200.3, 100.0));
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 0.05, "{a:?} vs {b:?}");
        }
    }
}

//! The disturbed world as an env sees it: what is drawn per task ([`EpisodeDisturbance`]: the
//! start time, the storm, the sensor's biases) and what changes per step (the time, the
//! external field, the reading's noise), from one shared [`Disturbances`].
//!
//! Every draw of a task comes from a seed made of `world.seed` and the task itself, so every
//! method flown on the same task meets the same start time, storm and biases, and reads the
//! same noise at the same reading.

use std::sync::{Arc, Mutex, OnceLock};

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::geomagnetic::{GeomagneticFrame, GeomagneticTable};
use super::sensor::{components_and_trig, parameters_near, reading_noise};
use super::sq_lattice::{SqCalendar, SqLattice, SqNow, SqPlace};
use super::sq_modes::{SqModes, SqModesNow};
use super::storm::{StormDraw, StormNow, StormSite};
use crate::config::{ConfigError, FieldConfig, GoalKnowledge, WorldConfig, WorldEvaluation};
use crate::exploration::gaussian;
use crate::field::{FieldModel, parse_date};
use crate::geo::{Fix, LonLat, add_angles};
use crate::grid::Cell;
use crate::objective::Objective;
use crate::task::{Task, derive_seed};

/// What every env of a disturbed world shares.
pub struct Disturbances {
    cfg: WorldConfig,
    frame: GeomagneticFrame,
    /// The frame's sines tabulated, for the storm at every reading (when the storm is on).
    frame_table: Option<GeomagneticTable>,
    /// The start times' span, days since 2000-01-01 00:00 UT: `[first, last + 1)`.
    start_mjd2000: [f64; 2],
    /// The main field alone, for `world.goal = "model"`.
    model: FieldModel,
    /// DIFI-8 as readings need it (when Sq is on), and its calendar over the start dates and
    /// a year after them.
    sq: Option<(Arc<SqLattice>, SqCalendar)>,
    /// With `world.sq.modes` above 0, DIFI-8 as modes over each map prepared, up to
    /// [`MAX_MODE_MAPS`] of them (a map past them reads the lattice), and the maps' bounds in
    /// the order of their slots.
    sq_modes: [OnceLock<SqModes>; MAX_MODE_MAPS],
    mode_maps: Mutex<Vec<([f64; 2], [f64; 2])>>,
}

/// The most maps a world keeps Sq's modes for.
const MAX_MODE_MAPS: usize = 8;

/// One task's draws and its clock.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeDisturbance {
    seed: u64,
    /// The slot of the Sq modes of the map the task starts in, if any.
    sq_modes: Option<usize>,
    /// UT at the start, days since 2000-01-01 00:00.
    pub start_mjd2000: f64,
    /// Hours since the start.
    pub elapsed_h: f64,
    readings: u64,
    pub storm: Option<StormDraw>,
    /// The magnetometer's bias, north-east-down, nT.
    pub bias_nt: [f64; 3],
    /// The heading reference's error, radians (the track turns by it), and its sine and cosine.
    pub heading_bias: f64,
    heading_bias_sin_cos: (f64, f64),
    /// The distance moved over the distance commanded, minus 1.
    pub drift: f64,
    /// What the launch point's calibration takes off every reading, [D deg, I deg, B_H nT]
    /// (zero without `world.calibration.at_start`).
    pub calibration: [f64; 3],
    /// The reference station at the launch point (`world.calibration.reference_station`).
    pub station: Option<ReferenceStation>,
    /// The standard deviations of [D deg, I deg, B_H nT] over the launch calibration's readings
    /// (two or more), as the vehicle itself measures its sensor's noise.
    pub launch_spread: Option<[f64; 3]>,
}

/// A magnetometer left at the launch point, whose record of the external field's change since
/// the start the vehicle takes off its readings (the diurnal correction of magnetic surveys).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceStation {
    pub at: Fix,
    /// The external field there at the start, north-east-down, nT.
    pub start_nt: [f64; 3],
    /// The terms of its place, kept since it does not move: the storm's, and Sq's blended.
    site: StationSite,
}

/// What a place that does not move keeps for the external field there.
#[derive(Clone, Debug, Default, PartialEq)]
struct StationSite {
    storm: Option<StormSite>,
    sq: Option<SqPlace>,
}

/// The external field's parts that depend on the time alone, at one reading's time (days since
/// 2000-01-01 00:00 UT): shared by the vehicle and the reference station.
struct ExternalNow<'a> {
    mjd2000: f64,
    sq: Option<SqTime<'a>>,
    storm: Option<StormNow>,
}

/// Sq's part of [`ExternalNow`]: the lattice's time terms, or one map's modes' series.
// Both variants live on the stack for one reading; boxing the larger would allocate at each.
#[allow(clippy::large_enum_variant)]
enum SqTime<'a> {
    Lattice(SqNow),
    Modes(&'a SqModes, SqModesNow),
}

impl EpisodeDisturbance {
    /// UT now, days since 2000-01-01 00:00.
    pub fn now_mjd2000(&self) -> f64 {
        self.start_mjd2000 + self.elapsed_h / 24.0
    }
}

/// Days from 2000-01-01 to a `YYYY-MM-DD` date.
pub fn mjd2000_of(date: &str) -> Result<f64, ConfigError> {
    let d = parse_date(date).map_err(|e| ConfigError::Invalid(format!("world: {e}")))?;
    let epoch = chrono::NaiveDate::from_ymd_opt(2000, 1, 1).expect("a valid date");
    Ok((d - epoch).num_days() as f64)
}

impl Disturbances {
    /// The shared part of `cfg`'s world, or `None` for the ideal world (nothing is drawn then).
    pub fn new(cfg: &WorldConfig, field: &FieldConfig) -> Result<Option<Self>, ConfigError> {
        if !cfg.disturbed() {
            return Ok(None);
        }
        let model = field.model()?;
        let frame = GeomagneticFrame::of(&crate::field::shc::igrf14().at(model.date_year()));
        let start_mjd2000 = [mjd2000_of(&cfg.start_dates[0])?, mjd2000_of(&cfg.start_dates[1])? + 1.0];
        let sq = cfg.sq.enabled.then(|| {
            let [a, b] = start_mjd2000;
            (SqLattice::shared_difi8(field.altitude_km), SqCalendar::covering(a, b + 366.0))
        });
        Ok(Some(Self {
            cfg: cfg.clone(),
            frame_table: (cfg.storm.enabled && cfg.evaluation == WorldEvaluation::Fast).then(|| GeomagneticTable::of(&frame)),
            frame,
            start_mjd2000,
            model,
            sq,
            sq_modes: std::array::from_fn(|_| OnceLock::new()),
            mode_maps: Mutex::new(Vec::new()),
        }))
    }

    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The draws of `task`, its Sq read from the lattice (see [`Self::episode_over`]).
    pub fn episode(&self, task: &Task) -> EpisodeDisturbance {
        self.episode_over(task, None)
    }

    /// The draws of `task` on the map `lon` x `lat` (degrees): with `world.sq.modes`, its Sq is
    /// read from the modes over that map if [`Self::prepare`] made them, whatever other maps
    /// the process prepared and in whatever order, so that a task reads the same field in every
    /// command that flies it on its suite's map.
    pub fn episode_over(&self, task: &Task, map: Option<([f64; 2], [f64; 2])>) -> EpisodeDisturbance {
        let mut seed = derive_seed(self.cfg.seed, 0xD157_0EB5);
        for bits in [task.start.lon, task.start.lat, task.goal.lon, task.goal.lat, task.heading].map(f64::to_bits) {
            seed = derive_seed(seed, bits);
        }
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let [a, b] = self.start_mjd2000;
        let start_mjd2000 = rng.random_range(a..b);
        let s = &self.cfg.sensor;
        let bias_nt = std::array::from_fn(|_| gaussian(&mut rng) * s.bias_nt);
        let heading_bias = gaussian(&mut rng) * s.heading_bias_deg.to_radians();
        let drift = gaussian(&mut rng) * s.drift_percent / 100.0;
        let storm = self.cfg.storm.enabled.then(|| StormDraw::draw(&self.cfg.storm, &mut rng));
        let sq_modes = map.and_then(|map| self.mode_maps.lock().unwrap_or_else(|e| e.into_inner()).iter().position(|m| *m == map));
        EpisodeDisturbance {
            seed,
            sq_modes,
            start_mjd2000,
            elapsed_h: 0.0,
            readings: 0,
            storm,
            bias_nt,
            heading_bias,
            heading_bias_sin_cos: heading_bias.sin_cos(),
            drift,
            calibration: [0.0; 3],
            station: None,
            launch_spread: None,
        }
    }

    /// Makes ready what readings over `lon` x `lat` (degrees, a map) will need, so that none
    /// waits for it: the Sq lattice's tiles there, and with `world.sq.modes` the modes over it.
    pub fn prepare(&self, lon: [f64; 2], lat: [f64; 2]) {
        let Some((sq, _)) = &self.sq else { return };
        sq.prepare(lon, lat);
        if self.cfg.sq.modes == 0 || self.cfg.evaluation == WorldEvaluation::Reference {
            return;
        }
        let mut maps = self.mode_maps.lock().unwrap_or_else(|e| e.into_inner());
        if maps.contains(&(lon, lat)) || maps.len() == MAX_MODE_MAPS {
            return;
        }
        let [a, b] = self.start_mjd2000;
        let modes = SqModes::over(sq.clone(), lon, lat, self.cfg.sq.modes, self.cfg.sq.f107, [a, b + 366.0]);
        if self.sq_modes[maps.len()].set(modes).is_ok() {
            maps.push((lon, lat));
        }
    }

    /// The external field's time parts now.
    fn external_now(&self, ep: &EpisodeDisturbance) -> ExternalNow<'_> {
        let t = ep.now_mjd2000();
        let sq = self.sq.as_ref().map(|(sq, calendar)| match ep.sq_modes.and_then(|k| self.sq_modes[k].get()) {
            Some(modes) => SqTime::Modes(modes, modes.now(t)),
            None => SqTime::Lattice(sq.now(calendar, t, self.cfg.sq.f107)),
        });
        let storm = ep.storm.as_ref().and_then(|draw| StormNow::of(&self.cfg.storm, draw, ep.elapsed_h - draw.onset_h));
        ExternalNow { mjd2000: t, sq, storm }
    }

    /// The external field (daily variation and storm) at `p` at the time of `now`,
    /// north-east-down, nT; `site`: `p`'s terms, those kept.
    fn external_at(&self, now: &ExternalNow, fix: &Fix, site: &StationSite) -> [f64; 3] {
        let p = fix.pos;
        let sq = match (&self.sq, &now.sq, &site.sq) {
            (Some((lattice, _)), Some(SqTime::Lattice(t)), Some(place)) => lattice.field_of(t, place),
            (Some((lattice, _)), Some(SqTime::Lattice(t)), None) => lattice.field_at(t, p.lon, p.lat),
            (Some((lattice, calendar)), Some(SqTime::Modes(modes, t)), _) => modes
                .field_at(t, p.lon, p.lat)
                .unwrap_or_else(|| lattice.field_at(&lattice.now(calendar, now.mjd2000, self.cfg.sq.f107), p.lon, p.lat)),
            _ => [0.0; 3],
        };
        let storm = match (&now.storm, site.storm.as_ref()) {
            (Some(s), Some(site)) => s.at(site),
            (Some(s), None) => s.at(&match &self.frame_table {
                Some(table) => StormSite::from_table(&self.cfg.storm, table, fix),
                None => StormSite::at_fix(&self.cfg.storm, &self.frame, fix),
            }),
            (None, _) => [0.0; 3],
        };
        std::array::from_fn(|k| sq[k] + storm[k])
    }

    /// The launch point's calibration: with `world.calibration.reference_station` a station
    /// is left at the start `p`; with `world.calibration.at_start` the mean offset of
    /// `readings` readings at `p` over `cell` from the survey's values there is kept in `ep`
    /// and taken off every later reading. Does nothing when both are off.
    pub fn calibrate(&self, ep: &mut EpisodeDisturbance, p: LonLat, cell: Cell) {
        let c = &self.cfg.calibration;
        let at = Fix::new(p);
        if c.reference_station {
            let site = StationSite {
                storm: ep.storm.is_some().then(|| StormSite::at_fix(&self.cfg.storm, &self.frame, &at)),
                // The modes need no place kept; the lattice's terms are blended once.
                sq: self.sq.as_ref().filter(|_| ep.sq_modes.is_none()).map(|(lattice, _)| lattice.place(p.lon, p.lat)),
            };
            let now = self.external_now(ep);
            let start_nt = self.external_at(&now, &at, &site);
            ep.station = Some(ReferenceStation { at, start_nt, site });
        }
        if !c.at_start {
            return;
        }
        let (mut sum, mut sum_sq) = ([0.0; 3], [0.0; 3]);
        for _ in 0..c.readings {
            let v = self.read_at(ep, &at, cell);
            for k in 0..3 {
                sum[k] += v[k];
                sum_sq[k] += v[k] * v[k];
            }
        }
        let surveyed = cell.params();
        let n = c.readings as f64;
        ep.calibration = std::array::from_fn(|k| sum[k] / n - surveyed[k]);
        ep.launch_spread =
            (c.readings >= 2).then(|| std::array::from_fn(|k| ((sum_sq[k] - sum[k] * sum[k] / n) / (n - 1.0)).max(0.0).sqrt()));
    }

    /// What the vehicle reads at `p` over the static `cell`: the static field plus the external
    /// field now, plus the sensor's bias and the next reading's noise, as [D, I, B_H] (D off by
    /// the heading reference's error), less the reference station's record of the external
    /// field's change and the launch point's calibration.
    pub fn read(&self, ep: &mut EpisodeDisturbance, p: LonLat, cell: Cell) -> [f64; 3] {
        self.read_at(ep, &Fix::new(p), cell)
    }

    /// [`Self::read`] at a vehicle's fix, whose latitude's sine and cosine it keeps.
    pub fn read_at(&self, ep: &mut EpisodeDisturbance, fix: &Fix, cell: Cell) -> [f64; 3] {
        let (d, i) = (cell.d_deg as f64, cell.i_deg as f64);
        let (mut b, d_sin_cos, tan_i) = components_and_trig(d, i, cell.bh_nt as f64);
        let now = self.external_now(ep);
        let external = self.external_at(&now, fix, &StationSite::default());
        let station = match &ep.station {
            Some(s) => {
                let there = self.external_at(&now, &s.at, &s.site);
                std::array::from_fn(|k| there[k] - s.start_nt[k])
            }
            None => [0.0; 3],
        };
        let noise = self.cfg.sensor.noise_nt;
        let n = if noise > 0.0 { reading_noise(self.cfg.evaluation, ep.seed, ep.readings).map(|z| noise * z) } else { [0.0; 3] };
        for k in 0..3 {
            b[k] += external[k] - station[k] + ep.bias_nt[k] + n[k];
        }
        ep.readings += 1;
        let mut v = parameters_near(b, [d, i], d_sin_cos, tan_i);
        v[0] += ep.heading_bias.to_degrees();
        std::array::from_fn(|k| v[k] - ep.calibration[k])
    }

    /// The vehicle's objective from its first reading `start` and the goal's told values:
    /// each gap floored by `world.calibration.gap_floor`.
    pub fn vehicle_objective(&self, start: [f64; 3], told_goal: [f64; 3]) -> Objective {
        Objective::or_unit_gaps(start, told_goal).with_gap_floor(self.cfg.calibration.gap_floor)
    }

    /// The goal's values the vehicle is told: the survey's (the grid's static field at the goal)
    /// or the main field's prediction there.
    pub fn told_goal(&self, surveyed: [f64; 3], goal: LonLat) -> [f64; 3] {
        match self.cfg.goal {
            GoalKnowledge::Surveyed => surveyed,
            GoalKnowledge::Model => {
                let v = self.model.at_unchecked(goal.lon, goal.lat);
                [v.d_deg, v.i_deg, v.h_nt]
            }
        }
    }

    /// The track and length flown for a commanded heading (radians from east, counter-clockwise)
    /// and length: the heading reference's error turns it, the drift scales it.
    pub fn flown(&self, ep: &EpisodeDisturbance, heading: f64, step_km: f64) -> (f64, f64) {
        // A compass reading `e` too far clockwise puts the true track `e` counter-clockwise.
        (heading + ep.heading_bias, (step_km * (1.0 + ep.drift)).max(0.0))
    }

    /// The sine and cosine of [`Self::flown`]'s track, from those of the heading (by angle
    /// addition, the error's own kept per episode).
    pub fn track_sin_cos(&self, ep: &EpisodeDisturbance, heading_sin_cos: (f64, f64)) -> (f64, f64) {
        add_angles(heading_sin_cos, ep.heading_bias_sin_cos)
    }

    /// Asks the CPU to fetch what the reading at `fix` after flying `km` will need of Sq's
    /// modes, so that its loads overlap the step's other work. Changes nothing else.
    pub fn prefetch_reading(&self, ep: &EpisodeDisturbance, km: f64, fix: &Fix) {
        if let Some(modes) = ep.sq_modes.and_then(|k| self.sq_modes[k].get()) {
            modes.prefetch(ep.start_mjd2000 + (ep.elapsed_h + km / self.cfg.speed_kmh) / 24.0, fix.pos.lon, fix.pos.lat);
        }
    }

    /// The clock after flying `km`.
    pub fn advance(&self, ep: &mut EpisodeDisturbance, km: f64) {
        ep.elapsed_h += km / self.cfg.speed_kmh;
    }

    /// The geomagnetic frame storms are mapped in.
    pub fn frame(&self) -> &GeomagneticFrame {
        &self.frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{CalibrationConfig, SensorConfig, WorldEvaluation, WorldLevel};

    fn task() -> Task {
        Task { start: LonLat::new(112.0, -22.0), goal: LonLat::new(112.3, -22.2), heading: 0.3 }
    }

    #[test]
    fn the_ideal_world_draws_nothing() {
        assert!(Disturbances::new(&WorldConfig::default(), &FieldConfig::default()).unwrap().is_none());
    }

    #[test]
    fn draws_depend_on_the_task_and_the_seed_only() {
        let d = Disturbances::new(&WorldLevel::L3.config(), &FieldConfig::default()).unwrap().unwrap();
        let (a, b) = (d.episode(&task()), d.episode(&task()));
        assert_eq!(a, b);
        let other = Task { heading: 0.31, ..task() };
        assert_ne!(d.episode(&other).start_mjd2000, a.start_mjd2000);
        let cell = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let (mut a, mut b) = (a, b);
        assert_eq!(d.read(&mut a, task().start, cell), d.read(&mut b, task().start, cell));
        assert_ne!(d.read(&mut a, task().start, cell), d.read(&mut a, task().start, cell), "each reading has its own noise");
    }

    #[test]
    fn the_launch_calibration_takes_the_bias_and_heading_error_off() {
        // Sensor errors only (no external field, no noise): after the calibration the start
        // reads its survey exactly, and a cell 20 km off reads its own within the bias's
        // nonlinearity in [D, I, B_H].
        let mut world = WorldLevel::L3.config();
        world.sensor.noise_nt = 0.0;
        world.sq.enabled = false;
        world.storm.enabled = false;
        world.calibration.at_start = true;
        let d = Disturbances::new(&world, &FieldConfig::default()).unwrap().unwrap();
        let start = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let there = Cell { d_deg: -0.8, i_deg: -50.2, bh_nt: 30_060.0, f_nt: 0.0 };
        let mut ep = d.episode(&task());
        let raw = d.read(&mut ep.clone(), task().start, there);
        d.calibrate(&mut ep, task().start, start);
        let at_start = d.read(&mut ep, task().start, start);
        let later = d.read(&mut ep, task().goal, there);
        for k in 0..3 {
            assert!((at_start[k] - start.params()[k]).abs() < 1e-9, "{at_start:?}");
        }
        assert!((later[0] - there.d_deg as f64).abs() < 1e-3 && (later[1] - there.i_deg as f64).abs() < 1e-3, "{later:?}");
        assert!((later[2] - there.bh_nt as f64).abs() < 0.5, "{later:?}");
        assert!((raw[2] - there.bh_nt as f64).abs() > 5.0 || (raw[0] - there.d_deg as f64).abs() > 0.1, "uncalibrated {raw:?}");
    }

    #[test]
    fn the_launch_calibration_measures_the_sensors_noise() {
        // Noise alone, 15 nT a component: over 400 readings at the launch point B_H's spread is
        // the noise (its horizontal share), D's that over B_H; with one reading there is none.
        let mut world = WorldLevel::L3.config();
        world.sq.enabled = false;
        world.storm.enabled = false;
        world.sensor = SensorConfig { noise_nt: 15.0, ..SensorConfig::default() };
        let cell = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let mut spread = |readings: u32| {
            world.calibration = CalibrationConfig { at_start: true, readings, reference_station: false, ..Default::default() };
            let d = Disturbances::new(&world, &FieldConfig::default()).unwrap().unwrap();
            let mut ep = d.episode(&task());
            d.calibrate(&mut ep, task().start, cell);
            ep.launch_spread
        };
        let [d_deg, _, bh_nt] = spread(400).expect("a spread from 400 readings");
        assert!((bh_nt - 15.0).abs() < 2.0, "B_H spread {bh_nt} nT");
        assert!((d_deg.to_radians() * 30_000.0 - 15.0).abs() < 2.0, "D spread {d_deg} degrees");
        assert_eq!(spread(1), None);
    }

    #[test]
    fn the_reference_station_takes_the_external_fields_change_off() {
        // External field only: with the station and the calibration, the start reads its survey
        // at any time, and a point 30 km off reads its own to within the external field's
        // difference over 30 km; without the station the same reading is off by the change.
        let cell = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let off = LonLat::new(112.3, -22.0);
        let read_later = |reference_station: bool, at: LonLat| {
            let mut world = WorldLevel::L3.config();
            world.sensor = SensorConfig::default();
            world.calibration = CalibrationConfig { at_start: true, readings: 1, reference_station, ..Default::default() };
            let d = Disturbances::new(&world, &FieldConfig::default()).unwrap().unwrap();
            let mut ep = d.episode(&task());
            d.calibrate(&mut ep, task().start, cell);
            ep.elapsed_h = 9.0;
            d.read(&mut ep, at, cell)
        };
        let error_nt = |v: [f64; 3]| (v[2] - cell.bh_nt as f64).abs().max((v[1] - cell.i_deg as f64).abs() * 500.0);
        assert!(error_nt(read_later(true, task().start)) < 1e-6, "{:?}", read_later(true, task().start));
        assert!(error_nt(read_later(true, off)) < 1.0, "{:?}", read_later(true, off));
        assert!(error_nt(read_later(false, off)) > 5.0, "{:?}", read_later(false, off));
    }

    #[test]
    fn the_fast_evaluation_reads_the_reference_world_within_its_modes_error() {
        // L3 without noise (whose numbers differ by design): Sq and the storm from the modes and
        // the table against the lattice and the frame, over a map both prepared, at many times.
        let (lon, lat) = ([105.0, 125.0], [-35.0, -10.0]);
        let world = |evaluation| {
            let mut w = WorldLevel::L3.config();
            w.sensor.noise_nt = 0.0;
            w.evaluation = evaluation;
            let d = Disturbances::new(&w, &FieldConfig::default()).unwrap().unwrap();
            d.prepare(lon, lat);
            d
        };
        let (fast, reference) = (world(WorldEvaluation::Fast), world(WorldEvaluation::Reference));
        let cell = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let (mut worst, mut largest): (f64, f64) = (0.0, 0.0);
        for h in 0..200 {
            let task = Task { heading: h as f64 * 0.1, ..task() };
            let (mut a, mut b) = (fast.episode_over(&task, Some((lon, lat))), reference.episode_over(&task, Some((lon, lat))));
            assert!(a.sq_modes.is_some() && b.sq_modes.is_none(), "the fast world reads the modes, the reference the lattice");
            a.elapsed_h = h as f64 * 0.37;
            b.elapsed_h = a.elapsed_h;
            let p = LonLat::new(106.0 + h as f64 * 0.09, -34.0 + h as f64 * 0.12);
            let (x, y) = (fast.read(&mut a, p, cell), reference.read(&mut b, p, cell));
            worst = worst.max((x[2] - y[2]).abs()).max((x[1] - y[1]).abs() * 500.0);
            largest = largest.max((y[2] - 30_000.0).abs());
        }
        assert!(largest > 20.0, "the external field is tens of nT ({largest})");
        assert!(worst < 4.0, "the two evaluations differ by {worst} nT");
    }

    #[test]
    fn an_l2_reading_is_off_by_tens_of_nt_not_thousands() {
        let d = Disturbances::new(&WorldLevel::L2.config(), &FieldConfig::default()).unwrap().unwrap();
        let cell = Cell { d_deg: -1.0, i_deg: -50.0, bh_nt: 30_000.0, f_nt: 0.0 };
        let mut worst: f64 = 0.0;
        for h in 0..50 {
            let mut ep = d.episode(&Task { heading: h as f64 * 0.1, ..task() });
            ep.elapsed_h = h as f64;
            let v = d.read(&mut ep, task().start, cell);
            worst = worst.max((v[2] - 30_000.0).abs());
        }
        assert!((5.0..300.0).contains(&worst), "worst B_H error {worst} nT");
    }
}

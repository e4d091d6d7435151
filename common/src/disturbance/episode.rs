//! The disturbed world as an env sees it: what is drawn per task ([`EpisodeDisturbance`]: the
//! start time, the storm, the sensor's biases) and what changes per step (the time, the
//! external field, the reading's noise), from one shared [`Disturbances`].
//!
//! Every draw of a task comes from a seed made of `world.seed` and the task itself, so every
//! method flown on the same task meets the same start time, storm and biases, and reads the
//! same noise at the same reading.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::geomagnetic::GeomagneticFrame;
use super::sensor::{components, counter_gaussian, parameters};
use super::sq::SqModel;
use super::storm::{StormDraw, ground_field};
use crate::config::{ConfigError, FieldConfig, GoalKnowledge, WorldConfig};
use crate::exploration::gaussian;
use crate::field::{FieldModel, parse_date};
use crate::geo::LonLat;
use crate::grid::Cell;
use crate::task::{Task, derive_seed};

/// What every env of a disturbed world shares.
pub struct Disturbances {
    cfg: WorldConfig,
    frame: GeomagneticFrame,
    altitude_km: f64,
    /// The start times' span, days since 2000-01-01 00:00 UT: `[first, last + 1)`.
    start_mjd2000: [f64; 2],
    /// The main field alone, for `world.goal = "model"`.
    model: FieldModel,
}

/// One task's draws and its clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeDisturbance {
    seed: u64,
    /// UT at the start, days since 2000-01-01 00:00.
    pub start_mjd2000: f64,
    /// Hours since the start.
    pub elapsed_h: f64,
    readings: u64,
    pub storm: Option<StormDraw>,
    /// The magnetometer's bias, north-east-down, nT.
    pub bias_nt: [f64; 3],
    /// The heading reference's error, radians (the track turns by it).
    pub heading_bias: f64,
    /// The distance moved over the distance commanded, minus 1.
    pub drift: f64,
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
        Ok(Some(Self { cfg: cfg.clone(), frame, altitude_km: field.altitude_km, start_mjd2000, model }))
    }

    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The draws of `task`.
    pub fn episode(&self, task: &Task) -> EpisodeDisturbance {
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
        EpisodeDisturbance { seed, start_mjd2000, elapsed_h: 0.0, readings: 0, storm, bias_nt, heading_bias, drift }
    }

    /// The daily variation at `p` now, north-east-down, nT (zero when off).
    pub fn sq(&self, ep: &EpisodeDisturbance, p: LonLat) -> [f64; 3] {
        if !self.cfg.sq.enabled {
            return [0.0; 3];
        }
        SqModel::difi8().field(p.lon, p.lat, self.altitude_km, ep.now_mjd2000(), self.cfg.sq.f107)
    }

    /// The storm's field at `p` now (zero when off or before its onset).
    pub fn storm(&self, ep: &EpisodeDisturbance, p: LonLat) -> [f64; 3] {
        match &ep.storm {
            Some(draw) => ground_field(&self.cfg.storm, draw, &self.frame, p.lon, p.lat, ep.elapsed_h - draw.onset_h),
            None => [0.0; 3],
        }
    }

    /// What the vehicle reads at `p` over the static `cell`: the static field plus the external
    /// field now, plus the sensor's bias and the next reading's noise, as [D, I, B_H] (D off by
    /// the heading reference's error).
    pub fn read(&self, ep: &mut EpisodeDisturbance, p: LonLat, cell: Cell) -> [f64; 3] {
        let mut b = components(cell.d_deg as f64, cell.i_deg as f64, cell.bh_nt as f64);
        let (sq, storm) = (self.sq(ep, p), self.storm(ep, p));
        let noise = self.cfg.sensor.noise_nt;
        for k in 0..3 {
            let n = if noise > 0.0 { noise * counter_gaussian(ep.seed, 3 * ep.readings + k as u64) } else { 0.0 };
            b[k] += sq[k] + storm[k] + ep.bias_nt[k] + n;
        }
        ep.readings += 1;
        let mut v = parameters(b);
        v[0] += ep.heading_bias.to_degrees();
        v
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
    use crate::config::WorldLevel;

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

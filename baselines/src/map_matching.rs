//! A map-matching navigator: the other family the paper's introduction names ("geomagnetic
//! match"), and the strongest classical method when a map is at hand. It reads the field map on
//! purpose, and every table labels it so (`MapMatch+map`).
//!
//! - **Where it starts.** It knows its launch point to within `map_matching_start_sigma_km`.
//! - **Where the goal is.** It searches the map around the start (as far as the suite's tasks
//!   reach) for the node whose values best match the goal's told values: the objective F of the
//!   told target, at its minimum.
//! - **Where it is.** A particle filter over the map with dead reckoning, like the MagNav
//!   challenge's filter (Gnadt et al. 2020). Each particle is a position plus the errors the
//!   navigator cannot see: its heading reference's bias, its distance scale, and a slowly varying
//!   offset of the reading from the map (the daily variation, a storm, the sensor's bias). It
//!   moves by the commanded heading and length, turned and scaled by its own errors, with a
//!   little diffusion; it is weighted by how well the map plus its offset explains the reading
//!   (Gaussian, `map_matching_reading_sigma_nt` per component); the filter resamples
//!   (systematically) when the effective sample size falls under half.
//! - **How it steers.** Straight at the localised goal from the filter's mean position, turning
//!   in place first when the goal lies beyond the yaw limit. Once it believes it is there (and the
//!   episode goes on, so it is not), it flies a square spiral around that point, its legs growing
//!   by `SEARCH_LEG_KM` every two, until the goal region is crossed.
//!
//! The filter's draws come from `baselines.seed` and the task, so a task flies the same way
//! however episodes are scheduled.

use geonav_common::config::BaselinesConfig;
use geonav_common::disturbance::sensor::components;
use geonav_common::env::NavEnv;
use geonav_common::exploration::gaussian;
use geonav_common::geo::{Fix, LonLat, wrap_angle};
use geonav_common::grid::Grid;
use geonav_common::objective::Objective;
use geonav_common::observation::Observation;
use geonav_common::policy::Policy;
use geonav_common::task::derive_seed;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// One hypothesis of the filter.
#[derive(Clone, Copy, Debug)]
struct Particle {
    pos: LonLat,
    /// Heading reference bias, radians.
    heading_bias: f64,
    /// Distance flown over distance commanded.
    scale: f64,
    /// The reading's offset from the map, north-east-down, nT.
    offset: [f64; 3],
    log_weight: f64,
}

/// The navigator's settings (`baselines.map_matching_*`).
#[derive(Clone, Debug)]
struct Settings {
    particles: usize,
    start_sigma_km: f64,
    reading_sigma_nt: f64,
    offset_sigma_nt: f64,
    offset_walk_nt: f64,
    heading_sigma: f64,
    scale_sigma: f64,
    diffusion_km: f64,
    seed: u64,
}

/// The map-matching navigator and its filter.
#[derive(Clone, Debug)]
pub struct MapMatching {
    settings: Settings,
    particles: Vec<Particle>,
    goal: Option<LonLat>,
    /// The heading and length commanded last (applied before the next reading).
    commanded: Option<(f64, f64)>,
    /// Legs of the square spiral flown so far (0: not searching).
    search_legs: u32,
    rng: Pcg64Mcg,
}

/// The spiral's legs grow by this much every two legs, km.
const SEARCH_LEG_KM: f64 = 0.5;
/// It believes it has arrived within this distance of the localised goal, km.
const ARRIVED_KM: f64 = 0.3;

impl MapMatching {
    pub fn new(cfg: &BaselinesConfig) -> Self {
        let settings = Settings {
            particles: cfg.map_matching_particles,
            start_sigma_km: cfg.map_matching_start_sigma_km,
            reading_sigma_nt: cfg.map_matching_reading_sigma_nt,
            offset_sigma_nt: cfg.map_matching_offset_sigma_nt,
            offset_walk_nt: cfg.map_matching_offset_walk_nt,
            heading_sigma: cfg.map_matching_heading_sigma_deg.to_radians(),
            scale_sigma: cfg.map_matching_scale_sigma,
            diffusion_km: cfg.map_matching_diffusion_km,
            seed: cfg.seed,
        };
        Self { settings, particles: Vec::new(), goal: None, commanded: None, search_legs: 0, rng: Pcg64Mcg::seed_from_u64(cfg.seed) }
    }

    /// The filter's mean position (`None` before the first reading).
    pub fn estimate(&self) -> Option<LonLat> {
        if self.particles.is_empty() {
            return None;
        }
        let w: Vec<f64> = self.weights();
        let lon = self.particles.iter().zip(&w).map(|(p, w)| p.pos.lon * w).sum();
        let lat = self.particles.iter().zip(&w).map(|(p, w)| p.pos.lat * w).sum();
        Some(LonLat::new(lon, lat))
    }

    /// The goal it localised on the map.
    pub fn goal(&self) -> Option<LonLat> {
        self.goal
    }

    fn weights(&self) -> Vec<f64> {
        let max = self.particles.iter().map(|p| p.log_weight).fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self.particles.iter().map(|p| (p.log_weight - max).exp()).collect();
        let sum: f64 = w.iter().sum();
        w.into_iter().map(|x| x / sum).collect()
    }

    /// Particles around the launch point, with errors drawn from their priors.
    fn start(&mut self, env: &NavEnv) {
        let task = env.state().task;
        let mut seed = self.settings.seed;
        for bits in [task.start.lon, task.start.lat, task.goal.lon, task.goal.lat].map(f64::to_bits) {
            seed = derive_seed(seed, bits);
        }
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        let s = self.settings.clone();
        let r = env.spec().earth_radius_km;
        let start = Fix::new(task.start);
        self.particles = (0..s.particles)
            .map(|_| {
                let (d, theta) = (s.start_sigma_km * gaussian(&mut self.rng).abs(), self.rng.random_range(0.0..std::f64::consts::TAU));
                Particle {
                    pos: start.advance(theta.sin_cos(), d, r).pos,
                    heading_bias: s.heading_sigma * gaussian(&mut self.rng),
                    scale: 1.0 + s.scale_sigma * gaussian(&mut self.rng),
                    offset: std::array::from_fn(|_| s.offset_sigma_nt * gaussian(&mut self.rng)),
                    log_weight: 0.0,
                }
            })
            .collect();
        self.goal = Some(localise_goal(env.grid(), &env.measurement().objective, task.start, env.spec().sampler.max_km));
        self.commanded = None;
        self.search_legs = 0;
    }

    /// Moves every particle by the commanded heading and length, as its own errors would.
    fn predict(&mut self, heading: f64, km: f64, r: f64) {
        let s = &self.settings;
        let walk = s.offset_walk_nt * km.max(0.0).sqrt();
        for p in &mut self.particles {
            let track = heading + p.heading_bias;
            let moved = Fix::new(p.pos).advance(track.sin_cos(), (km * p.scale).max(0.0), r);
            let (d, theta) = (s.diffusion_km * gaussian(&mut self.rng).abs(), self.rng.random_range(0.0..std::f64::consts::TAU));
            p.pos = moved.advance(theta.sin_cos(), d, r).pos;
            for o in &mut p.offset {
                *o += walk * gaussian(&mut self.rng);
            }
        }
    }

    /// Weights every particle by the likelihood of `reading` ([D, I, B_H]) over the map.
    fn update(&mut self, grid: &Grid, reading: [f64; 3]) {
        let sigma2 = self.settings.reading_sigma_nt.powi(2);
        for p in &mut self.particles {
            let Some(c) = grid.locate(p.pos) else {
                p.log_weight = f64::NEG_INFINITY;
                continue;
            };
            let cell = grid.cell(c);
            let meas = components(reading[0] - p.heading_bias.to_degrees(), reading[1], reading[2]);
            let map = components(cell.d_deg as f64, cell.i_deg as f64, cell.bh_nt as f64);
            let r2: f64 = (0..3).map(|k| (meas[k] - map[k] - p.offset[k]).powi(2)).sum();
            p.log_weight += -0.5 * r2 / sigma2;
        }
        if self.particles.iter().all(|p| p.log_weight == f64::NEG_INFINITY) {
            for p in &mut self.particles {
                p.log_weight = 0.0;
            }
        }
        let w = self.weights();
        let ess = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
        if ess < 0.5 * self.particles.len() as f64 {
            self.resample(&w);
        }
    }

    /// Systematic resampling; the copies start with equal weights.
    fn resample(&mut self, w: &[f64]) {
        let n = self.particles.len();
        let u0 = self.rng.random_range(0.0..1.0) / n as f64;
        let mut out = Vec::with_capacity(n);
        let (mut cum, mut i) = (w[0], 0);
        for k in 0..n {
            let u = u0 + k as f64 / n as f64;
            while u > cum && i + 1 < n {
                i += 1;
                cum += w[i];
            }
            out.push(Particle { log_weight: 0.0, ..self.particles[i] });
        }
        self.particles = out;
    }
}

/// The map node around `start` (within `reach_km`) where F of the told objective is least.
fn localise_goal(grid: &Grid, objective: &Objective, start: LonLat, reach_km: f64) -> LonLat {
    let km_per_deg = geonav_common::geo::EARTH_RADIUS_KM.to_radians();
    let dlat = reach_km / km_per_deg * 1.1;
    let dlon = dlat / start.lat.to_radians().cos().max(0.05);
    let (sw, ne) = (
        grid.locate_clamped(LonLat::new(start.lon - dlon, start.lat - dlat)),
        grid.locate_clamped(LonLat::new(start.lon + dlon, start.lat + dlat)),
    );
    let mut best = (f64::INFINITY, start);
    for iy in sw.iy..=ne.iy {
        for ix in sw.ix..=ne.ix {
            let c = geonav_common::grid::CellIndex { ix, iy };
            let f = objective.value(grid.cell(c).params());
            if f < best.0 {
                best = (f, grid.position(c));
            }
        }
    }
    best.1
}

impl Policy for MapMatching {
    fn name(&self) -> String {
        "MapMatch+map".into()
    }

    fn reset(&mut self) {
        self.particles.clear();
        self.goal = None;
        self.commanded = None;
        self.search_legs = 0;
    }

    fn act(&mut self, _obs: &Observation, env: &NavEnv) -> [f32; 2] {
        let m = env.measurement();
        let r = env.spec().earth_radius_km;
        if m.steps == 0 || self.particles.is_empty() {
            self.start(env);
        } else if let Some((_, km)) = self.commanded {
            // The heading now is the one the last step was flown along.
            self.predict(m.heading, km, r);
        }
        self.update(env.grid(), m.values);
        let (here, goal) = (self.estimate().expect("particles exist after an update"), self.goal.expect("localised at the start"));
        let (distance, bearing) = Fix::new(here).range_and_heading(&Fix::new(goal), r);
        let max_yaw = env.spec().max_yaw;
        let action = if distance < ARRIVED_KM || self.search_legs > 0 {
            // Searching: a quarter turn each leg, a longer leg every two.
            self.search_legs += 1;
            let leg = SEARCH_LEG_KM * self.search_legs.div_ceil(2) as f64;
            env.action_for(max_yaw.min(std::f64::consts::FRAC_PI_2), leg)
        } else {
            let yaw = wrap_angle(bearing - m.heading);
            let step = if yaw.abs() > max_yaw { 0.0 } else { distance };
            env.action_for(yaw, step)
        };
        self.commanded = Some((m.heading, env.step_km_of(action)));
        action
    }
}

//! The artificial fish swarm algorithm (AFSA), after Li Xiaolei, "An optimizing method based on
//! autonomous animats: fish-swarm algorithm", Systems Engineering - Theory & Practice 22(11),
//! 2002, as summarised by Yazdani et al., "A new fuzzy based AFSA", Applied Soft Computing
//! 2011 (the paper's reference). Written here because no Rust crate has it.
//!
//! Each fish `X_i` sees within `visual` and moves at most `step`; `crowding` (delta) bounds how
//! crowded a better place may be before a fish stops joining it. Per iteration each fish tries,
//! in order, and takes the first behaviour that finds an improvement:
//! - **follow**: the best neighbour `X_best` within `visual`, if it is better than `X_i` and not
//!   crowded (`n_f / N < delta`, `n_f` the fish within `visual` of `X_i`): move towards it by
//!   `rand * step`;
//! - **swarm**: the centre `X_c` of the neighbours within `visual`, if better and not crowded:
//!   move towards it by `rand * step`;
//! - **prey**: up to `try_number` random points within `visual`; move towards the first better
//!   one by `rand * step`;
//! - **random**: otherwise move by `rand(-1, 1) * step`.
//!
//! A bulletin board keeps the best position ever seen. Minimisation over one bounded
//! dimension, here the turn in [-1, 1].

use geonav_common::config::BaselinesConfig;
use rand::RngExt;

/// AFSA's parameters (distances in the units of the search interval).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AfsaParams {
    pub fish: usize,
    pub visual: f64,
    pub step: f64,
    pub crowding: f64,
    pub try_number: usize,
}

impl AfsaParams {
    /// The parameters of `[baselines]` (`population` fish, `afsa_*`).
    pub fn from_config(c: &BaselinesConfig) -> Self {
        Self { fish: c.population, visual: c.afsa_visual, step: c.afsa_step, crowding: c.afsa_crowding, try_number: c.afsa_try_number }
    }
}

/// Which behaviour a fish took (for tests and diagnostics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Behaviour {
    Follow,
    Swarm,
    Prey,
    Random,
}

/// A school of fish over `[lo, hi]`.
pub struct School {
    pub params: AfsaParams,
    pub lo: f64,
    pub hi: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// The bulletin board: the best position and value seen.
    pub best: (f64, f64),
}

impl School {
    /// Places `params.fish` fish uniformly and evaluates them.
    pub fn new<R: rand::Rng>(params: AfsaParams, lo: f64, hi: f64, rng: &mut R, f: &mut impl FnMut(f64) -> f64) -> Self {
        let x: Vec<f64> = (0..params.fish).map(|_| rng.random_range(lo..=hi)).collect();
        let y: Vec<f64> = x.iter().map(|&xi| f(xi)).collect();
        let mut school = Self { params, lo, hi, x, y, best: (0.0, f64::INFINITY) };
        for i in 0..school.x.len() {
            school.note(school.x[i], school.y[i]);
        }
        school
    }

    fn note(&mut self, x: f64, y: f64) {
        if y < self.best.1 {
            self.best = (x, y);
        }
    }

    /// A step of at most `step` from `from` towards `to` (a random fraction of it).
    fn towards<R: rand::Rng>(&self, from: f64, to: f64, rng: &mut R) -> f64 {
        let d = to - from;
        if d == 0.0 {
            return from;
        }
        (from + d.signum() * rng.random_range(0.0..=1.0) * self.params.step.min(d.abs())).clamp(self.lo, self.hi)
    }

    /// The fish within `visual` of fish `i` (itself excluded).
    fn neighbours(&self, i: usize) -> Vec<usize> {
        (0..self.x.len()).filter(|&j| j != i && (self.x[j] - self.x[i]).abs() <= self.params.visual).collect()
    }

    fn crowded(&self, neighbours: usize) -> bool {
        neighbours as f64 / self.x.len() as f64 >= self.params.crowding
    }

    /// Follow: towards the best neighbour, if it is better and not crowded.
    pub fn follow<R: rand::Rng>(&self, i: usize, rng: &mut R) -> Option<f64> {
        let n = self.neighbours(i);
        let best = n.iter().copied().min_by(|&a, &b| self.y[a].total_cmp(&self.y[b]))?;
        (self.y[best] < self.y[i] && !self.crowded(n.len())).then(|| self.towards(self.x[i], self.x[best], rng))
    }

    /// Swarm: towards the neighbours' centre, if it is better and not crowded (costs one
    /// evaluation, of the centre).
    pub fn swarm<R: rand::Rng>(&self, i: usize, rng: &mut R, f: &mut impl FnMut(f64) -> f64) -> Option<(f64, f64)> {
        let n = self.neighbours(i);
        if n.is_empty() || self.crowded(n.len()) {
            return None;
        }
        let centre = n.iter().map(|&j| self.x[j]).sum::<f64>() / n.len() as f64;
        let yc = f(centre);
        (yc < self.y[i]).then(|| (self.towards(self.x[i], centre, rng), yc))
    }

    /// Prey: up to `try_number` random points within `visual`; towards the first better one.
    pub fn prey<R: rand::Rng>(&self, i: usize, rng: &mut R, f: &mut impl FnMut(f64) -> f64) -> Option<f64> {
        let xi = self.x[i];
        for _ in 0..self.params.try_number {
            let xj = (xi + rng.random_range(-1.0..=1.0) * self.params.visual).clamp(self.lo, self.hi);
            if f(xj) < self.y[i] {
                return Some(self.towards(xi, xj, rng));
            }
        }
        None
    }

    /// One iteration over every fish; returns the behaviour each took.
    pub fn iterate<R: rand::Rng>(&mut self, rng: &mut R, f: &mut impl FnMut(f64) -> f64) -> Vec<Behaviour> {
        let mut taken = Vec::with_capacity(self.x.len());
        for i in 0..self.x.len() {
            let (x, b) = if let Some(x) = self.follow(i, rng) {
                (x, Behaviour::Follow)
            } else if let Some((x, _)) = self.swarm(i, rng, f) {
                (x, Behaviour::Swarm)
            } else if let Some(x) = self.prey(i, rng, f) {
                (x, Behaviour::Prey)
            } else {
                ((self.x[i] + rng.random_range(-1.0..=1.0) * self.params.step).clamp(self.lo, self.hi), Behaviour::Random)
            };
            self.x[i] = x;
            self.y[i] = f(x);
            self.note(x, self.y[i]);
            taken.push(b);
        }
        taken
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params() -> AfsaParams {
        AfsaParams { fish: 10, visual: 0.3, step: 0.1, crowding: 0.618, try_number: 5 }
    }

    fn school(x: Vec<f64>, f: impl Fn(f64) -> f64) -> School {
        let y = x.iter().map(|&v| f(v)).collect();
        School { params: AfsaParams { fish: x.len(), ..params() }, lo: -1.0, hi: 1.0, x, y, best: (0.0, f64::INFINITY) }
    }

    #[test]
    fn follow_moves_towards_a_better_neighbour_and_not_into_a_crowd() {
        let f = |x: f64| (x - 0.5).powi(2);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let s = school(vec![0.0, 0.2, -0.9, 0.95], f);
        let x = s.follow(0, &mut rng).expect("0.2 is better and within sight");
        assert!(x > 0.0 && x <= 0.1 + 1e-12, "at most one step towards 0.2: {x}");
        // Everyone within sight: too crowded to follow.
        let s = school(vec![0.0, 0.2, 0.1, 0.05], f);
        assert_eq!(s.follow(0, &mut rng), None);
        // The best neighbour is worse: no follow.
        let s = school(vec![0.5, 0.3, -0.9, 0.95], f);
        assert_eq!(s.follow(0, &mut rng), None);
    }

    #[test]
    fn swarm_moves_towards_a_better_centre_and_prey_towards_a_better_try() {
        let f = |x: f64| (x - 0.5).powi(2);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
        let mut g = |x: f64| (x - 0.5).powi(2);
        let s = school(vec![0.0, 0.25, 0.15, -0.9, 0.95, -0.95], f);
        let (x, yc) = s.swarm(0, &mut rng, &mut g).expect("the centre 0.2 is better");
        assert!((yc - f(0.2)).abs() < 1e-12 && x > 0.0 && x <= 0.1 + 1e-12, "{x} {yc}");
        let s = school(vec![0.0, -0.9, 0.95], f);
        let x = s.prey(0, &mut rng, &mut g).expect("some try within sight is better");
        assert!(x > 0.0 && x <= 0.1 + 1e-12, "prey moves up the slope: {x}");
        // At the optimum nothing within sight is better.
        let s = school(vec![0.5, -0.9, 0.95], f);
        assert_eq!(s.prey(0, &mut rng, &mut g), None);
    }

    #[test]
    fn the_school_finds_the_minimum_and_the_board_keeps_it() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut f = |x: f64| (x + 0.3).powi(2);
        let mut s = School::new(params(), -1.0, 1.0, &mut rng, &mut f);
        let mut behaviours = std::collections::BTreeSet::new();
        for _ in 0..30 {
            for b in s.iterate(&mut rng, &mut f) {
                behaviours.insert(format!("{b:?}"));
            }
        }
        assert!((s.best.0 + 0.3).abs() < 0.02, "{:?}", s.best);
        assert!(behaviours.len() >= 3, "several behaviours at work: {behaviours:?}");
    }
}

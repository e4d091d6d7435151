//! Navigation metrics per episode and their aggregates over a suite.
//!
//! - SR: success rate, per mille.
//! - SPL (Anderson et al. 2018): `S * l / max(p, l)` with `l` the start-goal great-circle
//!   distance and `p` the path length; per mille.
//! - Heading deviation: per step, the angle between the heading taken and the heading from the
//!   position before the step to the goal; MAE and RMSE per episode, degrees.
//! - TNT: steps taken. NE: final distance to the goal, km.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::env::{Outcome, StepInfo};
use crate::geo::wrap_angle;

/// Accumulates one episode's metrics step by step, without allocating.
#[derive(Clone, Debug)]
pub struct EpisodeRecorder {
    straight_km: f64,
    path_km: f64,
    steps: u32,
    abs_dev_sum: f64,
    sq_dev_sum: f64,
    episodic_return: f64,
    last: Option<StepInfo>,
}

/// One finished episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    pub success: bool,
    pub outcome: Outcome,
    /// SPL of this episode in [0, 1].
    pub spl: f64,
    pub heading_mae_deg: f64,
    pub heading_rmse_deg: f64,
    pub tnt_steps: u32,
    pub ne_km: f64,
    pub path_km: f64,
    pub straight_km: f64,
    pub episodic_return: f64,
}

impl EpisodeRecorder {
    /// Starts an episode whose start-goal distance is `straight_km`.
    pub fn new(straight_km: f64) -> Self {
        Self { straight_km, path_km: 0.0, steps: 0, abs_dev_sum: 0.0, sq_dev_sum: 0.0, episodic_return: 0.0, last: None }
    }

    /// Adds one step.
    #[inline]
    pub fn record(&mut self, info: &StepInfo, reward: f64) {
        let dev = wrap_angle(info.heading - info.bearing_to_goal).abs().to_degrees();
        self.abs_dev_sum += dev;
        self.sq_dev_sum += dev * dev;
        self.path_km += info.step_km;
        self.steps += 1;
        self.episodic_return += reward;
        self.last = Some(*info);
    }

    /// The episode's metrics. An episode of no steps counts as a failure at its start.
    pub fn finish(&self) -> EpisodeMetrics {
        let success = self.last.is_some_and(|i| i.success());
        let n = self.steps.max(1) as f64;
        let spl = if success { self.straight_km / self.path_km.max(self.straight_km) } else { 0.0 };
        EpisodeMetrics {
            success,
            outcome: self.last.map_or(Outcome::Running, |i| i.outcome),
            spl,
            heading_mae_deg: self.abs_dev_sum / n,
            heading_rmse_deg: (self.sq_dev_sum / n).sqrt(),
            tnt_steps: self.steps,
            ne_km: self.last.map_or(self.straight_km, |i| i.distance_km),
            path_km: self.path_km,
            straight_km: self.straight_km,
            episodic_return: self.episodic_return,
        }
    }
}

/// Mean, quartiles and extremes of one metric over a suite (for tables and box plots).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    pub mean: f64,
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
}

impl Distribution {
    /// The distribution of `values` (quartiles by linear interpolation); zeros when empty.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self { mean: 0.0, min: 0.0, q1: 0.0, median: 0.0, q3: 0.0, max: 0.0 };
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
        };
        Self { mean: v.iter().sum::<f64>() / v.len() as f64, min: v[0], q1: q(0.25), median: q(0.5), q3: q(0.75), max: v[v.len() - 1] }
    }
}

/// A suite's aggregate, the JSON `geonav eval` prints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteSummary {
    pub suite: String,
    pub policy: String,
    pub tasks: usize,
    pub sr_permille: f64,
    pub spl_permille: f64,
    /// Means over the suite.
    pub heading_mae_deg: f64,
    pub heading_rmse_deg: f64,
    pub tnt_steps: f64,
    pub ne_km: f64,
    /// Distributions for box plots.
    pub distributions: SuiteDistributions,
    /// Episodes by outcome.
    pub outcomes: OutcomeCounts,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteDistributions {
    pub heading_mae_deg: Distribution,
    pub heading_rmse_deg: Distribution,
    pub tnt_steps: Distribution,
    pub ne_km: Distribution,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OutcomeCounts {
    pub success: usize,
    pub out_of_map: usize,
    pub time_limit: usize,
}

impl SuiteSummary {
    pub fn new(suite: &str, policy: &str, episodes: &[EpisodeMetrics]) -> Self {
        let n = episodes.len();
        let per_mille = |k: f64| if n == 0 { 0.0 } else { 1000.0 * k / n as f64 };
        let col = |f: fn(&EpisodeMetrics) -> f64| episodes.iter().map(f).collect::<Vec<f64>>();
        let d = SuiteDistributions {
            heading_mae_deg: Distribution::of(&col(|e| e.heading_mae_deg)),
            heading_rmse_deg: Distribution::of(&col(|e| e.heading_rmse_deg)),
            tnt_steps: Distribution::of(&col(|e| e.tnt_steps as f64)),
            ne_km: Distribution::of(&col(|e| e.ne_km)),
        };
        let mut outcomes = OutcomeCounts::default();
        for e in episodes {
            match e.outcome {
                Outcome::Success => outcomes.success += 1,
                Outcome::OutOfMap => outcomes.out_of_map += 1,
                Outcome::TimeLimit | Outcome::Running => outcomes.time_limit += 1,
            }
        }
        Self {
            suite: suite.to_string(),
            policy: policy.to_string(),
            tasks: n,
            sr_permille: per_mille(episodes.iter().filter(|e| e.success).count() as f64),
            spl_permille: per_mille(episodes.iter().map(|e| e.spl).sum()),
            heading_mae_deg: d.heading_mae_deg.mean,
            heading_rmse_deg: d.heading_rmse_deg.mean,
            tnt_steps: d.tnt_steps.mean,
            ne_km: d.ne_km.mean,
            distributions: d,
            outcomes,
        }
    }
}

/// Training-time bookkeeping: episodes, the episode of the first success, and the success rate
/// over a sliding window (the paper compares first-success episodes across reward modes).
#[derive(Clone, Debug)]
pub struct SuccessTracker {
    window: usize,
    recent: VecDeque<bool>,
    recent_successes: usize,
    /// Episodes finished so far.
    pub episodes: u64,
    /// 1-based episode number of the first success.
    pub first_success_episode: Option<u64>,
}

impl SuccessTracker {
    pub fn new(window: usize) -> Self {
        let window = window.max(1);
        Self { window, recent: VecDeque::with_capacity(window), recent_successes: 0, episodes: 0, first_success_episode: None }
    }

    pub fn record(&mut self, success: bool) {
        self.episodes += 1;
        if success && self.first_success_episode.is_none() {
            self.first_success_episode = Some(self.episodes);
        }
        if self.recent.len() == self.window && self.recent.pop_front() == Some(true) {
            self.recent_successes -= 1;
        }
        self.recent.push_back(success);
        self.recent_successes += success as usize;
    }

    /// Refills the window (resuming from a checkpoint) without counting episodes.
    pub fn record_window_only(&mut self, success: bool) {
        let (episodes, first) = (self.episodes, self.first_success_episode);
        self.record(success);
        (self.episodes, self.first_success_episode) = (episodes, first);
    }

    /// The window's outcomes, oldest first.
    pub fn window(&self) -> Vec<bool> {
        self.recent.iter().copied().collect()
    }

    /// Success rate over the window, in [0, 1] (0 before any episode).
    pub fn recent_rate(&self) -> f64 {
        if self.recent.is_empty() { 0.0 } else { self.recent_successes as f64 / self.recent.len() as f64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::LonLat;

    fn info(heading: f64, bearing: f64, step_km: f64, distance_km: f64, outcome: Outcome, steps: u32) -> StepInfo {
        StepInfo {
            position: LonLat::default(),
            heading,
            step_km,
            bearing_to_goal: bearing,
            distance_km,
            objective: 0.0,
            lambda_prime: None,
            steps,
            outcome,
        }
    }

    #[test]
    fn a_straight_successful_path_has_full_spl_and_no_heading_error() {
        let mut r = EpisodeRecorder::new(40.0);
        r.record(&info(0.7, 0.7, 25.0, 15.0, Outcome::Running, 1), 1.0);
        r.record(&info(0.7, 0.7, 15.0, 0.3, Outcome::Success, 2), 200.0);
        let m = r.finish();
        assert!(m.success);
        assert!((m.spl - 1.0).abs() < 1e-12);
        assert_eq!(m.heading_mae_deg, 0.0);
        assert_eq!((m.tnt_steps, m.ne_km, m.episodic_return), (2, 0.3, 201.0));
    }

    #[test]
    fn a_detour_lowers_spl_and_heading_errors_average_as_defined() {
        let mut r = EpisodeRecorder::new(30.0);
        // 90 degrees off, then 0 off: MAE 45, RMSE sqrt(90^2 / 2).
        r.record(&info(std::f64::consts::FRAC_PI_2, 0.0, 30.0, 42.0, Outcome::Running, 1), 0.0);
        r.record(&info(0.0, 0.0, 30.0, 1.0, Outcome::Success, 2), 0.0);
        let m = r.finish();
        assert!((m.spl - 0.5).abs() < 1e-12);
        assert!((m.heading_mae_deg - 45.0).abs() < 1e-9);
        assert!((m.heading_rmse_deg - (8100.0f64 / 2.0).sqrt()).abs() < 1e-9);
        let failed = {
            let mut r = EpisodeRecorder::new(30.0);
            r.record(&info(0.0, 0.0, 5.0, 25.0, Outcome::TimeLimit, 1), 0.0);
            r.finish()
        };
        assert_eq!(failed.spl, 0.0);
        let s = SuiteSummary::new("A", "test", &[m, failed]);
        assert_eq!((s.sr_permille, s.spl_permille), (500.0, 250.0));
        assert_eq!(s.outcomes, OutcomeCounts { success: 1, out_of_map: 0, time_limit: 1 });
    }

    #[test]
    fn quartiles_interpolate() {
        let d = Distribution::of(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!((d.min, d.q1, d.median, d.q3, d.max, d.mean), (1.0, 2.0, 3.0, 4.0, 5.0, 3.0));
    }

    #[test]
    fn success_tracker_keeps_first_success_and_window() {
        let mut t = SuccessTracker::new(2);
        for s in [false, false, true, true, false] {
            t.record(s);
        }
        assert_eq!(t.first_success_episode, Some(3));
        assert_eq!(t.recent_rate(), 0.5);
        assert_eq!(t.episodes, 5);
    }
}

//! Where a path's length beyond the straight line goes: the decomposition behind SPL.
//!
//! For a path `x_0 .. x_N` to a goal `g`, with `d_j` the great-circle distance from `x_j` to `g`
//! and `L_j` the length of step `j` (from `x_j` to `x_{j+1}`), each step wastes
//! `w_j = L_j - (d_j - d_{j+1}) >= 0` (the triangle inequality): the part of it that did not
//! bring the vehicle closer. Summed, `path - straight = sum_j w_j - d_N`, exactly. Each step's
//! waste is put in one class:
//!
//! - **overshoot**: the step was longer than the distance left (`L_j > d_j`): it went past the
//!   goal, at least `L_j - d_j` of it wasted whatever its heading;
//! - **heading**: any other step, whose waste comes from flying off the bearing to the goal
//!   (`w_j` is about `L_j (1 - cos e_j)` for a heading error `e_j`).
//!
//! Steps shorter than `short_km` are counted apart (`short_steps`): turning in place and
//! creeping waste little length but cost steps (TNT).

use serde::{Deserialize, Serialize};

use crate::geo::{LonLat, distance_km};

/// One episode's path, decomposed (kilometres, except the counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExcessPath {
    /// Start to goal.
    pub straight_km: f64,
    /// The length flown.
    pub path_km: f64,
    /// Waste of steps that did not overshoot.
    pub heading_km: f64,
    /// Waste of steps longer than the distance left.
    pub overshoot_km: f64,
    /// Distance left at the end (NE): `path - straight = heading + overshoot - final_gap`.
    pub final_gap_km: f64,
    pub steps: u32,
    /// Steps shorter than the threshold (turning in place, creeping).
    pub short_steps: u32,
}

impl ExcessPath {
    /// Decomposes `path` (start first) toward `goal`.
    pub fn of(path: &[LonLat], goal: LonLat, radius_km: f64, short_km: f64) -> Self {
        let mut e = ExcessPath::default();
        let Some(start) = path.first() else { return e };
        e.straight_km = distance_km(*start, goal, radius_km);
        let mut left = e.straight_km;
        for pair in path.windows(2) {
            let step = distance_km(pair[0], pair[1], radius_km);
            let next_left = distance_km(pair[1], goal, radius_km);
            let waste = (step - (left - next_left)).max(0.0);
            if step > left {
                e.overshoot_km += waste;
            } else {
                e.heading_km += waste;
            }
            e.path_km += step;
            e.steps += 1;
            e.short_steps += u32::from(step < short_km);
            left = next_left;
        }
        e.final_gap_km = left;
        e
    }

    /// The mean of each field over `episodes` (counts as means too).
    pub fn mean(episodes: &[ExcessPath]) -> ExcessMeans {
        let n = episodes.len().max(1) as f64;
        let sum = |f: fn(&ExcessPath) -> f64| episodes.iter().map(f).sum::<f64>() / n;
        ExcessMeans {
            episodes: episodes.len(),
            straight_km: sum(|e| e.straight_km),
            path_km: sum(|e| e.path_km),
            excess_km: sum(|e| e.path_km - e.straight_km),
            heading_km: sum(|e| e.heading_km),
            overshoot_km: sum(|e| e.overshoot_km),
            final_gap_km: sum(|e| e.final_gap_km),
            steps: sum(|e| f64::from(e.steps)),
            short_steps: sum(|e| f64::from(e.short_steps)),
        }
    }
}

/// Means of [`ExcessPath`] over episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExcessMeans {
    pub episodes: usize,
    pub straight_km: f64,
    pub path_km: f64,
    pub excess_km: f64,
    pub heading_km: f64,
    pub overshoot_km: f64,
    pub final_gap_km: f64,
    pub steps: f64,
    pub short_steps: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::destination;

    const R: f64 = 6371.0;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn a_straight_path_wastes_nothing() {
        let start = LonLat::new(92.0, -12.0);
        let goal = destination(start, 0.3, 40.0, R);
        let path: Vec<LonLat> = (0..=4).map(|k| destination(start, 0.3, 10.0 * k as f64, R)).collect();
        let e = ExcessPath::of(&path, goal, R, 1.0);
        assert!(close(e.straight_km, 40.0) && close(e.path_km, 40.0), "{e:?}");
        assert!(e.heading_km < 1e-6 && e.overshoot_km < 1e-6 && e.final_gap_km < 1e-6, "{e:?}");
        assert_eq!((e.steps, e.short_steps), (4, 0));
    }

    #[test]
    fn a_detour_is_heading_waste_and_going_past_is_overshoot() {
        let start = LonLat::new(92.0, -12.0);
        let goal = destination(start, 0.0, 30.0, R);
        // 90 degrees off for 10 km, then straight to the goal.
        let aside = destination(start, std::f64::consts::FRAC_PI_2, 10.0, R);
        let e = ExcessPath::of(&[start, aside, goal], goal, R, 1.0);
        let d = distance_km(aside, goal, R);
        assert!(close(e.path_km, 10.0 + d) && close(e.heading_km, e.path_km - 30.0) && e.overshoot_km == 0.0, "{e:?}");
        // 40 km along the bearing from 30 km out: 10 km past, then back; a 0.5 km creep.
        let past = destination(start, 0.0, 40.0, R);
        let creep = destination(past, std::f64::consts::PI, 0.5, R);
        let e = ExcessPath::of(&[start, past, creep], goal, R, 1.0);
        assert!(close(e.overshoot_km, 20.0), "the 40 km step gained 20 of 40: {e:?}");
        assert!(close(e.path_km - e.straight_km, e.heading_km + e.overshoot_km - e.final_gap_km), "the identity: {e:?}");
        assert_eq!(e.short_steps, 1);
        let m = ExcessPath::mean(&[e, e]);
        assert!(close(m.excess_km, e.path_km - e.straight_km) && m.episodes == 2);
    }
}

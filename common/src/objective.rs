//! The navigation objective F and the paper's "parallel approach" heading lambda'.
//!
//! F (paper Eq. 2-6): `F = sum_i (B_i^T - B_i^j)^2 / (B_i^T - B_i^0)^2` over [D, I, B_H], so F is
//! 3 at the start and 0 at the goal.
//!
//! lambda' (paper Eq. 3-15) is the direction in which the parameters approach their targets at
//! the same rate. The paper solves the 2x2 system of two parameters' gradients. Here all three
//! take part, in a least-squares sense, each row scaled by its start-goal gap, which makes
//! lambda' the Gauss-Newton descent direction of F itself:
//! `d = argmin_d sum_i ((B_i^T - B_i^j - g_i . d) / gap_i)^2`, `lambda' = atan2(d_north, d_east)`.
//! With two parameters the system is square and this is exactly the paper's formula. Using all
//! three matters in this map: D and I vary mostly with latitude there, so a pair of them is often
//! ill-conditioned. When the 2x2 normal matrix is near-singular, lambda' falls back to the
//! steepest-descent direction of the linearised F.

use crate::disturbance::sensor::components;
use crate::grid::Gradient;

/// The start-goal gaps of a task, as the reciprocals F divides by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Objective {
    /// Target values [D deg, I deg, B_H nT] (the goal's cell).
    pub target: [f64; 3],
    /// `1 / (B_i^T - B_i^0)` per parameter.
    pub inv_gap: [f64; 3],
}

impl Objective {
    /// The objective of a task from the values at its start and goal. `None` if some gap is zero
    /// (F would divide by zero).
    pub fn new(start: [f64; 3], target: [f64; 3]) -> Option<Self> {
        let mut inv_gap = [0.0; 3];
        for i in 0..3 {
            let gap = target[i] - start[i];
            if gap == 0.0 || !gap.is_finite() {
                return None;
            }
            inv_gap[i] = 1.0 / gap;
        }
        Some(Self { target, inv_gap })
    }

    /// [`Self::new`], or unit gaps where some gap is zero: sampled tasks always have non-zero
    /// gaps, a hand-made task without one still gets an objective.
    pub fn or_unit_gaps(start: [f64; 3], target: [f64; 3]) -> Self {
        Self::new(start, target).unwrap_or(Self { target, inv_gap: [1.0; 3] })
    }

    /// Normalised remaining gaps `(B_i^T - B_i) / (B_i^T - B_i^0)`: 1 at the start, 0 at the goal.
    #[inline]
    pub fn scaled_gaps(&self, values: [f64; 3]) -> [f64; 3] {
        [
            (self.target[0] - values[0]) * self.inv_gap[0],
            (self.target[1] - values[1]) * self.inv_gap[1],
            (self.target[2] - values[2]) * self.inv_gap[2],
        ]
    }

    /// The same objective with each gap `g` taken as `sqrt(g^2 + floor^2)` (its sign kept): a
    /// parameter whose start-goal gap is small against what the field's anomalies move it by
    /// no longer dominates F. F is 0 at the goal as before, and below 3 at the start. A
    /// zero floor leaves the gap as it is, bit for bit.
    pub fn with_gap_floor(mut self, floor: [f64; 3]) -> Self {
        for (inv, floor) in self.inv_gap.iter_mut().zip(floor) {
            if floor > 0.0 {
                let gap = 1.0 / *inv;
                *inv = gap.signum() / gap.hypot(floor);
            }
        }
        self
    }

    /// How far the field of `values` [D deg, I deg, B_H nT] is from the goal's, nT: the length
    /// of the difference of their vectors. Unlike F it is not scaled by the task's own gaps,
    /// so it tells a far goal from a near one (over the default map the main field's vector
    /// changes by some 1-3 nT per km eastward and 10-13 northward).
    pub fn field_distance_nt(&self, values: [f64; 3]) -> f64 {
        let (a, b) = (components(values[0], values[1], values[2]), components(self.target[0], self.target[1], self.target[2]));
        (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
    }

    /// F at a point with parameter values `values`.
    #[inline]
    pub fn value(&self, values: [f64; 3]) -> f64 {
        let s = self.scaled_gaps(values);
        s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
    }

    /// lambda', radians from east counter-clockwise, at a point with `values` and gradients
    /// `grad` (per km, [east, north]). `None` when the direction is undefined (no gap left or
    /// no gradient).
    #[inline]
    pub fn parallel_approach_heading(&self, values: [f64; 3], grad: &Gradient) -> Option<f64> {
        let (dx, dy) = self.descent(values, grad)?.direction;
        Some(dy.atan2(dx)).filter(|h| h.is_finite())
    }

    /// The displacement, km [east, north], that brings the linearised F to its minimum: the
    /// Gauss-Newton step, whose direction is lambda' and whose length is the linearised
    /// remaining distance. Where the normal matrix is near-singular, the minimum of the
    /// linearised F along the steepest-descent direction. `None` as for lambda'.
    pub fn gauss_newton_step(&self, values: [f64; 3], grad: &Gradient) -> Option<[f64; 2]> {
        let d = self.descent(values, grad)?;
        let (dx, dy) = d.direction;
        let step = if d.newton {
            [dx, dy]
        } else {
            // Along the gradient b the linear model's minimum is at b * (b.b) / (b' A b).
            let curvature = d.normal[0] * dx * dx + 2.0 * d.normal[1] * dx * dy + d.normal[2] * dy * dy;
            let t = (dx * dx + dy * dy) / curvature;
            [dx * t, dy * t]
        };
        step.iter().all(|v| v.is_finite()).then_some(step)
    }

    fn descent(&self, values: [f64; 3], grad: &Gradient) -> Option<Descent> {
        let s = self.scaled_gaps(values);
        let (mut a00, mut a01, mut a11, mut b0, mut b1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..3 {
            let gx = grad[i][0] * self.inv_gap[i];
            let gy = grad[i][1] * self.inv_gap[i];
            a00 += gx * gx;
            a01 += gx * gy;
            a11 += gy * gy;
            b0 += gx * s[i];
            b1 += gy * s[i];
        }
        let det = a00 * a11 - a01 * a01;
        let trace = a00 + a11;
        let newton = det > 1e-9 * trace * trace;
        let direction = if newton { ((a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det) } else { (b0, b1) };
        (direction.0 != 0.0 || direction.1 != 0.0).then_some(Descent { direction, newton, normal: [a00, a01, a11] })
    }
}

/// The linearised descent of F at a point.
struct Descent {
    /// The Gauss-Newton step (when `newton`) or the steepest-descent direction, [east, north].
    direction: (f64, f64),
    newton: bool,
    /// The normal matrix `[a00, a01, a11]` of the scaled gradients.
    normal: [f64; 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_distance_is_the_length_of_the_vectors_difference() {
        let o = Objective::or_unit_gaps([0.0, 30.0, 25_000.0], [0.0, 0.0, 20_000.0]);
        assert_eq!(o.field_distance_nt([0.0, 0.0, 20_000.0]), 0.0);
        assert!((o.field_distance_nt([0.0, 0.0, 20_100.0]) - 100.0).abs() < 1e-9);
        // A quarter turn of D at the same B_H: the chord of a right angle.
        assert!((o.field_distance_nt([90.0, 0.0, 20_000.0]) - 20_000.0 * 2f64.sqrt()).abs() < 1e-6);
        // Inclination adds the vertical: I of 45 degrees at B_H 20 000 is 20 000 nT down.
        assert!((o.field_distance_nt([0.0, 45.0, 20_000.0]) - 20_000.0).abs() < 1e-6);
    }

    #[test]
    fn f_is_three_at_the_start_and_zero_at_the_goal() {
        let start = [1.0, -50.0, 31_000.0];
        let goal = [1.2, -50.4, 31_200.0];
        let o = Objective::new(start, goal).unwrap();
        assert!((o.value(start) - 3.0).abs() < 1e-12);
        assert_eq!(o.value(goal), 0.0);
        assert!(Objective::new(start, [1.2, -50.0, 31_200.0]).is_none());
    }

    #[test]
    fn a_gap_floor_weighs_small_gaps_down_keeps_the_goal_at_zero_and_a_zero_floor_changes_nothing() {
        let start = [1.0, -50.0, 31_000.0];
        let goal = [1.02, -50.4, 31_200.0];
        let o = Objective::new(start, goal).unwrap();
        assert_eq!(o.with_gap_floor([0.0; 3]), o);
        let f = o.with_gap_floor([0.1, 0.05, 50.0]);
        assert_eq!(f.value(goal), 0.0);
        // D's gap of 0.02 deg is small against its floor of 0.1: its share of F at the start
        // falls from 1 to 0.02^2 / (0.02^2 + 0.1^2); B_H's 200 nT against 50 nT barely moves.
        let s = f.scaled_gaps(start);
        assert!((s[0] - 0.02 / 0.02f64.hypot(0.1)).abs() < 1e-9, "{s:?}");
        assert!((s[2] - 200.0 / 200.0f64.hypot(50.0)).abs() < 1e-9, "{s:?}");
        assert!(f.value(start) < 3.0);
    }

    #[test]
    fn on_a_linear_field_lambda_prime_points_at_the_goal() {
        // B(x, y) = B0 + G [x, y] (x east, y north, km); goal 30 km away at 40 degrees.
        let grad = crate::linear_field::GRADIENT;
        let at = |x: f64, y: f64| crate::linear_field::at([x, y]);
        let h = 40f64.to_radians();
        let (gx, gy) = (30.0 * h.cos(), 30.0 * h.sin());
        let o = Objective::new(at(0.0, 0.0), at(gx, gy)).unwrap();
        let lp = o.parallel_approach_heading(at(0.0, 0.0), &grad).unwrap();
        assert!((lp - h).abs() < 1e-9, "{} vs {}", lp.to_degrees(), h.to_degrees());
        // Halfway there it still points at the goal.
        let lp = o.parallel_approach_heading(at(gx / 2.0, gy / 2.0), &grad).unwrap();
        assert!((lp - h).abs() < 1e-9);
        // The Gauss-Newton step is the whole remaining displacement, from anywhere.
        for (x, y) in [(0.0, 0.0), (gx / 2.0, gy / 2.0), (-7.0, 12.0)] {
            let d = o.gauss_newton_step(at(x, y), &grad).unwrap();
            assert!((d[0] - (gx - x)).abs() < 1e-6 && (d[1] - (gy - y)).abs() < 1e-6, "{d:?} from ({x}, {y})");
        }
    }

    #[test]
    fn a_singular_gradient_falls_back_to_steepest_descent() {
        // All three gradients parallel (pointing east): only the east-west direction is known.
        let grad: Gradient = [[0.01, 0.0], [0.02, 0.0], [5.0, 0.0]];
        let o = Objective::new([0.0, 0.0, 0.0], [0.1, 0.2, 50.0]).unwrap();
        let lp = o.parallel_approach_heading([0.0, 0.0, 0.0], &grad).unwrap();
        assert!(lp.abs() < 1e-12, "expected east, got {}", lp.to_degrees());
        // The step is the minimum of the linearised F along east: x minimising
        // sum_i (1 - g_i x / gap_i)^2 = sum_i (1 - 0.1 x)^2, so x = 10 km.
        let d = o.gauss_newton_step([0.0, 0.0, 0.0], &grad).unwrap();
        assert!((d[0] - 10.0).abs() < 1e-9 && d[1].abs() < 1e-12, "{d:?}");
    }
}

//! The local field gradients estimated online from the vehicle's own readings, without a map:
//! a weighted least-squares plane `B_i(p) = a_i + g_i . p` per parameter, fitted to the readings
//! against the dead-reckoned position `p` (km east and north of the start, summed from the
//! vehicle's own headings and step lengths). Weights forget by distance flown: a reading taken
//! `memory_km` of path ago weighs `1/e` of a new one, so the plane follows a field whose
//! gradient turns over hundreds of kilometres, and creeping steps near the goal forget nothing.
//! Optionally ([`Memory::share`], [`GradientEstimate::scale_memory_to_goal`]) the memory is a
//! share of the distance to the goal that the fit itself predicts: a plane over the last few
//! kilometres near a goal among small-scale anomalies, where the field bends within a few steps,
//! and over a long path far from one, where they are small against the gaps.
//!
//! This is recursive least squares with exponential forgetting, kept as weighted sums: the
//! centred normal equations are solved in closed form (a 2 x 2 system shared by the three
//! parameters) whenever a gradient is asked for. Used by the map-free parallel-approach
//! controller (crate `baselines`) and, with `observation.gradient_estimate`, by the env to give
//! a learned policy the same estimate. It allocates nothing and is `Copy`.

use crate::grid::Gradient;
use crate::objective::Objective;

/// Readings whose positions span less than this ratio of eigenvalues are collinear: the
/// gradient across the line is unknown.
const MIN_SPREAD_RATIO: f64 = 1e-6;

/// The shortest memory [`GradientEstimate::scale_memory_to_goal`] sets unless told otherwise
/// ([`Memory::min_km`]), km: about a grid cell.
const MIN_MEMORY_KM: f64 = 1.0;

/// How a [`GradientEstimate`] forgets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Memory {
    /// A reading weighs `1/e` after this much path, km (with `share`, the longest memory).
    pub km: f64,
    /// If positive, the memory is this share of the distance to the goal the fit predicts (its
    /// Gauss-Newton step), within `min_km` ..= `km` (0: `km` always).
    pub share: f64,
    /// With `share`, the shortest memory, km (1 km unless set: about a grid cell). A longer
    /// one keeps a noisy sensor's readings from making the plane near the goal.
    pub min_km: f64,
}

impl Memory {
    /// Forgetting over `km` of path always.
    pub fn km(km: f64) -> Self {
        Self { km, share: 0.0, min_km: MIN_MEMORY_KM }
    }

    /// `[baselines]`' `parallel_memory_km`, `parallel_memory_share` and
    /// `parallel_memory_min_km`.
    pub fn of(cfg: &crate::config::BaselinesConfig) -> Self {
        Self { km: cfg.parallel_memory_km, share: cfg.parallel_memory_share, min_km: cfg.parallel_memory_min_km }
    }
}

/// The running fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientEstimate {
    memory: Memory,
    /// The memory now, km: `memory.km`, or with `memory.share` as last scaled.
    memory_km: f64,
    /// Path flown since the first reading, km.
    path_km: f64,
    /// Dead-reckoned position, km [east, north] of the first reading.
    position: [f64; 2],
    /// The first reading's values: the others are stored relative to it (smaller sums).
    origin: [f64; 3],
    readings: usize,
    /// Sum of weights.
    w: f64,
    /// Weighted sums of x, y, xx, xy, yy.
    p: [f64; 2],
    pp: [f64; 3],
    /// Weighted sums of v_i, x v_i, y v_i per parameter.
    v: [f64; 3],
    pv: [[f64; 2]; 3],
}

impl GradientEstimate {
    /// An empty fit that forgets as `memory` says.
    pub fn new(memory: Memory) -> Self {
        Self {
            memory,
            memory_km: memory.km,
            path_km: 0.0,
            position: [0.0; 2],
            origin: [0.0; 3],
            readings: 0,
            w: 0.0,
            p: [0.0; 2],
            pp: [0.0; 3],
            v: [0.0; 3],
            pv: [[0.0; 2]; 3],
        }
    }

    /// Forgets every reading (a new episode).
    pub fn clear(&mut self) {
        *self = Self::new(self.memory);
    }

    /// With [`Memory::share`], sets the memory to that share of the distance to `objective`'s
    /// goal that the fit predicts at the reading `values` (the Gauss-Newton step's length),
    /// within [`Memory::min_km`] ..= [`Memory::km`], for the moves that follow; unchanged while
    /// the fit has no gradient. Without a share, nothing.
    pub fn scale_memory_to_goal(&mut self, objective: &Objective, values: [f64; 3]) {
        if self.memory.share <= 0.0 {
            return;
        }
        if let Some([dx, dy]) = self.gradient().and_then(|g| objective.gauss_newton_step(values, &g)) {
            let longest = self.memory.km;
            self.memory_km = (self.memory.share * dx.hypot(dy)).clamp(self.memory.min_km.min(longest), longest);
        }
    }

    /// The memory now, km.
    pub fn memory_km(&self) -> f64 {
        self.memory_km
    }

    /// Readings taken so far.
    pub fn readings(&self) -> usize {
        self.readings
    }

    /// Path flown since the first reading, km: the base the fit rests on.
    pub fn path_km(&self) -> f64 {
        self.path_km
    }

    /// The vehicle moved `km` along `heading` (radians from east counter-clockwise): the
    /// dead-reckoned position advances and older readings fade.
    pub fn moved(&mut self, heading: f64, km: f64) {
        if !(km > 0.0 && km.is_finite()) {
            return;
        }
        let (sin, cos) = heading.sin_cos();
        self.path_km += km;
        self.position[0] += km * cos;
        self.position[1] += km * sin;
        let fade = (-km / self.memory_km).exp();
        self.w *= fade;
        self.p.iter_mut().chain(self.pp.iter_mut()).chain(self.v.iter_mut()).for_each(|s| *s *= fade);
        self.pv.iter_mut().flatten().for_each(|s| *s *= fade);
    }

    /// A reading of [D, I, B_H] at the current position.
    pub fn observe(&mut self, values: [f64; 3]) {
        if self.readings == 0 {
            self.origin = values;
        }
        self.readings += 1;
        let [x, y] = self.position;
        self.w += 1.0;
        self.p[0] += x;
        self.p[1] += y;
        self.pp[0] += x * x;
        self.pp[1] += x * y;
        self.pp[2] += y * y;
        for (i, value) in values.iter().enumerate() {
            let v = value - self.origin[i];
            self.v[i] += v;
            self.pv[i][0] += x * v;
            self.pv[i][1] += y * v;
        }
    }

    /// The fitted gradients, per km [east, north]; `None` until the readings span two
    /// dimensions.
    pub fn gradient(&self) -> Option<Gradient> {
        if self.readings < 3 {
            return None;
        }
        let w = self.w;
        let (mx, my) = (self.p[0] / w, self.p[1] / w);
        let cxx = self.pp[0] / w - mx * mx;
        let cxy = self.pp[1] / w - mx * my;
        let cyy = self.pp[2] / w - my * my;
        let det = cxx * cyy - cxy * cxy;
        let trace = cxx + cyy;
        if !(trace > 0.0 && det > MIN_SPREAD_RATIO * trace * trace) {
            return None;
        }
        let mut g = [[0.0; 2]; 3];
        for (i, gi) in g.iter_mut().enumerate() {
            let mv = self.v[i] / w;
            let sx = self.pv[i][0] / w - mx * mv;
            let sy = self.pv[i][1] / w - my * mv;
            *gi = [(cyy * sx - cxy * sy) / det, (cxx * sy - cxy * sx) / det];
        }
        g.iter().flatten().all(|v| v.is_finite()).then_some(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear_field::{GRADIENT as TRUE, at as linear};

    fn fly(e: &mut GradientEstimate, moves: &[(f64, f64)], quantum: f64) -> [f64; 2] {
        let mut p = [0.0, 0.0];
        e.observe(linear(p));
        for &(heading, km) in moves {
            p[0] += km * heading.cos();
            p[1] += km * heading.sin();
            e.moved(heading, km);
            // Readings rounded as a gridded map rounds them (to a cell of `quantum` km).
            let q = p.map(|c| if quantum > 0.0 { (c / quantum).round() * quantum } else { c });
            e.observe(linear(q));
        }
        p
    }

    #[test]
    fn collinear_readings_give_no_gradient_and_an_l_gives_the_exact_one() {
        let mut e = GradientEstimate::new(Memory::km(100.0));
        fly(&mut e, &[(0.3, 3.0)], 0.0);
        assert!(e.gradient().is_none(), "two readings");
        fly(&mut e, &[(0.3, 3.0)], 0.0);
        assert!(e.gradient().is_none(), "three readings on a line");
        let mut e = GradientEstimate::new(Memory::km(100.0));
        fly(&mut e, &[(0.3, 3.0), (0.3 + std::f64::consts::FRAC_PI_2, 3.0)], 0.0);
        let g = e.gradient().expect("an L spans the plane");
        for i in 0..3 {
            for k in 0..2 {
                assert!((g[i][k] - TRUE[i][k]).abs() < 1e-9 * (1.0 + TRUE[i][k].abs()), "{g:?}");
            }
        }
    }

    #[test]
    fn with_rounded_readings_the_estimate_converges_as_the_path_grows() {
        // A zigzag of 5 km legs; readings rounded to 1 km cells. The error (relative to the
        // gradient's norm) shrinks as the spread of the readings grows.
        let error = |legs: usize| {
            let mut e = GradientEstimate::new(Memory::km(1e9));
            let moves: Vec<(f64, f64)> = (0..legs).map(|k| (if k % 2 == 0 { 0.4 } else { 1.6 }, 5.0)).collect();
            fly(&mut e, &moves, 1.0);
            let g = e.gradient().unwrap();
            (0..3)
                .map(|i| {
                    let norm = TRUE[i][0].hypot(TRUE[i][1]);
                    (g[i][0] - TRUE[i][0]).hypot(g[i][1] - TRUE[i][1]) / norm
                })
                .fold(0.0, f64::max)
        };
        let (few, many) = (error(2), error(40));
        assert!(many < 0.05, "40 legs: relative error {many}");
        assert!(many < few, "error grows with readings: {few} -> {many}");
    }

    #[test]
    fn forgetting_follows_a_field_whose_gradient_changes() {
        // 200 km with one gradient, then 200 km with another: a short memory ends near the
        // new gradient, an unbounded one stays between the two.
        let run = |memory: f64| {
            let mut e = GradientEstimate::new(Memory::km(memory));
            let mut base = [0.0; 3];
            e.observe(base);
            for k in 0..80 {
                let g: Gradient = if k < 40 { TRUE } else { [[0.008, 0.0], [0.0, 0.02], [3.0, -2.0]] };
                let heading = if k % 2 == 0 { 0.2 } else { 1.4 };
                let d = [5.0 * f64::cos(heading), 5.0 * f64::sin(heading)];
                for i in 0..3 {
                    base[i] += g[i][0] * d[0] + g[i][1] * d[1];
                }
                e.moved(heading, 5.0);
                e.observe(base);
            }
            e.gradient().unwrap()[2]
        };
        let (short, long) = (run(30.0), run(1e9));
        assert!((short[0] - 3.0).abs() < 0.3 && (short[1] + 2.0).abs() < 0.3, "memory 30 km: {short:?}");
        assert!((long[0] - 3.0).abs() > 1.0, "unbounded memory: {long:?}");
    }

    #[test]
    fn a_memory_shared_with_the_distance_to_the_goal_shortens_as_the_goal_nears() {
        // A linear field and a goal 40 km east of the start: the fit's Gauss-Newton step is the
        // distance left, and the memory a quarter of it, within 1 km ..= 100 km.
        let goal = linear([40.0, 0.0]);
        let objective = Objective::or_unit_gaps(linear([0.0, 0.0]), goal);
        let mut e = GradientEstimate::new(Memory { share: 0.25, ..Memory::km(100.0) });
        let mut p = fly(&mut e, &[(0.0, 2.0), (std::f64::consts::FRAC_PI_2, 2.0)], 0.0);
        assert_eq!(e.memory_km(), 100.0, "not scaled yet");
        for (heading, km) in [(0.0, 0.0), (0.0, 20.0), (0.0, 19.0)] {
            if km > 0.0 {
                e.moved(heading, km);
                p[0] += km;
                e.observe(linear(p));
            }
            e.scale_memory_to_goal(&objective, linear(p));
            let left = (goal_distance(p) * 0.25).clamp(1.0, 100.0);
            assert!((e.memory_km() - left).abs() < 1e-6 * left, "at {p:?}: {} km, want {left}", e.memory_km());
        }
        let mut without = GradientEstimate::new(Memory::km(100.0));
        fly(&mut without, &[(0.0, 2.0), (std::f64::consts::FRAC_PI_2, 2.0)], 0.0);
        without.scale_memory_to_goal(&objective, linear(p));
        assert_eq!(without.memory_km(), 100.0, "no share, no change");
    }

    #[test]
    fn a_shared_memory_shortens_no_further_than_its_minimum() {
        // As above, flown to some 2 km from the goal: a quarter of the distance left is under
        // 1 km, so the memory is the minimum, 1 km unless set, 3 km when set to 3.
        let goal = linear([40.0, 0.0]);
        let objective = Objective::or_unit_gaps(linear([0.0, 0.0]), goal);
        let memory_near_the_goal = |memory: Memory| {
            let mut e = GradientEstimate::new(memory);
            let mut p = fly(&mut e, &[(0.0, 2.0), (std::f64::consts::FRAC_PI_2, 2.0)], 0.0);
            for km in [20.0, 17.0] {
                e.moved(0.0, km);
                p[0] += km;
                e.observe(linear(p));
                e.scale_memory_to_goal(&objective, linear(p));
            }
            assert!(goal_distance(p) < 4.0, "within 4 km of the goal: {p:?}");
            e.memory_km()
        };
        let shared = Memory { share: 0.25, ..Memory::km(100.0) };
        assert_eq!(memory_near_the_goal(shared), 1.0);
        assert_eq!(memory_near_the_goal(Memory { min_km: 3.0, ..shared }), 3.0);
    }

    fn goal_distance(p: [f64; 2]) -> f64 {
        (40.0 - p[0]).hypot(p[1])
    }
}

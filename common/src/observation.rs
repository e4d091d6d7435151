//! What the agent sees, as a fixed-size array (no allocation per step).
//!
//! Every mode uses fixed global normalisation constants, never per-region statistics:
//! generalisation across regions is the point.

use crate::config::{ObservationConfig, ObservationMode};

/// The longest observation of any mode (`direction_heading` with the gradient estimate or the
/// history).
pub const MAX_OBS_DIM: usize = 14;

/// Values the gradient estimate adds (`observation.gradient_estimate`).
pub const GRADIENT_ADVICE_DIM: usize = 5;

/// Values the previous reading adds (`observation.history`).
pub const HISTORY_DIM: usize = 5;

/// Lengths below this fraction of the longest step read as it (log of 0 is not a number).
const MIN_LENGTH_FRACTION: f64 = 1e-3;

/// Gap norms below this read as it (`direction_heading`'s log norm; 1e-3 of a typical 40 km gap
/// is about 40 m).
const MIN_GAP_NORM: f64 = 1e-3;

/// The physical range of [D deg, I deg, B_H nT] as read: D from -180 to 180, I from -90 to 90,
/// B_H from 0 to 100,000 nT (the Earth's horizontal field is at most about 42,000 nT, and no
/// world level adds more than a few thousand).
pub const FIELD_RANGE: [[f64; 2]; 3] = [[-180.0, 180.0], [-90.0, 90.0], [0.0, 100_000.0]];

/// What the map-free gradient estimate advises, for `observation.gradient_estimate`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GradientAdvice {
    /// The Gauss-Newton step of F on the estimated gradients, km [east, north]; `None` until
    /// the readings span two dimensions.
    pub step_km: Option<[f64; 2]>,
    /// The path the fit rests on, km.
    pub path_km: f64,
}

/// An observation; `as_slice()` gives the `dim()` values the policy consumes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    values: [f32; MAX_OBS_DIM],
    len: u8,
}

impl Observation {
    #[inline]
    pub fn as_slice(&self) -> &[f32] {
        &self.values[..self.len as usize]
    }

    #[inline]
    pub fn dim(&self) -> usize {
        self.len as usize
    }
}

/// Turns field values and the heading into an observation.
#[derive(Clone, Debug)]
pub struct ObservationEncoder {
    mode: ObservationMode,
    center: [f64; 3],
    inv_scale: [f64; 3],
    inv_gap_scale: [f64; 3],
    log_gap_max: f64,
    gradient_estimate: bool,
    history: bool,
    /// Lengths of the gradient advice and of the history's step are divided by this (the
    /// longest step, km).
    inv_length_scale: f64,
}

/// The previous reading and the step flown since, for `observation.history`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreviousReading {
    /// [D deg, I deg, B_H nT] as read then.
    pub values: [f64; 3],
    /// The step commanded since, km (0 at the start: the previous reading is the current one).
    pub step_km: f64,
}

impl ObservationEncoder {
    /// The encoder of `cfg`; the gradient advice's lengths are fractions of `max_step_km`.
    pub fn new(cfg: &ObservationConfig, max_step_km: f64) -> Self {
        Self {
            mode: cfg.mode,
            center: cfg.center,
            inv_scale: cfg.scale.map(|s| 1.0 / s),
            inv_gap_scale: cfg.gap_scale.map(|s| 1.0 / s),
            log_gap_max: cfg.log_gap_max.unwrap_or(f64::INFINITY),
            gradient_estimate: cfg.gradient_estimate,
            history: cfg.history,
            inv_length_scale: 1.0 / max_step_km,
        }
    }

    /// Whether observations carry the gradient advice (the env must keep an estimate).
    pub fn wants_gradient_advice(&self) -> bool {
        self.gradient_estimate
    }

    /// Whether observations carry the previous reading (the env must keep it).
    pub fn wants_history(&self) -> bool {
        self.history
    }

    /// The length of every observation of this mode.
    pub fn dim(&self) -> usize {
        let advice = if self.gradient_estimate { GRADIENT_ADVICE_DIM } else { 0 };
        let history = if self.history { HISTORY_DIM } else { 0 };
        advice
            + history
            + match self.mode {
                ObservationMode::Strict => 6,
                ObservationMode::Heading | ObservationMode::GapsHeading => 8,
                ObservationMode::DirectionHeading => 9,
            }
    }

    /// The range of each observation value, `(low, high)`, all finite: the standardised field
    /// values and gaps from the physical range of [D, I, B_H] ([`FIELD_RANGE`]), the rest
    /// from the encoding (a unit vector, the heading's cos and sin, a capped log, the advice's
    /// flags and logs).
    pub fn bounds(&self) -> Vec<(f32, f32)> {
        let ordered = |a: f64, b: f64| (a.min(b) as f32, a.max(b) as f32);
        let values: Vec<(f32, f32)> = (0..3)
            .map(|i| {
                let [lo, hi] = FIELD_RANGE[i];
                ordered((lo - self.center[i]) * self.inv_scale[i], (hi - self.center[i]) * self.inv_scale[i])
            })
            .collect();
        let gaps: Vec<(f32, f32)> = (0..3)
            .map(|i| {
                let span = FIELD_RANGE[i][1] - FIELD_RANGE[i][0];
                ordered(-span * self.inv_gap_scale[i], span * self.inv_gap_scale[i])
            })
            .collect();
        let unit = (-1.0, 1.0);
        // The log of the gaps' norm (floored, capped) and of a length's share of the longest step.
        let log_gap_max = if self.log_gap_max.is_finite() { self.log_gap_max } else { self.largest_log_gap() };
        let log_gap = (MIN_GAP_NORM.ln() as f32, log_gap_max as f32);
        let log_length = (MIN_LENGTH_FRACTION.ln() as f32, 0.0);
        let mut b = match self.mode {
            ObservationMode::Strict => [values.clone(), values].concat(),
            ObservationMode::Heading => [values.clone(), values, vec![unit; 2]].concat(),
            ObservationMode::GapsHeading => [values, gaps, vec![unit; 2]].concat(),
            ObservationMode::DirectionHeading => [values, vec![unit; 3], vec![log_gap], vec![unit; 2]].concat(),
        };
        if self.gradient_estimate {
            b.extend([(0.0, 1.0), unit, unit, log_length, log_length]);
        }
        if self.history {
            b.extend([unit, unit, unit, log_gap, log_length]);
        }
        b
    }

    /// The log of the largest gap norm the field's physical range allows (the bound of the
    /// log norm without `observation.log_gap_max`).
    fn largest_log_gap(&self) -> f64 {
        (0..3)
            .map(|i| ((FIELD_RANGE[i][1] - FIELD_RANGE[i][0]) * self.inv_gap_scale[i].abs()).powi(2))
            .sum::<f64>()
            .sqrt()
            .max(MIN_GAP_NORM)
            .ln()
    }

    /// Encodes `current` and `target` [D deg, I deg, B_H nT] and the heading (radians).
    #[inline]
    pub fn encode(&self, current: [f64; 3], target: [f64; 3], heading: f64) -> Observation {
        self.encode_with_heading(current, target, heading.sin_cos())
    }

    /// As [`ObservationEncoder::encode`], with the heading given as its (sin, cos).
    #[inline]
    pub fn encode_with_heading(&self, current: [f64; 3], target: [f64; 3], heading_sin_cos: (f64, f64)) -> Observation {
        self.encode_advised(current, target, heading_sin_cos, &GradientAdvice::default())
    }

    /// As [`ObservationEncoder::encode_with_heading`], with the gradient estimate's advice
    /// (used only with `observation.gradient_estimate`). Its five values, after the nine of
    /// `direction_heading`: 1 if there is an estimate (else 0 and the next three are 0); the
    /// cos and sin of the advised step's direction relative to the heading; the log of its
    /// length and of the fit's path, each as a fraction of the longest step within
    /// [1e-3, 1] (so everything beyond one step reads as one step).
    #[inline]
    pub fn encode_advised(&self, current: [f64; 3], target: [f64; 3], heading_sin_cos: (f64, f64), advice: &GradientAdvice) -> Observation {
        let mut v = [0.0f32; MAX_OBS_DIM];
        for i in 0..3 {
            v[i] = ((current[i] - self.center[i]) * self.inv_scale[i]) as f32;
        }
        let (s, c) = heading_sin_cos;
        match self.mode {
            ObservationMode::Strict | ObservationMode::Heading => {
                for i in 0..3 {
                    v[3 + i] = ((target[i] - self.center[i]) * self.inv_scale[i]) as f32;
                }
            }
            ObservationMode::GapsHeading => {
                for i in 0..3 {
                    v[3 + i] = ((target[i] - current[i]) * self.inv_gap_scale[i]) as f32;
                }
            }
            ObservationMode::DirectionHeading => {
                self.gap_direction_and_log_norm(current, target, &mut v[3..7]);
                v[7] = c as f32;
                v[8] = s as f32;
            }
        }
        if matches!(self.mode, ObservationMode::Heading | ObservationMode::GapsHeading) {
            v[6] = c as f32;
            v[7] = s as f32;
        }
        if self.gradient_estimate {
            let a = &mut v[9..9 + GRADIENT_ADVICE_DIM];
            if let Some([dx, dy]) = advice.step_km {
                let length = dx.hypot(dy);
                let (ux, uy) = if length > 0.0 { (dx / length, dy / length) } else { (0.0, 0.0) };
                a[0] = 1.0;
                a[1] = (ux * c + uy * s) as f32;
                a[2] = (c * uy - s * ux) as f32;
                a[3] = self.log_length(length);
            }
            a[4] = self.log_length(advice.path_km);
        }
        Observation { values: v, len: self.dim() as u8 }
    }

    /// As [`ObservationEncoder::encode_with_heading`], with the previous reading (used only
    /// with `observation.history`). Its five values, after the nine of `direction_heading`: the
    /// unit vector of the previous reading's scaled gaps to `target` and the log of their norm,
    /// then the log of the step since, as a fraction of the longest step within [1e-3, 1].
    #[inline]
    pub fn encode_with_history(
        &self,
        current: [f64; 3],
        target: [f64; 3],
        heading_sin_cos: (f64, f64),
        previous: &PreviousReading,
    ) -> Observation {
        let mut o = self.encode_with_heading(current, target, heading_sin_cos);
        if self.history {
            let h = &mut o.values[9..9 + HISTORY_DIM];
            self.gap_direction_and_log_norm(previous.values, target, &mut h[..4]);
            h[4] = self.log_length(previous.step_km);
        }
        o
    }

    /// The log of `km` as a fraction of the longest step, within [1e-3, 1] (everything beyond
    /// one step reads as one step).
    #[inline]
    fn log_length(&self, km: f64) -> f32 {
        (km * self.inv_length_scale).clamp(MIN_LENGTH_FRACTION, 1.0).ln() as f32
    }

    /// The unit vector of the scaled gaps from `current` to `target` and the log of their norm
    /// (floored at [`MIN_GAP_NORM`], capped at `observation.log_gap_max`), into `out[..4]`.
    #[inline]
    fn gap_direction_and_log_norm(&self, current: [f64; 3], target: [f64; 3], out: &mut [f32]) {
        let gaps = [0, 1, 2].map(|i| (target[i] - current[i]) * self.inv_gap_scale[i]);
        let norm = (gaps[0] * gaps[0] + gaps[1] * gaps[1] + gaps[2] * gaps[2]).sqrt();
        for i in 0..3 {
            out[i] = if norm > 0.0 { (gaps[i] / norm) as f32 } else { 0.0 };
        }
        out[3] = norm.max(MIN_GAP_NORM).ln().min(self.log_gap_max) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_have_their_documented_layout() {
        let mut cfg = ObservationConfig::default();
        let cur = [1.0, -48.0, 33_000.0];
        let tgt = [1.21, -47.52, 33_232.0];
        let o = ObservationEncoder::new(&cfg, 50.0).encode(cur, tgt, 0.0);
        assert_eq!(o.dim(), 8);
        assert!((o.as_slice()[0] - 0.2).abs() < 1e-6 && (o.as_slice()[6] - 1.0).abs() < 1e-6);
        cfg.mode = ObservationMode::Strict;
        assert_eq!(ObservationEncoder::new(&cfg, 50.0).encode(cur, tgt, 0.0).dim(), 6);
        cfg.mode = ObservationMode::GapsHeading;
        let o = ObservationEncoder::new(&cfg, 50.0).encode(cur, tgt, 0.0);
        for k in 3..6 {
            assert!((o.as_slice()[k] - 1.0).abs() < 1e-4, "{:?}", o.as_slice());
        }
        cfg.mode = ObservationMode::DirectionHeading;
        let o = ObservationEncoder::new(&cfg, 50.0).encode(cur, tgt, 0.0);
        assert_eq!(o.dim(), 9);
        for k in 3..6 {
            assert!((o.as_slice()[k] - 1.0 / 3f32.sqrt()).abs() < 1e-4, "{:?}", o.as_slice());
        }
        assert!((o.as_slice()[6] - 3f32.sqrt().ln()).abs() < 1e-4 && (o.as_slice()[7] - 1.0).abs() < 1e-6);
        // A cap on the log norm changes nothing below it and holds far goals at it.
        cfg.log_gap_max = Some(1.0);
        let capped = ObservationEncoder::new(&cfg, 50.0);
        assert_eq!(capped.encode(cur, tgt, 0.0), o);
        let far = [1.0 + 10.0 * 0.21, -48.0 + 10.0 * 0.48, 33_000.0 + 10.0 * 232.0];
        let f = capped.encode(cur, far, 0.0);
        assert_eq!(f.as_slice()[6], 1.0);
        assert!((f.as_slice()[3] - 1.0 / 3f32.sqrt()).abs() < 1e-4);
    }

    #[test]
    fn the_history_appends_the_previous_readings_gaps_and_the_step_since() {
        let cfg = ObservationConfig { mode: ObservationMode::DirectionHeading, history: true, ..Default::default() };
        let e = ObservationEncoder::new(&cfg, 50.0);
        let (cur, prev, tgt) = ([1.0, -48.0, 33_000.0], [0.9, -48.3, 32_900.0], [1.21, -47.52, 33_232.0]);
        let plain = ObservationEncoder::new(&ObservationConfig { history: false, ..cfg.clone() }, 50.0).encode(cur, tgt, 0.3);
        let o = e.encode_with_history(cur, tgt, f64::sin_cos(0.3), &PreviousReading { values: prev, step_km: 5.0 });
        assert_eq!(o.dim(), 14);
        assert_eq!(o.as_slice()[..9], plain.as_slice()[..9], "the first nine are direction_heading's");
        let of_previous = ObservationEncoder::new(&ObservationConfig { history: false, ..cfg }, 50.0).encode(prev, tgt, 0.3);
        assert_eq!(o.as_slice()[9..13], of_previous.as_slice()[3..7], "the previous reading's gap direction and log norm");
        assert!((o.as_slice()[13] - 0.1f32.ln()).abs() < 1e-6, "5 km of 50");
        let still = e.encode_with_history(cur, tgt, f64::sin_cos(0.3), &PreviousReading { values: cur, step_km: 0.0 });
        assert_eq!(still.as_slice()[9..13], still.as_slice()[3..7]);
        assert!((still.as_slice()[13] - 1e-3f32.ln()).abs() < 1e-6, "no step reads as the floor");
    }

    #[test]
    fn every_value_lies_within_its_bounds_and_every_bound_is_finite() {
        let (cur, tgt) = ([1.0, -48.0, 33_000.0], [1.9, -45.0, 35_000.0]);
        let advice = GradientAdvice { step_km: Some([30.0, -400.0]), path_km: 0.01 };
        for mode in [ObservationMode::Strict, ObservationMode::Heading, ObservationMode::GapsHeading, ObservationMode::DirectionHeading] {
            let direction = mode == ObservationMode::DirectionHeading;
            for (gradient_estimate, history, log_gap_max) in
                [(false, false, Some(1.25)), (direction, false, None), (false, direction, None), (false, direction, Some(1.25))]
            {
                let cfg = ObservationConfig { mode, gradient_estimate, history, log_gap_max, ..Default::default() };
                let e = ObservationEncoder::new(&cfg, 50.0);
                let bounds = e.bounds();
                assert_eq!(bounds.len(), e.dim(), "{mode:?}");
                let encode = |cur: [f64; 3], tgt: [f64; 3], heading: f64| {
                    if history {
                        e.encode_with_history(cur, tgt, f64::sin_cos(heading), &PreviousReading { values: tgt, step_km: 1e6 })
                    } else {
                        e.encode_advised(cur, tgt, f64::sin_cos(heading), &advice)
                    }
                };
                for heading in [0.0, 2.0, -2.5] {
                    let o = encode(cur, tgt, heading);
                    for (v, (lo, hi)) in o.as_slice().iter().zip(&bounds) {
                        assert!(lo <= v && v <= hi, "{mode:?}: {v} outside [{lo}, {hi}]");
                    }
                }
                assert!(bounds.iter().all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi), "{mode:?}: {bounds:?}");
                // The field's extremes, as current and as target, stay within them too.
                let [d, i, h] = FIELD_RANGE;
                for (cur, tgt) in [([d[0], i[0], h[0]], [d[1], i[1], h[1]]), ([d[1], i[1], h[1]], [d[0], i[0], h[0]])] {
                    let o = encode(cur, tgt, 1.0);
                    for (v, (lo, hi)) in o.as_slice().iter().zip(&bounds) {
                        assert!(lo <= v && v <= hi, "{mode:?} at the extremes: {v} outside [{lo}, {hi}]");
                    }
                    if history {
                        // The previous reading at the other extreme, the longest step beyond.
                        let o = e.encode_with_history(cur, tgt, f64::sin_cos(1.0), &PreviousReading { values: cur, step_km: 1e6 });
                        for (v, (lo, hi)) in o.as_slice().iter().zip(&bounds) {
                            assert!(lo <= v && v <= hi, "{mode:?}, history at the extremes: {v} outside [{lo}, {hi}]");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_gradient_advice_is_relative_to_the_heading_and_scale_free() {
        let cfg = ObservationConfig { mode: ObservationMode::DirectionHeading, gradient_estimate: true, ..Default::default() };
        let e = ObservationEncoder::new(&cfg, 50.0);
        assert_eq!(e.dim(), 14);
        let (cur, tgt) = ([1.0, -48.0, 33_000.0], [1.21, -47.52, 33_232.0]);
        let plain = ObservationEncoder::new(&ObservationConfig { gradient_estimate: false, ..cfg.clone() }, 50.0);
        // Heading north (pi/2); the advice points west, 10 km, over a 2.5 km path.
        let north = std::f64::consts::FRAC_PI_2.sin_cos();
        let o = e.encode_advised(cur, tgt, north, &GradientAdvice { step_km: Some([-10.0, 0.0]), path_km: 2.5 });
        assert_eq!(&o.as_slice()[..9], plain.encode_with_heading(cur, tgt, north).as_slice(), "the first nine as without");
        let a = &o.as_slice()[9..];
        assert_eq!(a[0], 1.0);
        assert!(a[1].abs() < 1e-6 && (a[2] - 1.0).abs() < 1e-6, "west is a left turn of 90 degrees: {a:?}");
        assert!((a[3] - 0.2f32.ln()).abs() < 1e-6 && (a[4] - 0.05f32.ln()).abs() < 1e-6, "{a:?}");
        // Beyond one step it reads as one step; no estimate reads as zeros.
        let far = e.encode_advised(cur, tgt, north, &GradientAdvice { step_km: Some([0.0, 400.0]), path_km: 0.0 });
        let want = [1.0, 1.0, 0.0, 0.0, MIN_LENGTH_FRACTION.ln() as f32];
        assert!(far.as_slice()[9..].iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6), "{:?}", far.as_slice());
        let none = e.encode_advised(cur, tgt, north, &GradientAdvice::default());
        assert_eq!(&none.as_slice()[9..13], &[0.0; 4]);
    }
}

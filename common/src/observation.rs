//! What the agent sees, as a fixed-size array (no allocation per step).
//!
//! Every mode uses fixed global normalisation constants, never per-region statistics:
//! generalisation across regions is the point.

use crate::config::{ObservationConfig, ObservationMode};

/// The longest observation of any mode.
pub const MAX_OBS_DIM: usize = 9;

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
}

impl ObservationEncoder {
    pub fn new(cfg: &ObservationConfig) -> Self {
        Self {
            mode: cfg.mode,
            center: cfg.center,
            inv_scale: cfg.scale.map(|s| 1.0 / s),
            inv_gap_scale: cfg.gap_scale.map(|s| 1.0 / s),
            log_gap_max: cfg.log_gap_max.unwrap_or(f64::INFINITY),
        }
    }

    /// The length of every observation of this mode.
    pub fn dim(&self) -> usize {
        match self.mode {
            ObservationMode::Strict => 6,
            ObservationMode::Heading | ObservationMode::GapsHeading => 8,
            ObservationMode::DirectionHeading => 9,
        }
    }

    /// Encodes `current` and `target` [D deg, I deg, B_H nT] and the heading (radians).
    #[inline]
    pub fn encode(&self, current: [f64; 3], target: [f64; 3], heading: f64) -> Observation {
        self.encode_with_heading(current, target, heading.sin_cos())
    }

    /// As [`ObservationEncoder::encode`], with the heading given as its (sin, cos).
    #[inline]
    pub fn encode_with_heading(&self, current: [f64; 3], target: [f64; 3], heading_sin_cos: (f64, f64)) -> Observation {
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
                let gaps = [0, 1, 2].map(|i| (target[i] - current[i]) * self.inv_gap_scale[i]);
                let norm = (gaps[0] * gaps[0] + gaps[1] * gaps[1] + gaps[2] * gaps[2]).sqrt();
                for i in 0..3 {
                    v[3 + i] = if norm > 0.0 { (gaps[i] / norm) as f32 } else { 0.0 };
                }
                // log of the norm; 1e-3 of a typical 40 km gap is about 40 m.
                v[6] = norm.max(1e-3).ln().min(self.log_gap_max) as f32;
                v[7] = c as f32;
                v[8] = s as f32;
            }
        }
        if matches!(self.mode, ObservationMode::Heading | ObservationMode::GapsHeading) {
            v[6] = c as f32;
            v[7] = s as f32;
        }
        Observation { values: v, len: self.dim() as u8 }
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
        let o = ObservationEncoder::new(&cfg).encode(cur, tgt, 0.0);
        assert_eq!(o.dim(), 8);
        assert!((o.as_slice()[0] - 0.2).abs() < 1e-6 && (o.as_slice()[6] - 1.0).abs() < 1e-6);
        cfg.mode = ObservationMode::Strict;
        assert_eq!(ObservationEncoder::new(&cfg).encode(cur, tgt, 0.0).dim(), 6);
        cfg.mode = ObservationMode::GapsHeading;
        let o = ObservationEncoder::new(&cfg).encode(cur, tgt, 0.0);
        for k in 3..6 {
            assert!((o.as_slice()[k] - 1.0).abs() < 1e-4, "{:?}", o.as_slice());
        }
        cfg.mode = ObservationMode::DirectionHeading;
        let o = ObservationEncoder::new(&cfg).encode(cur, tgt, 0.0);
        assert_eq!(o.dim(), 9);
        for k in 3..6 {
            assert!((o.as_slice()[k] - 1.0 / 3f32.sqrt()).abs() < 1e-4, "{:?}", o.as_slice());
        }
        assert!((o.as_slice()[6] - 3f32.sqrt().ln()).abs() < 1e-4 && (o.as_slice()[7] - 1.0).abs() < 1e-6);
        // A cap on the log norm changes nothing below it and holds far goals at it.
        cfg.log_gap_max = Some(1.0);
        let capped = ObservationEncoder::new(&cfg);
        assert_eq!(capped.encode(cur, tgt, 0.0), o);
        let far = [1.0 + 10.0 * 0.21, -48.0 + 10.0 * 0.48, 33_000.0 + 10.0 * 232.0];
        let f = capped.encode(cur, far, 0.0);
        assert_eq!(f.as_slice()[6], 1.0);
        assert!((f.as_slice()[3] - 1.0 / 3f32.sqrt()).abs() < 1e-4);
    }
}

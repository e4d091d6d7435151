//! The static field beyond the main field: WMMHR's crust and the anomaly field, summed, as the
//! grid builder adds it to every node. Static in time, so it lives in the cached grid, and a
//! method that reads the map (a survey) reads it too.

use super::anomalies::AnomalyField;
use super::lithosphere::{CrustGrid, InternalCoefficients};
use crate::config::WorldConfig;
use crate::region::Bounds;

/// The crust over some bounds.
pub struct Crust {
    lithosphere: Option<CrustGrid>,
    anomalies: Option<AnomalyField>,
}

impl Crust {
    /// The key a grid with this crust is cached under, or `None` without a crust (the grid is
    /// then the main field's, cached as before).
    pub fn key(cfg: &WorldConfig) -> Option<String> {
        if !cfg.has_crust() {
            return None;
        }
        let l = &cfg.lithosphere;
        let a = &cfg.anomalies;
        let litho = if l.enabled { format!("wmmhr{}-{}s{}", l.min_degree, l.max_degree, l.synthesis_cell_deg) } else { "none".into() };
        Some(format!(
            "{litho};anom{}r{}-{}d{}l{};seed{}",
            a.amplitude_nt, a.correlation_km[0], a.correlation_km[1], a.density, a.local_nt, cfg.seed
        ))
    }

    /// The crust of `cfg` over `bounds`, read `altitude_km` above the ellipsoid.
    pub fn new(cfg: &WorldConfig, bounds: Bounds, altitude_km: f64) -> Self {
        let l = &cfg.lithosphere;
        let lithosphere = l.enabled.then(|| {
            let coeffs = InternalCoefficients::wmmhr_band(l.min_degree, l.max_degree);
            CrustGrid::synthesise(&coeffs, bounds, l.synthesis_cell_deg, altitude_km)
        });
        let a = &cfg.anomalies;
        let anomalies = (a.amplitude_nt > 0.0 || a.local_nt > 0.0).then(|| AnomalyField::new(a, cfg.seed, bounds, altitude_km));
        Self { lithosphere, anomalies }
    }

    /// WMMHR's crust at a point, north-east-down, nT (zero when off).
    pub fn lithosphere_at(&self, lon: f64, lat: f64) -> [f64; 3] {
        self.lithosphere.as_ref().map_or([0.0; 3], |g| g.at(lon, lat))
    }

    /// The anomaly field at a point (zero when off).
    pub fn anomalies_at(&self, lon: f64, lat: f64) -> [f64; 3] {
        self.anomalies.as_ref().map_or([0.0; 3], |a| a.at(lon, lat))
    }

    /// Both, summed.
    pub fn at(&self, lon: f64, lat: f64) -> [f64; 3] {
        let (a, b) = (self.lithosphere_at(lon, lat), self.anomalies_at(lon, lat));
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
}

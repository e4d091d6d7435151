//! A magnetic storm: a Dst profile in time, and its field on the ground.
//!
//! - The profile: a sudden commencement (`sc_nt`, held `sc_hours`), a main phase falling
//!   linearly to `dst_min_nt` over `main_phase_h`, and an exponential recovery with e-folding
//!   time `tau_h` (Burton et al. 1975), or in two halves with `tau_h` and `slow_tau_h`.
//! - The ground field, on the ring-current approximation (a field uniform along the dipole
//!   axis, a share Q induced in the Earth; Langel & Estes 1985): along magnetic north
//!   `dX_m = Dst cos(lat_m)`, down `dZ = -Dst (1 - 2Q) / (1 + Q) sin(lat_m)`, east 0.
//! - Options: substorm bays (negative in X_m, about an hour each, during the main phase and the
//!   first recovery) and Pc5 pulsations.
//!
//! The onset, the bays and the pulsations' period and phase are drawn per task ([`StormDraw`]).

use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use super::geomagnetic::{GeomagneticFrame, GeomagneticTable};
use crate::config::StormConfig;
use crate::geo::Fix;

/// Bays per storm, at most.
pub const MAX_BAYS: usize = 6;

/// One task's storm: when it starts and its bays and pulsations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StormDraw {
    /// Hours after the task's start (negative: before it).
    pub onset_h: f64,
    /// Bays: start (hours after the onset) and depth, nT (negative), unused ones with depth 0.
    pub bays: [(f64, f64); MAX_BAYS],
    /// Pc5: period, hours, and phase, radians.
    pub pc5_period_h: f64,
    pub pc5_phase: f64,
}

impl StormDraw {
    pub fn draw(cfg: &StormConfig, rng: &mut Pcg64Mcg) -> Self {
        let [a, b] = cfg.onset_window_h;
        let onset_h = if b > a { rng.random_range(a..b) } else { a };
        let active_h = cfg.main_phase_h + cfg.tau_h;
        let mut bays = [(0.0, 0.0); MAX_BAYS];
        if cfg.bay_nt > 0.0 {
            for bay in bays.iter_mut() {
                *bay = (cfg.sc_hours + rng.random_range(0.0..active_h), -cfg.bay_nt * rng.random_range(0.3..1.0));
            }
        }
        Self {
            onset_h,
            bays,
            pc5_period_h: rng.random_range(150.0..600.0) / 3600.0,
            pc5_phase: rng.random_range(0.0..std::f64::consts::TAU),
        }
    }
}

/// Dst, nT, `t_h` hours after the onset.
pub fn dst(cfg: &StormConfig, t_h: f64) -> f64 {
    if t_h < 0.0 {
        return 0.0;
    }
    if t_h < cfg.sc_hours {
        return cfg.sc_nt;
    }
    let main_end = cfg.sc_hours + cfg.main_phase_h;
    if t_h < main_end {
        let f = (t_h - cfg.sc_hours) / cfg.main_phase_h;
        return cfg.sc_nt + (cfg.dst_min_nt - cfg.sc_nt) * f;
    }
    let dt = t_h - main_end;
    if cfg.slow_tau_h > 0.0 {
        cfg.dst_min_nt * 0.5 * ((-dt / cfg.tau_h).exp() + (-dt / cfg.slow_tau_h).exp())
    } else {
        cfg.dst_min_nt * (-dt / cfg.tau_h).exp()
    }
}

/// The storm's field at a point, geodetic north-east-down, nT, `t_h` hours after the onset.
pub fn ground_field(cfg: &StormConfig, draw: &StormDraw, frame: &GeomagneticFrame, lon: f64, lat: f64, t_h: f64) -> [f64; 3] {
    match StormNow::of(cfg, draw, t_h) {
        Some(now) => now.at(&StormSite::of(cfg, frame, lon, lat)),
        None => [0.0; 3],
    }
}

/// What of a storm's ground field depends on the place alone: the magnetic latitude's sine and
/// cosine, the bays' reach there, and magnetic north's bearing (kept by what reads one place
/// again and again, such as a reference station).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StormSite {
    sin_lat_m: f64,
    cos_lat_m: f64,
    bay_reach: f64,
    sin_bearing: f64,
    cos_bearing: f64,
}

impl StormSite {
    pub fn of(cfg: &StormConfig, frame: &GeomagneticFrame, lon: f64, lat: f64) -> Self {
        Self::from_sines(cfg, frame.latitude_and_north_sines(lon, lat))
    }

    /// The site of a vehicle's fix, from the sine and cosine of its latitude that the fix keeps.
    pub fn at_fix(cfg: &StormConfig, frame: &GeomagneticFrame, fix: &Fix) -> Self {
        Self::from_sines(cfg, frame.latitude_and_north_sines_at(fix.pos.lon, fix.sin_lat, fix.cos_lat))
    }

    /// [`Self::at_fix`] from the frame's `table`.
    pub fn from_table(cfg: &StormConfig, table: &GeomagneticTable, fix: &Fix) -> Self {
        Self::from_sines(cfg, table.sines(fix.pos.lon, fix.pos.lat))
    }

    fn from_sines(cfg: &StormConfig, [sin_lat_m, cos_lat_m, sin_bearing, cos_bearing]: [f64; 4]) -> Self {
        // Bays reach full size poleward of the configured magnetic latitude (without bays the
        // reach multiplies zero).
        let bay_reach = if cfg.bay_nt > 0.0 {
            let lat_deg = sin_lat_m.asin().to_degrees().abs();
            if lat_deg >= cfg.bay_min_magnetic_lat_deg { 1.0 } else { (-(cfg.bay_min_magnetic_lat_deg - lat_deg) / 10.0).exp() }
        } else {
            1.0
        };
        Self { sin_lat_m, cos_lat_m, bay_reach, sin_bearing, cos_bearing }
    }
}

/// What of a storm's ground field depends on the time alone, shared by every place read then:
/// Dst and the ground's factors for it, the bays' sum and the pulsations, nT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StormNow {
    dst_nt: f64,
    /// `-(1 - 2Q) / (1 + Q)`, the down component's factor.
    down: f64,
    /// The bays' sum in magnetic north at full reach.
    bays_nt: f64,
    /// Pc5 along magnetic north and east.
    pc5_nt: [f64; 2],
}

impl StormNow {
    /// The storm `t_h` hours after its onset, or `None` before it.
    pub fn of(cfg: &StormConfig, draw: &StormDraw, t_h: f64) -> Option<Self> {
        if t_h < 0.0 {
            return None;
        }
        let q = cfg.induced_share;
        // Bays: a sin² pulse of one hour each.
        let bays_nt = draw
            .bays
            .iter()
            .filter(|&&(start, depth)| depth != 0.0 && (0.0..1.0).contains(&(t_h - start)))
            .map(|&(start, depth)| depth * (std::f64::consts::PI * (t_h - start)).sin().powi(2))
            .sum();
        let mut pc5_nt = [0.0; 2];
        if cfg.pc5_nt > 0.0 && t_h < cfg.sc_hours + cfg.main_phase_h + cfg.tau_h {
            let w = std::f64::consts::TAU * t_h / draw.pc5_period_h + draw.pc5_phase;
            pc5_nt = [cfg.pc5_nt * w.sin(), 0.5 * cfg.pc5_nt * w.cos()];
        }
        Some(Self { dst_nt: dst(cfg, t_h), down: -(1.0 - 2.0 * q) / (1.0 + q), bays_nt, pc5_nt })
    }

    /// The field at `site`, geodetic north-east-down, nT.
    pub fn at(&self, site: &StormSite) -> [f64; 3] {
        let x_m = self.dst_nt * site.cos_lat_m + self.bays_nt * site.bay_reach + self.pc5_nt[0];
        let y_m = self.pc5_nt[1];
        let z = self.dst_nt * self.down * site.sin_lat_m;
        let (s, c) = (site.sin_bearing, site.cos_bearing);
        [x_m * c - y_m * s, x_m * s + y_m * c, z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_commences_falls_to_its_minimum_and_recovers() {
        let c = StormConfig { enabled: true, ..StormConfig::default() };
        assert_eq!(dst(&c, -1.0), 0.0);
        assert_eq!(dst(&c, 0.5), c.sc_nt);
        let t_min = c.sc_hours + c.main_phase_h;
        assert!((dst(&c, t_min) - c.dst_min_nt).abs() < 1e-9);
        assert!((dst(&c, t_min + c.tau_h) - c.dst_min_nt / std::f64::consts::E).abs() < 1e-9);
        let two = StormConfig { slow_tau_h: 30.0, ..c.clone() };
        assert!(dst(&two, t_min + 20.0) < dst(&c, t_min + 20.0), "the slow half recovers later");
    }

    #[test]
    fn the_ground_field_follows_the_ring_current_approximation() {
        let c = StormConfig { enabled: true, ..StormConfig::default() };
        let frame = GeomagneticFrame::new(80.0_f64.to_radians(), -72.0_f64.to_radians());
        let draw = StormDraw { onset_h: 0.0, bays: [(0.0, 0.0); MAX_BAYS], pc5_period_h: 0.1, pc5_phase: 0.0 };
        let t = c.sc_hours + c.main_phase_h;
        let b = ground_field(&c, &draw, &frame, 115.0, -25.0, t);
        let (lat_m, _) = frame.latitude_and_north(115.0, -25.0);
        let horizontal = b[0].hypot(b[1]);
        assert!((horizontal - (c.dst_min_nt * lat_m.cos()).abs()).abs() < 1e-9);
        let want_z = -c.dst_min_nt * (1.0 - 2.0 * 0.3) / 1.3 * lat_m.sin();
        assert!((b[2] - want_z).abs() < 1e-9, "{} vs {want_z}", b[2]);
    }
}

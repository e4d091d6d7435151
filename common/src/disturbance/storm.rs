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

use super::geomagnetic::GeomagneticFrame;
use crate::config::StormConfig;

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
    if t_h < 0.0 {
        return [0.0; 3];
    }
    let (lat_m, bearing) = frame.latitude_and_north(lon, lat);
    let d = dst(cfg, t_h);
    let q = cfg.induced_share;
    let mut x_m = d * lat_m.cos();
    let z = -d * (1.0 - 2.0 * q) / (1.0 + q) * lat_m.sin();
    // Bays: a sin² pulse of one hour, full size poleward of the configured magnetic latitude.
    let lat_deg = lat_m.to_degrees().abs();
    let reach = if lat_deg >= cfg.bay_min_magnetic_lat_deg { 1.0 } else { (-(cfg.bay_min_magnetic_lat_deg - lat_deg) / 10.0).exp() };
    for &(start, depth) in &draw.bays {
        let u = t_h - start;
        if depth != 0.0 && (0.0..1.0).contains(&u) {
            x_m += depth * reach * (std::f64::consts::PI * u).sin().powi(2);
        }
    }
    let mut y_m = 0.0;
    if cfg.pc5_nt > 0.0 && t_h < cfg.sc_hours + cfg.main_phase_h + cfg.tau_h {
        let w = std::f64::consts::TAU * t_h / draw.pc5_period_h + draw.pc5_phase;
        x_m += cfg.pc5_nt * w.sin();
        y_m += 0.5 * cfg.pc5_nt * w.cos();
    }
    let (s, c) = bearing.sin_cos();
    [x_m * c - y_m * s, x_m * s + y_m * c, z]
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

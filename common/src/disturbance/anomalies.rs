//! The crust's short wavelengths: a seeded random field of buried magnetic dipoles. A dipole's
//! field is the gradient of a potential, so the anomaly is physically consistent (curl-free
//! above the sources), and an anomaly is about as wide as its source is deep: the depths set the
//! correlation length.
//!
//! Dipoles are drawn per 1 x 1 degree tile from a stream named by `world.seed` and the tile, so
//! every grid (a region's, the map's) sees the same crust where they overlap, whatever its
//! bounds. Each dipole acts within five depths of itself (beyond that its share of the mean
//! square field is under 0.2%).
//!
//! Scale: for dipoles of random orientation at density `rho` (per km²) and depth `d`, the mean
//! square of |B| at the surface is `rho * K^2 * pi * E[d^-4]` (the integral of `2 / r^6` over the
//! plane), so the dipoles' strength `K` (nT km³) is set from `world.anomalies.amplitude_nt`
//! in closed form.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::config::AnomalyConfig;
use crate::exploration::gaussian;
use crate::geo::EARTH_RADIUS_KM;
use crate::region::Bounds;
use crate::seed_streams::SeedStreams;

/// One buried dipole.
#[derive(Clone, Copy, Debug)]
struct Dipole {
    lon: f64,
    lat: f64,
    depth_km: f64,
    /// cos of its latitude: the point's east offset is measured at the dipole's latitude, so
    /// that each dipole's field is exactly the gradient of its potential in one local frame.
    cos_lat: f64,
    /// Strength times the unit moment, north-east-down, nT km³.
    moment: [f64; 3],
}

/// Local anomalies: one per this many km² on average.
const LOCAL_AREA_KM2: f64 = 100_000.0;
/// A dipole acts within this many of its depths.
const REACH_DEPTHS: f64 = 5.0;
/// Side of the bins dipoles are sorted into for the look-up, degrees.
const BIN_DEG: f64 = 0.25;

/// The anomaly field over some bounds.
pub struct AnomalyField {
    lon0: f64,
    lat0: f64,
    nx: usize,
    ny: usize,
    /// Dipoles per bin, row-major.
    bins: Vec<Vec<Dipole>>,
    reach_km: f64,
    altitude_km: f64,
}

impl AnomalyField {
    /// The dipoles of `seed` that act on `bounds`, read `altitude_km` above the surface.
    pub fn new(cfg: &AnomalyConfig, seed: u64, bounds: Bounds, altitude_km: f64) -> Self {
        let [d0, d1] = cfg.correlation_km;
        let deepest = if cfg.amplitude_nt > 0.0 { d1 } else { 3.0 };
        let reach_km = REACH_DEPTHS * (deepest + altitude_km.max(0.0));
        let margin_lat = reach_km / EARTH_RADIUS_KM.to_radians();
        let widest = bounds.lat[0].abs().max(bounds.lat[1].abs()).min(85.0).to_radians().cos();
        let margin_lon = margin_lat / widest;
        let lon0 = bounds.lon[0] - margin_lon;
        let lat0 = bounds.lat[0] - margin_lat;
        let nx = ((bounds.lon[1] + margin_lon - lon0) / BIN_DEG).ceil() as usize + 1;
        let ny = ((bounds.lat[1] + margin_lat - lat0) / BIN_DEG).ceil() as usize + 1;
        let mut bins = vec![Vec::new(); nx * ny];
        let strength = regular_strength(cfg);
        let streams = SeedStreams::new(seed);
        for tile_lat in (lat0.floor() as i64)..=((lat0 + ny as f64 * BIN_DEG).ceil() as i64) {
            for tile_lon in (lon0.floor() as i64)..=((lon0 + nx as f64 * BIN_DEG).ceil() as i64) {
                for d in tile_dipoles(cfg, strength, &streams, tile_lon, tile_lat, d0, d1) {
                    let (bx, by) = ((d.lon - lon0) / BIN_DEG, (d.lat - lat0) / BIN_DEG);
                    if bx >= 0.0 && by >= 0.0 && (bx as usize) < nx && (by as usize) < ny {
                        bins[by as usize * nx + bx as usize].push(d);
                    }
                }
            }
        }
        Self { lon0, lat0, nx, ny, bins, reach_km, altitude_km }
    }

    /// The anomaly at a point, north-east-down, nT.
    pub fn at(&self, lon: f64, lat: f64) -> [f64; 3] {
        let km_per_deg = EARTH_RADIUS_KM.to_radians();
        let cos_lat = lat.to_radians().cos();
        let reach_lat = self.reach_km / km_per_deg;
        let reach_lon = reach_lat / cos_lat.max(0.05);
        let bx = |l: f64| ((l - self.lon0) / BIN_DEG).floor().clamp(0.0, (self.nx - 1) as f64) as usize;
        let by = |l: f64| ((l - self.lat0) / BIN_DEG).floor().clamp(0.0, (self.ny - 1) as f64) as usize;
        let mut b = [0.0; 3];
        for j in by(lat - reach_lat)..=by(lat + reach_lat) {
            for i in bx(lon - reach_lon)..=bx(lon + reach_lon) {
                for d in &self.bins[j * self.nx + i] {
                    let north = (lat - d.lat) * km_per_deg;
                    let east = (lon - d.lon) * km_per_deg * d.cos_lat;
                    let up = d.depth_km + self.altitude_km;
                    let r2 = north * north + east * east + up * up;
                    if r2 > (REACH_DEPTHS * up).powi(2) {
                        continue;
                    }
                    // From the dipole to the point, north-east-down: the point is above it.
                    let r = [north, east, -up];
                    let inv_r = 1.0 / r2.sqrt();
                    let m = d.moment;
                    let mr = (m[0] * r[0] + m[1] * r[1] + m[2] * r[2]) * inv_r;
                    let inv_r3 = inv_r * inv_r * inv_r;
                    for k in 0..3 {
                        b[k] += (3.0 * mr * r[k] * inv_r - m[k]) * inv_r3;
                    }
                }
            }
        }
        b
    }
}

/// `K` of the regular dipoles, nT km³: the closed form of the module's header.
fn regular_strength(cfg: &AnomalyConfig) -> f64 {
    if cfg.amplitude_nt <= 0.0 {
        return 0.0;
    }
    let [a, b] = cfg.correlation_km;
    let mean_inv_d4 = if b - a < 1e-9 { a.powi(-4) } else { (a.powi(-3) - b.powi(-3)) / (3.0 * (b - a)) };
    let rho = cfg.density / 10_000.0;
    let reach = 1.0 - 1.0 / (1.0 + REACH_DEPTHS * REACH_DEPTHS).powi(2);
    cfg.amplitude_nt / (rho * std::f64::consts::PI * mean_inv_d4 * reach).sqrt()
}

/// The dipoles of one 1 x 1 degree tile: regular ones (count by random rounding of the
/// expected number, so the density holds on average) and local ones.
fn tile_dipoles(cfg: &AnomalyConfig, strength: f64, streams: &SeedStreams, lon: i64, lat: i64, d0: f64, d1: f64) -> Vec<Dipole> {
    let mut rng = Pcg64Mcg::seed_from_u64(streams.named(&format!("anomaly-tile/{lon}/{lat}")));
    let km = EARTH_RADIUS_KM.to_radians();
    let area_km2 = km * km * ((lat as f64 + 0.5).to_radians().cos()).abs();
    let mut out = Vec::new();
    let mut draw = |rng: &mut Pcg64Mcg, expected: f64, depth: (f64, f64), k: &dyn Fn(&mut Pcg64Mcg, f64) -> f64| {
        let count = expected.floor() as usize + usize::from(rng.random_range(0.0..1.0) < expected.fract());
        for _ in 0..count {
            let depth_km = depth.0 + (depth.1 - depth.0) * rng.random_range(0.0..1.0);
            let dir = unit_vector(rng);
            let s = k(rng, depth_km);
            let (dlon, dlat) = (lon as f64 + rng.random_range(0.0..1.0), lat as f64 + rng.random_range(0.0..1.0));
            out.push(Dipole { lon: dlon, lat: dlat, cos_lat: dlat.to_radians().cos(), depth_km, moment: dir.map(|c| c * s) });
        }
    };
    if strength > 0.0 {
        draw(&mut rng, cfg.density * area_km2 / 10_000.0, (d0, d1), &|_, _| strength);
    }
    if cfg.local_nt > 0.0 {
        // The peak directly above a vertical dipole is 2K/d³.
        let peak = cfg.local_nt;
        draw(&mut rng, area_km2 / LOCAL_AREA_KM2, (1.0, 3.0), &|rng, d| peak * rng.random_range(0.3..1.0) * d.powi(3) / 2.0);
    }
    out
}

/// A direction uniform on the sphere.
fn unit_vector(rng: &mut Pcg64Mcg) -> [f64; 3] {
    loop {
        let v = [gaussian(rng), gaussian(rng), gaussian(rng)];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n > 1e-9 {
            return v.map(|c| c / n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The anomaly on every node of a grid, row-major.
    fn on_nodes(f: &AnomalyField, lon0: f64, lat0: f64, cell_deg: f64, nx: usize, ny: usize) -> Vec<[f64; 3]> {
        (0..ny).flat_map(|j| (0..nx).map(move |i| f.at(lon0 + i as f64 * cell_deg, lat0 + j as f64 * cell_deg))).collect()
    }

    fn cfg(amplitude_nt: f64) -> AnomalyConfig {
        AnomalyConfig { amplitude_nt, ..AnomalyConfig::default() }
    }

    #[test]
    fn the_rms_is_near_the_configured_amplitude() {
        let b = Bounds::new([100.0, 104.0], [-22.0, -18.0]);
        let field = AnomalyField::new(&cfg(50.0), 7, b, 0.0);
        let v = on_nodes(&field, 100.0, -22.0, 0.05, 81, 81);
        let rms = (v.iter().map(|b| b.iter().map(|c| c * c).sum::<f64>()).sum::<f64>() / v.len() as f64).sqrt();
        assert!((35.0..65.0).contains(&rms), "rms {rms} nT for 50 nT asked");
    }

    #[test]
    fn grids_of_different_bounds_agree_where_they_overlap() {
        let small = AnomalyField::new(&cfg(50.0), 3, Bounds::new([100.0, 101.0], [-20.0, -19.0]), 0.0);
        let large = AnomalyField::new(&cfg(50.0), 3, Bounds::new([98.0, 104.0], [-23.0, -17.0]), 0.0);
        let other_seed = AnomalyField::new(&cfg(50.0), 4, Bounds::new([100.0, 101.0], [-20.0, -19.0]), 0.0);
        let p = (100.37, -19.41);
        assert_eq!(small.at(p.0, p.1), large.at(p.0, p.1));
        assert_ne!(small.at(p.0, p.1), other_seed.at(p.0, p.1));
    }

    #[test]
    fn the_field_is_curl_free_above_its_sources() {
        // dB_north/d_east == dB_east/d_north for the gradient of a potential.
        let f = AnomalyField::new(&cfg(80.0), 11, Bounds::new([100.0, 102.0], [-21.0, -19.0]), 0.0);
        let (lon, lat, h) = (101.0, -20.0, 1e-4);
        let km = EARTH_RADIUS_KM.to_radians();
        let d_east = (f.at(lon + h, lat)[0] - f.at(lon - h, lat)[0]) / (2.0 * h * km * lat.to_radians().cos());
        let d_north = (f.at(lon, lat + h)[1] - f.at(lon, lat - h)[1]) / (2.0 * h * km);
        assert!((d_east - d_north).abs() < 0.02 * (d_east.abs() + d_north.abs()) + 1e-3, "{d_east} vs {d_north}");
    }

    #[test]
    fn local_anomalies_reach_their_size() {
        let c = AnomalyConfig { local_nt: 1000.0, ..AnomalyConfig::default() };
        let f = AnomalyField::new(&c, 5, Bounds::new([100.0, 110.0], [-25.0, -15.0]), 0.0);
        let v = on_nodes(&f, 100.0, -25.0, 0.01, 1001, 1001);
        let peak = v.iter().map(|b| b.iter().map(|c| c * c).sum::<f64>().sqrt()).fold(0.0, f64::max);
        assert!((250.0..2500.0).contains(&peak), "peak {peak} nT");
    }
}

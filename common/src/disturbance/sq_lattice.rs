//! DIFI-8 as an env reads it, at every step: the model's time terms exactly, its spatial part
//! ([`SqModel::spatial_terms`]) interpolated bilinearly from nodes `CELL_DEG` apart.
//!
//! Direct evaluation costs some 300 us a reading (1368 coefficients, each a 50-term Fourier
//! series), three hundred times an ideal env step. The field is linear in its time terms,
//! `B = (1 + N F10.7) sum_j T_j(t) G_j(x)`, and the spatial terms `G_j` are static and smooth
//! (degree 60: no wavelength under some 660 km), so they are computed once per node, tile by
//! tile as readings first reach a tile, and shared by every env of the world. The interpolation
//! error against direct evaluation is measured by a test below.

use std::sync::OnceLock;

use super::sq::SqModel;

/// Node spacing, degrees.
const CELL_DEG: f64 = 0.5;
/// Nodes along a tile's side, less one: a tile spans `TILE * CELL_DEG` degrees.
const TILE: usize = 10;
const TILE_DEG: f64 = TILE as f64 * CELL_DEG;
const TILES_LON: usize = (360.0 / TILE_DEG) as usize;
const TILES_LAT: usize = (180.0 / TILE_DEG) as usize;

/// DIFI-8's spatial terms on a global lattice at one altitude, filled tile by tile.
pub struct SqLattice {
    model: &'static SqModel,
    altitude_km: f64,
    /// Per tile (latitude outer), its `(TILE + 1)^2` nodes' terms, row by row from the south-west.
    tiles: Vec<OnceLock<Box<[[f64; 3]]>>>,
}

impl SqLattice {
    /// An empty lattice of DIFI-8 at `altitude_km`.
    pub fn difi8(altitude_km: f64) -> Self {
        Self { model: SqModel::difi8(), altitude_km, tiles: (0..TILES_LON * TILES_LAT).map(|_| OnceLock::new()).collect() }
    }

    /// The Sq field at a point and time, geodetic north-east-down, nT (see [`SqModel::field`]).
    pub fn field(&self, lon_deg: f64, lat_deg: f64, mjd2000: f64, f107: f64) -> [f64; 3] {
        let lon = (lon_deg + 180.0).rem_euclid(360.0);
        let lat = (lat_deg + 90.0).clamp(0.0, 180.0 - 1e-9);
        let (tx, ty) = (((lon / TILE_DEG) as usize).min(TILES_LON - 1), ((lat / TILE_DEG) as usize).min(TILES_LAT - 1));
        let tile = self.tile(tx, ty);
        let (u, v) = ((lon - tx as f64 * TILE_DEG) / CELL_DEG, (lat - ty as f64 * TILE_DEG) / CELL_DEG);
        let (i, j) = ((u as usize).min(TILE - 1), (v as usize).min(TILE - 1));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let n = self.model.terms();
        let node = |a: usize, b: usize| &tile[((b * (TILE + 1)) + a) * n..][..n];
        let weights = [(1.0 - fu) * (1.0 - fv), fu * (1.0 - fv), (1.0 - fu) * fv, fu * fv];
        let corners = [node(i, j), node(i + 1, j), node(i, j + 1), node(i + 1, j + 1)];
        let time = self.model.time_terms(mjd2000);
        let mut b = [0.0; 3];
        for (w, corner) in weights.iter().zip(corners) {
            let at = self.model.combine(&time, corner, f107);
            (0..3).for_each(|c| b[c] += w * at[c]);
        }
        b
    }

    fn tile(&self, tx: usize, ty: usize) -> &[[f64; 3]] {
        self.tiles[ty * TILES_LON + tx].get_or_init(|| {
            let (lon0, lat0) = (tx as f64 * TILE_DEG - 180.0, ty as f64 * TILE_DEG - 90.0);
            let mut terms = Vec::with_capacity((TILE + 1) * (TILE + 1) * self.model.terms());
            for b in 0..=TILE {
                for a in 0..=TILE {
                    let (lon, lat) = (lon0 + a as f64 * CELL_DEG, lat0 + b as f64 * CELL_DEG);
                    terms.extend(self.model.spatial_terms(lon, lat, self.altitude_km));
                }
            }
            terms.into_boxed_slice()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The largest and the RMS error of the lattice against direct evaluation, per component,
    /// at `n` random points of `lon` x `lat` at any time of 2025, F10.7 = 150, and the largest
    /// component of the field itself.
    fn error_over(lattice: &SqLattice, lon: std::ops::Range<f64>, lat: std::ops::Range<f64>, n: usize) -> (f64, f64, f64) {
        let model = SqModel::difi8();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let (mut worst, mut sum_sq, mut size) = (0.0f64, 0.0, 0.0f64);
        for _ in 0..n {
            let (x, y, t) = (rng.random_range(lon.clone()), rng.random_range(lat.clone()), rng.random_range(9131.0..9496.0));
            let (a, b) = (lattice.field(x, y, t, 150.0), model.field(x, y, 0.0, t, 150.0));
            for c in 0..3 {
                worst = worst.max((a[c] - b[c]).abs());
                sum_sq += (a[c] - b[c]).powi(2);
                size = size.max(b[c].abs());
            }
        }
        (worst, (sum_sq / (3 * n) as f64).sqrt(), size)
    }

    #[test]
    fn the_lattice_reads_within_0_15_nt_of_direct_evaluation_over_the_map() {
        // The map (10-35 S, 105-125 E) and a margin; the dip equator's electrojet, sharper, is
        // measured by `the_lattice_error_by_area`.
        let lattice = SqLattice::difi8(0.0);
        let (worst, rms, size) = error_over(&lattice, 105.0..125.0, -35.0..-10.0, 200);
        eprintln!("Sq lattice against direct evaluation over the map: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        assert!(size > 10.0, "the field itself is tens of nT ({size})");
        assert!(worst < 0.15, "at most {worst} nT off");
    }

    #[test]
    #[ignore = "prints the lattice's error over the map, the Atlantic regions and the dip equator; run by hand (docs/disturbed-world.md)"]
    fn the_lattice_error_by_area() {
        let lattice = SqLattice::difi8(0.0);
        for (name, lon, lat) in [
            ("map", 105.0..125.0, -35.0..-10.0),
            ("Atlantic", -60.0..-10.0, -10.0..40.0),
            ("dip equator, 110-130 E", 110.0..130.0, -15.0..5.0),
        ] {
            let (worst, rms, size) = error_over(&lattice, lon, lat, 500);
            eprintln!("{name}: RMS {rms:.4} nT, at most {worst:.4} nT (field up to {size:.1} nT)");
        }
    }

    #[test]
    fn the_lattice_wraps_in_longitude() {
        let lattice = SqLattice::difi8(0.0);
        let (a, b) = (lattice.field(179.99, -20.0, 9200.3, 100.0), lattice.field(-180.0, -20.0, 9200.3, 100.0));
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 0.05, "{a:?} vs {b:?}");
        }
    }
}

//! The centred-dipole (geomagnetic) frame of a main-field model: a point's magnetic latitude
//! and the bearing of magnetic north there, from the degree-1 Gauss coefficients.

use crate::field::shc::Gauss;
use crate::geo::within_circle_deg;

/// The geomagnetic north pole, as geographic colatitude and longitude (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeomagneticFrame {
    pole_colat: f64,
    pole_lon: f64,
    /// The sine and cosine of the pole's latitude, kept: every reading of a storm needs them.
    pole_lat_sin_cos: (f64, f64),
}

impl GeomagneticFrame {
    pub fn new(pole_colat: f64, pole_lon: f64) -> Self {
        Self { pole_colat, pole_lon, pole_lat_sin_cos: (std::f64::consts::FRAC_PI_2 - pole_colat).sin_cos() }
    }

    /// The dipole of `g`: the pole where the axis of `-(g10, g11, h11)` meets the northern
    /// hemisphere.
    pub fn of(g: &Gauss) -> Self {
        let (g10, g11, h11) = (g.g[1][0], g.g[1][1], g.h[1][1]);
        let b0 = (g10 * g10 + g11 * g11 + h11 * h11).sqrt();
        Self::new((-g10 / b0).acos(), (-h11).atan2(-g11))
    }

    /// The pole's geographic colatitude and longitude, degrees.
    pub fn pole_deg(&self) -> (f64, f64) {
        (self.pole_colat.to_degrees(), self.pole_lon.to_degrees())
    }

    /// At (lon, lat) degrees: the magnetic latitude, and the bearing of magnetic north from
    /// geographic north (clockwise), both radians.
    pub fn latitude_and_north(&self, lon: f64, lat: f64) -> (f64, f64) {
        let [sin_lat_m, _, sin_b, cos_b] = self.latitude_and_north_sines(lon, lat);
        (sin_lat_m.asin(), sin_b.atan2(cos_b))
    }

    /// [`Self::latitude_and_north`] as sines and cosines, `[sin lat_m, cos lat_m, sin bearing,
    /// cos bearing]`, without the inverse functions (what a field mapped to the ground needs).
    pub fn latitude_and_north_sines(&self, lon: f64, lat: f64) -> [f64; 4] {
        let (sl, cl) = lat.to_radians().sin_cos();
        self.latitude_and_north_sines_at(lon, sl, cl)
    }

    /// [`Self::latitude_and_north_sines`] at longitude `lon` (degrees) and the latitude whose
    /// sine and cosine are `sl` and `cl`, as a vehicle's fix keeps them.
    pub fn latitude_and_north_sines_at(&self, lon: f64, sl: f64, cl: f64) -> [f64; 4] {
        let phi = lon.to_radians();
        let (sp, cp) = self.pole_lat_sin_cos;
        let (sd, cd) = (self.pole_lon - phi).sin_cos();
        let sin_lat_m = (sl * sp + cl * cp * cd).clamp(-1.0, 1.0);
        let (y, x) = (sd * cp, cl * sp - sl * cp * cd);
        let r = (y * y + x * x).sqrt();
        let (sin_b, cos_b) = if r > 0.0 { (y / r, x / r) } else { (0.0, 1.0) };
        [sin_lat_m, (1.0 - sin_lat_m * sin_lat_m).sqrt(), sin_b, cos_b]
    }
}

/// [`GeomagneticFrame::latitude_and_north_sines`] on a global lattice one degree apart, read by
/// bilinear interpolation: what a storm's ground field needs at every reading, some four times
/// cheaper than the frame's own trigonometry. The four numbers vary over thousands of km, so the
/// interpolation's error is under 1e-4 (0.01 nT of a 75 nT storm; single precision adds 1e-7)
/// wherever the magnetic latitude is within 60 degrees of the equator; closer to the poles,
/// where magnetic north turns fast, the frame itself is read.
pub struct GeomagneticTable {
    frame: GeomagneticFrame,
    /// Per node (latitude outer, from 90 S; longitude from 180 W, one more column than the
    /// circle), the four numbers.
    nodes: Box<[[f32; 4]]>,
}

const TABLE_COLUMNS: usize = 361;
const TABLE_ROWS: usize = 181;

impl GeomagneticTable {
    /// The table of `frame`.
    pub fn of(frame: &GeomagneticFrame) -> Self {
        let nodes = (0..TABLE_ROWS * TABLE_COLUMNS)
            .map(|k| {
                let (lon, lat) = ((k % TABLE_COLUMNS) as f64 - 180.0, ((k / TABLE_COLUMNS) as f64 - 90.0).clamp(-89.999, 89.999));
                frame.latitude_and_north_sines(lon, lat).map(|v| v as f32)
            })
            .collect();
        Self { frame: *frame, nodes }
    }

    /// The sines of [`GeomagneticFrame::latitude_and_north_sines`] at `lon`, `lat` (degrees),
    /// interpolated.
    pub fn sines(&self, lon: f64, lat: f64) -> [f64; 4] {
        let east = within_circle_deg(lon + 180.0);
        let north = (lat + 90.0).clamp(0.0, 180.0 - 1e-9);
        let (i, j) = ((east as usize).min(TABLE_COLUMNS - 2), (north as usize).min(TABLE_ROWS - 2));
        let (fu, fv) = ((east - i as f64) as f32, (north - j as f64) as f32);
        let at = |a: usize, b: usize| &self.nodes[b * TABLE_COLUMNS + a];
        let (p, q, r, t) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let sines: [f64; 4] = std::array::from_fn(|k| {
            let south = p[k] + fu * (q[k] - p[k]);
            let north = r[k] + fu * (t[k] - r[k]);
            f64::from(south + fv * (north - south))
        });
        // sin 60 degrees.
        if sines[0].abs() > 0.866 { self.frame.latitude_and_north_sines(lon, lat) } else { sines }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_reads_the_frame_within_1e_4() {
        let frame = GeomagneticFrame::of(&crate::field::shc::igrf14().at(2025.0));
        let table = GeomagneticTable::of(&frame);
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            let (lon, lat) = (-180.0 + (k as f64 * 7.31) % 360.0, -89.0 + (k as f64 * 3.17) % 178.0);
            let (a, b) = (table.sines(lon, lat), frame.latitude_and_north_sines(lon, lat));
            for c in 0..4 {
                worst = worst.max((a[c] - b[c]).abs());
            }
        }
        assert!(worst < 1e-4, "{worst}");
        let (a, b) = (table.sines(179.999, -20.0), table.sines(-180.0, -20.0));
        assert!((0..4).all(|c| (a[c] - b[c]).abs() < 1e-4), "wraps: {a:?} {b:?}");
    }

    #[test]
    fn the_igrf_pole_is_in_the_canadian_arctic_and_the_map_is_south_of_the_magnetic_equator() {
        let g = crate::field::shc::igrf14().at(2025.0);
        let f = GeomagneticFrame::of(&g);
        let (colat, lon) = f.pole_deg();
        assert!((8.0..12.0).contains(&colat) && (-75.0..-70.0).contains(&lon), "pole {colat} {lon}");
        let (lat_m, bearing) = f.latitude_and_north(115.0, -25.0);
        assert!((-40.0..-25.0).contains(&lat_m.to_degrees()), "{}", lat_m.to_degrees());
        assert!(bearing.abs() < 0.3, "magnetic north is near north: {bearing}");
        let [sl, cl, sb, cb] = f.latitude_and_north_sines(115.0, -25.0);
        for (got, want) in [(sl, lat_m.sin()), (cl, lat_m.cos()), (sb, bearing.sin()), (cb, bearing.cos())] {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }
}

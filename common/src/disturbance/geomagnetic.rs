//! The centred-dipole (geomagnetic) frame of a main-field model: a point's magnetic latitude
//! and the bearing of magnetic north there, from the degree-1 Gauss coefficients.

use crate::field::shc::Gauss;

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

#[cfg(test)]
mod tests {
    use super::*;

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

//! Positions and motion on a spherical Earth.
//!
//! Headings follow the paper: radians from east, counter-clockwise (so `x = L cos phi` points east
//! and `y = L sin phi` north). Compass bearings (from north, clockwise) appear only inside this
//! file.

use std::f64::consts::PI;

/// Mean Earth radius in km (the sphere every motion and distance uses by default).
pub const EARTH_RADIUS_KM: f64 = 6371.0;

/// A point given by longitude and latitude in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LonLat {
    /// Longitude, degrees east.
    pub lon: f64,
    /// Latitude, degrees north.
    pub lat: f64,
}

impl LonLat {
    pub const fn new(lon: f64, lat: f64) -> Self {
        Self { lon, lat }
    }
}

/// Wraps an angle in radians to (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = a % (2.0 * PI);
    if w <= -PI {
        w += 2.0 * PI;
    } else if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// The point reached from `from` by moving `distance_km` along the great circle that leaves it
/// with `heading` (radians from east, counter-clockwise).
#[inline]
pub fn destination(from: LonLat, heading: f64, distance_km: f64, radius_km: f64) -> LonLat {
    let delta = distance_km / radius_km;
    let bearing = PI / 2.0 - heading;
    let (sin_lat1, cos_lat1) = from.lat.to_radians().sin_cos();
    let (sin_d, cos_d) = delta.sin_cos();
    let (sin_b, cos_b) = bearing.sin_cos();
    let sin_lat2 = (sin_lat1 * cos_d + cos_lat1 * sin_d * cos_b).clamp(-1.0, 1.0);
    let lat2 = sin_lat2.asin();
    let dlon = (sin_b * sin_d * cos_lat1).atan2(cos_d - sin_lat1 * sin_lat2);
    let mut lon2 = from.lon + dlon.to_degrees();
    if lon2 > 180.0 {
        lon2 -= 360.0;
    } else if lon2 <= -180.0 {
        lon2 += 360.0;
    }
    LonLat::new(lon2, lat2.to_degrees())
}

/// Great-circle distance (km) and initial heading (radians from east, counter-clockwise) from
/// `from` to `to`, computed together because they share their trigonometry.
#[inline]
pub fn distance_and_heading(from: LonLat, to: LonLat, radius_km: f64) -> (f64, f64) {
    let (sin_lat1, cos_lat1) = from.lat.to_radians().sin_cos();
    let (sin_lat2, cos_lat2) = to.lat.to_radians().sin_cos();
    let dlon = (to.lon - from.lon).to_radians();
    let (sin_dlon, cos_dlon) = dlon.sin_cos();
    // Haversine form for the distance: accurate at short range.
    let hav_lat = ((to.lat - from.lat).to_radians() * 0.5).sin();
    let hav_lon = (dlon * 0.5).sin();
    let a = hav_lat * hav_lat + cos_lat1 * cos_lat2 * hav_lon * hav_lon;
    let distance = 2.0 * radius_km * a.sqrt().min(1.0).asin();
    let bearing = (sin_dlon * cos_lat2).atan2(cos_lat1 * sin_lat2 - sin_lat1 * cos_lat2 * cos_dlon);
    (distance, wrap_angle(PI / 2.0 - bearing))
}

/// Great-circle distance in km.
#[inline]
pub fn distance_km(from: LonLat, to: LonLat, radius_km: f64) -> f64 {
    distance_and_heading(from, to, radius_km).0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-2.5 * PI) + 0.5 * PI).abs() < 1e-12);
    }

    #[test]
    fn moving_east_along_the_equator_changes_only_longitude() {
        let p = destination(LonLat::new(100.0, 0.0), 0.0, 111.194_926_6, EARTH_RADIUS_KM);
        assert!((p.lon - 101.0).abs() < 1e-6, "{p:?}");
        assert!(p.lat.abs() < 1e-9);
    }

    #[test]
    fn moving_north_changes_only_latitude() {
        let p = destination(LonLat::new(100.0, -20.0), PI / 2.0, 111.194_926_6, EARTH_RADIUS_KM);
        assert!((p.lat + 19.0).abs() < 1e-6, "{p:?}");
        assert!((p.lon - 100.0).abs() < 1e-9);
    }

    #[test]
    fn destination_and_inverse_agree() {
        let from = LonLat::new(112.3, -22.7);
        for k in 0..16 {
            let heading = wrap_angle(k as f64 * 0.41);
            let to = destination(from, heading, 43.0, EARTH_RADIUS_KM);
            let (d, h) = distance_and_heading(from, to, EARTH_RADIUS_KM);
            assert!((d - 43.0).abs() < 1e-9, "distance {d}");
            assert!(wrap_angle(h - heading).abs() < 1e-9, "heading {h} vs {heading}");
        }
    }
}

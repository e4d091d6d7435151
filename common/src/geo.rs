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

/// `(sin (a + b), cos (a + b))` from `(sin a, cos a)` and `(sin b, cos b)`: two angles added
/// without a call to the sine.
#[inline]
pub fn add_angles((sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> (f64, f64) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
}

/// `deg` wrapped into [0, 360): itself when it already lies there, else its `rem_euclid` (a
/// division, only where it changes something).
#[inline]
pub fn within_circle_deg(deg: f64) -> f64 {
    if (0.0..360.0).contains(&deg) { deg } else { deg.rem_euclid(360.0) }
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

/// A position with the sine and cosine of its latitude, so that consecutive steps share their
/// trigonometry (the env's hot path).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fix {
    pub pos: LonLat,
    pub sin_lat: f64,
    pub cos_lat: f64,
}

impl Fix {
    #[inline]
    pub fn new(pos: LonLat) -> Self {
        let (sin_lat, cos_lat) = pos.lat.to_radians().sin_cos();
        Self { pos, sin_lat, cos_lat }
    }

    /// The fix reached by moving `distance_km` along the great circle that leaves this one with
    /// the heading whose (sin, cos) is `heading_sin_cos`.
    #[inline]
    pub fn advance(&self, heading_sin_cos: (f64, f64), distance_km: f64, radius_km: f64) -> Fix {
        // Compass bearing = pi/2 - heading, so sin(bearing) = cos(heading), cos(bearing) = sin(heading).
        let (sin_b, cos_b) = (heading_sin_cos.1, heading_sin_cos.0);
        let (sin_d, cos_d) = (distance_km / radius_km).sin_cos();
        let sin_lat = (self.sin_lat * cos_d + self.cos_lat * sin_d * cos_b).clamp(-1.0, 1.0);
        let cos_lat = (1.0 - sin_lat * sin_lat).sqrt();
        let dlon = (sin_b * sin_d * self.cos_lat).atan2(cos_d - self.sin_lat * sin_lat);
        let mut lon = self.pos.lon + dlon.to_degrees();
        if lon > 180.0 {
            lon -= 360.0;
        } else if lon <= -180.0 {
            lon += 360.0;
        }
        Fix { pos: LonLat::new(lon, sin_lat.asin().to_degrees()), sin_lat, cos_lat }
    }

    /// Great-circle distance (km) and initial heading (radians from east, counter-clockwise) to
    /// `to`, by Vincenty's formula for the sphere (accurate at every range).
    #[inline]
    pub fn range_and_heading(&self, to: &Fix, radius_km: f64) -> (f64, f64) {
        let (sin_dlon, cos_dlon) = (to.pos.lon - self.pos.lon).to_radians().sin_cos();
        let y = to.cos_lat * sin_dlon;
        let x = self.cos_lat * to.sin_lat - self.sin_lat * to.cos_lat * cos_dlon;
        let along = self.sin_lat * to.sin_lat + self.cos_lat * to.cos_lat * cos_dlon;
        let distance = radius_km * x.hypot(y).atan2(along);
        // heading = pi/2 - bearing and bearing = atan2(y, x), so heading = atan2(x, y).
        (distance, x.atan2(y))
    }
}

/// The point reached from `from` by moving `distance_km` along the great circle that leaves it
/// with `heading` (radians from east, counter-clockwise).
#[inline]
pub fn destination(from: LonLat, heading: f64, distance_km: f64, radius_km: f64) -> LonLat {
    Fix::new(from).advance(heading.sin_cos(), distance_km, radius_km).pos
}

/// Great-circle distance (km) and initial heading (radians from east, counter-clockwise) from
/// `from` to `to`.
#[inline]
pub fn distance_and_heading(from: LonLat, to: LonLat, radius_km: f64) -> (f64, f64) {
    Fix::new(from).range_and_heading(&Fix::new(to), radius_km)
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

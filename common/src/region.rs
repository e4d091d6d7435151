//! Rectangles on the map and the areas tasks are drawn from.

use serde::{Deserialize, Serialize};

use crate::geo::LonLat;

/// A lon/lat rectangle in degrees, `lon = [west, east]`, `lat = [south, north]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Longitude range, degrees east: `[west, east]`.
    pub lon: [f64; 2],
    /// Latitude range, degrees north: `[south, north]`.
    pub lat: [f64; 2],
}

impl Bounds {
    pub const fn new(lon: [f64; 2], lat: [f64; 2]) -> Self {
        Self { lon, lat }
    }

    /// Whether the point lies in the closed rectangle.
    #[inline]
    pub fn contains(&self, p: LonLat) -> bool {
        p.lon >= self.lon[0] && p.lon <= self.lon[1] && p.lat >= self.lat[0] && p.lat <= self.lat[1]
    }

    /// Whether `inner` lies entirely inside this rectangle.
    pub fn encloses(&self, inner: &Bounds) -> bool {
        inner.lon[0] >= self.lon[0] && inner.lon[1] <= self.lon[1] && inner.lat[0] >= self.lat[0] && inner.lat[1] <= self.lat[1]
    }

    /// Checks that the rectangle is well formed; `what` names it in the message.
    pub fn validate(&self, what: &str) -> Result<(), String> {
        let finite = self.lon.iter().chain(self.lat.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(format!("{what}: bounds must be finite numbers"));
        }
        if self.lon[0] >= self.lon[1] || self.lat[0] >= self.lat[1] {
            return Err(format!("{what}: bounds must be [low, high] with low < high, got lon {:?} lat {:?}", self.lon, self.lat));
        }
        if self.lat[0] < -89.0 || self.lat[1] > 89.0 {
            return Err(format!("{what}: latitudes must lie within -89..89, got {:?}", self.lat));
        }
        if self.lon[0] < -180.0 || self.lon[1] > 360.0 {
            return Err(format!("{what}: longitudes must lie within -180..360, got {:?}", self.lon));
        }
        Ok(())
    }
}

/// Where the start and goal of a task may lie.
#[derive(Clone, Debug, PartialEq)]
pub enum Area {
    /// Inside one rectangle (a training region, or the Atlantic study region).
    Inside(Bounds),
    /// Inside `map` but outside every rectangle of `excluded` (the "unknown" region).
    MapExcept { map: Bounds, excluded: Vec<Bounds> },
}

impl Area {
    #[inline]
    pub fn contains(&self, p: LonLat) -> bool {
        match self {
            Area::Inside(b) => b.contains(p),
            Area::MapExcept { map, excluded } => map.contains(p) && !excluded.iter().any(|b| b.contains(p)),
        }
    }

    /// The rectangle to draw candidate points from (rejection sampling does the rest).
    pub fn envelope(&self) -> Bounds {
        match self {
            Area::Inside(b) => *b,
            Area::MapExcept { map, .. } => *map,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_area_excludes_training_regions() {
        let map = Bounds::new([90.0, 135.0], [-35.0, -10.0]);
        let a = Bounds::new([90.0, 95.0], [-15.0, -10.0]);
        let area = Area::MapExcept { map, excluded: vec![a] };
        assert!(!area.contains(LonLat::new(92.0, -12.0)));
        assert!(area.contains(LonLat::new(100.0, -20.0)));
        assert!(!area.contains(LonLat::new(140.0, -20.0)));
    }

    #[test]
    fn malformed_bounds_are_named() {
        let err = Bounds::new([95.0, 90.0], [-15.0, -10.0]).validate("region A").unwrap_err();
        assert!(err.to_string().contains("region A"), "{err}");
    }
}

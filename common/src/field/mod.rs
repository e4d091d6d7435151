//! The main geomagnetic field at a point: IGRF-14, behind an interface of our own.
//!
//! - [`shc`]: the official coefficients, compiled in, interpolated in time.
//! - [`synthesis`]: the spherical-harmonic synthesis (see there for why it is hand-written).
//!
//! Coordinates are geodetic (WGS-84): longitude and latitude in degrees, altitude in km above the
//! ellipsoid. Components are in the local geodetic frame: X north, Y east, Z down (nT).

pub mod shc;
pub mod synthesis;

use chrono::{Datelike, NaiveDate};
use serde::{Deserialize, Serialize};

use shc::Gauss;
use synthesis::LatitudeRow;

/// The seven field elements at one point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldVector {
    /// North component X, nT.
    pub x_nt: f64,
    /// East component Y, nT.
    pub y_nt: f64,
    /// Downward component Z, nT.
    pub z_nt: f64,
    /// Horizontal intensity H (B_H), nT.
    pub h_nt: f64,
    /// Total intensity F, nT.
    pub f_nt: f64,
    /// Declination D, degrees east of true north.
    pub d_deg: f64,
    /// Inclination I, degrees below the horizontal.
    pub i_deg: f64,
}

/// Which spherical-harmonic main-field model to evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// IGRF-14 (degree 13), 1900-01-01 to 2030-01-01 (2025-2030 by its secular variation).
    Igrf14,
}

impl ModelKind {
    /// A short stable name, used in grid cache keys.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Igrf14 => "igrf14",
        }
    }

    /// The name as written in figures and reports.
    pub fn display_name(self) -> &'static str {
        match self {
            ModelKind::Igrf14 => "IGRF-14",
        }
    }
}

/// Errors from setting up a field model.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    #[error("date {0:?} is not a calendar date of the form YYYY-MM-DD")]
    BadDate(String),
    #[error("date {date} is outside the span of {model} in this build ({from} to {to})")]
    DateOutOfRange { date: NaiveDate, model: &'static str, from: NaiveDate, to: NaiveDate },
    #[error("latitude {0} is outside -90..=90 degrees")]
    BadLatitude(f64),
    #[error("longitude {0} is outside -180..=360 degrees")]
    BadLongitude(f64),
    #[error("altitude {0} km is outside -10..=1000 km")]
    BadAltitude(f64),
}

/// Parses a `YYYY-MM-DD` date.
pub fn parse_date(s: &str) -> Result<NaiveDate, FieldError> {
    NaiveDate::parse_from_str(s.trim(), "%Y-%m-%d").map_err(|_| FieldError::BadDate(s.to_string()))
}

/// A main-field model fixed at one epoch and altitude, ready to evaluate at many points.
pub struct FieldModel {
    kind: ModelKind,
    date: NaiveDate,
    altitude_km: f64,
    coeffs: Gauss,
}

impl FieldModel {
    /// The model `kind` at `date`, evaluated `altitude_km` above the ellipsoid.
    pub fn new(kind: ModelKind, date: NaiveDate, altitude_km: f64) -> Result<Self, FieldError> {
        let (from, to) = Self::span(kind);
        if date < from || date > to {
            return Err(FieldError::DateOutOfRange { date, model: kind.name(), from, to });
        }
        if !(-10.0..=1000.0).contains(&altitude_km) {
            return Err(FieldError::BadAltitude(altitude_km));
        }
        let coeffs = match kind {
            ModelKind::Igrf14 => shc::igrf14().at(decimal_year(date)),
        };
        Ok(Self { kind, date, altitude_km, coeffs })
    }

    /// The dates a model covers.
    pub fn span(kind: ModelKind) -> (NaiveDate, NaiveDate) {
        match kind {
            ModelKind::Igrf14 => {
                (NaiveDate::from_ymd_opt(1900, 1, 1).expect("valid date"), NaiveDate::from_ymd_opt(2030, 1, 1).expect("valid date"))
            }
        }
    }

    pub fn kind(&self) -> ModelKind {
        self.kind
    }

    pub fn date(&self) -> NaiveDate {
        self.date
    }

    pub fn altitude_km(&self) -> f64 {
        self.altitude_km
    }

    /// The model's date as a decimal year.
    pub fn date_year(&self) -> f64 {
        decimal_year(self.date)
    }

    /// The field at a point, with its coordinates checked.
    pub fn at(&self, lon_deg: f64, lat_deg: f64) -> Result<FieldVector, FieldError> {
        if !(-90.0..=90.0).contains(&lat_deg) {
            return Err(FieldError::BadLatitude(lat_deg));
        }
        if !(-180.0..=360.0).contains(&lon_deg) {
            return Err(FieldError::BadLongitude(lon_deg));
        }
        Ok(self.at_unchecked(lon_deg, lat_deg))
    }

    /// The field at a point the caller knows to be valid (|lat| < 90).
    pub fn at_unchecked(&self, lon_deg: f64, lat_deg: f64) -> FieldVector {
        let (x, y, z) = self.row(lat_deg).field(&self.coeffs, lon_deg);
        FieldVector::from_components(x, y, z)
    }

    /// The latitude-dependent part of the synthesis, for evaluating many longitudes of a row.
    pub fn row(&self, lat_deg: f64) -> LatitudeRow {
        LatitudeRow::new(lat_deg.clamp(-89.999, 89.999), self.altitude_km)
    }

    /// The field at `lon_deg` of a row from [`FieldModel::row`].
    pub fn at_row(&self, row: &LatitudeRow, lon_deg: f64) -> FieldVector {
        let (x, y, z) = row.field(&self.coeffs, lon_deg);
        FieldVector::from_components(x, y, z)
    }
}

/// Year plus the elapsed fraction of it, as IGRF's epochs count time.
fn decimal_year(date: NaiveDate) -> f64 {
    let days = if NaiveDate::from_ymd_opt(date.year(), 2, 29).is_some() { 366.0 } else { 365.0 };
    date.year() as f64 + date.ordinal0() as f64 / days
}

impl FieldVector {
    /// Derives H, F, D and I from the north, east and down components (nT).
    pub fn from_components(x_nt: f64, y_nt: f64, z_nt: f64) -> Self {
        let h_nt = x_nt.hypot(y_nt);
        let f_nt = h_nt.hypot(z_nt);
        Self { x_nt, y_nt, z_nt, h_nt, f_nt, d_deg: y_nt.atan2(x_nt).to_degrees(), i_deg: z_nt.atan2(h_nt).to_degrees() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_outside_the_model_span_are_refused_by_name() {
        let err = FieldModel::new(ModelKind::Igrf14, parse_date("2031-05-01").unwrap(), 0.0).err().expect("2031 is outside IGRF-14");
        assert!(err.to_string().contains("2031-05-01"), "{err}");
        assert!(matches!(parse_date("2025-13-01"), Err(FieldError::BadDate(_))));
    }

    #[test]
    fn bad_coordinates_are_refused() {
        let m = FieldModel::new(ModelKind::Igrf14, parse_date("2025-01-01").unwrap(), 0.0).unwrap();
        assert!(matches!(m.at(100.0, 95.0), Err(FieldError::BadLatitude(_))));
        assert!(matches!(m.at(400.0, 0.0), Err(FieldError::BadLongitude(_))));
    }
}

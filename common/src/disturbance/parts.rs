//! The field at one point and time, source by source: what `geonav field` prints.

use serde::Serialize;

use super::crust::Crust;
use super::episode::mjd2000_of;
use super::geomagnetic::GeomagneticFrame;
use super::sq::SqModel;
use super::storm::{MAX_BAYS, StormDraw, ground_field};
use crate::config::{ConfigError, WorldConfig};
use crate::field::{FieldModel, FieldVector};
use crate::region::Bounds;

/// A source's part of the field, north-east-down, nT.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Components {
    pub x_nt: f64,
    pub y_nt: f64,
    pub z_nt: f64,
}

impl From<[f64; 3]> for Components {
    fn from(b: [f64; 3]) -> Self {
        Self { x_nt: b[0], y_nt: b[1], z_nt: b[2] }
    }
}

/// The field at a point: its total (the seven elements, at the top level of the JSON) and each
/// source's part under the source's name (a source that is off is left out; `main` is there
/// only beside another source).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FieldParts {
    #[serde(flatten)]
    pub total: FieldVector,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub main: Option<FieldVector>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lithosphere: Option<Components>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub anomalies: Option<Components>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sq: Option<Components>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub storm: Option<Components>,
}

/// When the external sources are read: a UT date and hour, and the hours since a storm's onset.
#[derive(Clone, Debug)]
pub struct Moment {
    pub date: String,
    pub ut_hours: f64,
    pub storm_hours: f64,
}

/// The field of `model` and `world`'s sources at (lon, lat) at `when`.
pub fn field_parts(model: &FieldModel, world: &WorldConfig, lon: f64, lat: f64, when: &Moment) -> Result<FieldParts, ConfigError> {
    let main = model.at(lon, lat).map_err(|e| ConfigError::Invalid(format!("field at lon {lon}, lat {lat}: {e}")))?;
    let around = Bounds::new([lon - 0.5, lon + 0.5], [(lat - 0.5).max(-89.0), (lat + 0.5).min(89.0)]);
    let crust = world.has_crust().then(|| Crust::new(world, around, model.altitude_km()));
    let lithosphere = crust.as_ref().filter(|_| world.lithosphere.enabled).map(|c| Components::from(c.lithosphere_at(lon, lat)));
    let anomalies = crust
        .as_ref()
        .filter(|_| world.anomalies.amplitude_nt > 0.0 || world.anomalies.local_nt > 0.0)
        .map(|c| Components::from(c.anomalies_at(lon, lat)));
    let mjd2000 = mjd2000_of(&when.date)? + when.ut_hours / 24.0;
    let sq = world.sq.enabled.then(|| Components::from(SqModel::difi8().field(lon, lat, model.altitude_km(), mjd2000, world.sq.f107)));
    let storm = world.storm.enabled.then(|| {
        let frame = GeomagneticFrame::of(&crate::field::shc::igrf14().at(model.date_year()));
        let draw = StormDraw { onset_h: 0.0, bays: [(0.0, 0.0); MAX_BAYS], pc5_period_h: 300.0 / 3600.0, pc5_phase: 0.0 };
        Components::from(ground_field(&world.storm, &draw, &frame, lon, lat, when.storm_hours))
    });
    let mut b = [main.x_nt, main.y_nt, main.z_nt];
    for part in [lithosphere, anomalies, sq, storm].into_iter().flatten() {
        b[0] += part.x_nt;
        b[1] += part.y_nt;
        b[2] += part.z_nt;
    }
    let disturbed = [lithosphere, anomalies, sq, storm].iter().any(Option::is_some);
    Ok(FieldParts {
        total: FieldVector::from_components(b[0], b[1], b[2]),
        main: disturbed.then_some(main),
        lithosphere,
        anomalies,
        sq,
        storm,
    })
}

//! IGRF-14 from Python: the field at points and over a lon/lat grid, as numpy arrays of the
//! seven elements `X, Y, Z, H, F` (nT) and `D, I` (degrees), in that order on the last axis.

use geonav_common::config::FieldConfig;
use geonav_common::field::{FieldModel, FieldVector, ModelKind, parse_date};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::settings::value_error;

fn model(date: Option<&str>, alt_km: f64) -> PyResult<FieldModel> {
    let date = date.map_or_else(|| FieldConfig::default().date, str::to_string);
    FieldModel::new(ModelKind::Igrf14, parse_date(&date).map_err(value_error)?, alt_km).map_err(value_error)
}

fn elements(v: FieldVector) -> [f64; 7] {
    [v.x_nt, v.y_nt, v.z_nt, v.h_nt, v.f_nt, v.d_deg, v.i_deg]
}

/// The field at `lon[i], lat[i]` (degrees), `[n, 7]`; `date` `YYYY-MM-DD` (default the
/// config's, 2025-01-01), `alt_km` above the WGS-84 ellipsoid.
#[pyfunction]
#[pyo3(signature = (lon, lat, date=None, alt_km=0.0))]
pub fn field<'py>(py: Python<'py>, lon: Vec<f64>, lat: Vec<f64>, date: Option<&str>, alt_km: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if lon.len() != lat.len() {
        return Err(PyValueError::new_err(format!("lon has {} values and lat {}: give one of each per point", lon.len(), lat.len())));
    }
    let model = model(date, alt_km)?;
    let mut out = Vec::with_capacity(7 * lon.len());
    for (&x, &y) in lon.iter().zip(&lat) {
        out.extend(elements(model.at(x, y).map_err(value_error)?));
    }
    Ok(PyArray1::from_vec(py, out).reshape([lon.len(), 7])?.cast_into::<PyArray2<f64>>()?)
}

/// The field over `lon` x `lat` (degrees, 1-D each), `[len(lat), len(lon), 7]`.
#[pyfunction]
#[pyo3(signature = (lon, lat, date=None, alt_km=0.0))]
pub fn field_grid<'py>(
    py: Python<'py>,
    lon: Vec<f64>,
    lat: Vec<f64>,
    date: Option<&str>,
    alt_km: f64,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let model = model(date, alt_km)?;
    if let Some(bad) = lon.iter().find(|x| !(-180.0..=360.0).contains(*x)) {
        return Err(PyValueError::new_err(format!("longitude {bad} is outside -180..=360 degrees")));
    }
    let mut out = Vec::with_capacity(7 * lon.len() * lat.len());
    for &y in &lat {
        if !(-90.0..=90.0).contains(&y) {
            return Err(PyValueError::new_err(format!("latitude {y} is outside -90..=90 degrees")));
        }
        let row = model.row(y);
        for &x in &lon {
            out.extend(elements(model.at_row(&row, x)));
        }
    }
    Ok(PyArray1::from_vec(py, out).reshape([lat.len(), lon.len(), 7])?.cast_into::<PyArray3<f64>>()?)
}

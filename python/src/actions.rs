//! Actions from Python: a numpy array (float32 without a copy, or float64), or any sequence
//! of numbers. A wrong length or shape is a `ValueError` that says what was expected.

use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// One env's action `[a0, a1]`.
pub fn one_action(action: &Bound<'_, PyAny>) -> PyResult<[f32; 2]> {
    let values: Vec<f32> = if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f32>>() {
        a.as_array().to_vec()
    } else if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_array().iter().map(|&x| x as f32).collect()
    } else {
        action.extract::<Vec<f64>>().map_err(|_| bad_action(action))?.into_iter().map(|x| x as f32).collect()
    };
    match values[..] {
        [a0, a1] => Ok([a0, a1]),
        _ => Err(PyValueError::new_err(format!("an action has 2 components (turn, step) in [-1, 1]; got {}", values.len()))),
    }
}

/// N envs' actions, `[N, 2]`, row-major.
pub fn batch_actions(actions: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f32; 2]>> {
    let check = |shape: &[usize]| {
        if shape != [n, 2] {
            return Err(PyValueError::new_err(format!("actions have shape (num_envs, 2) = ({n}, 2); got {shape:?}")));
        }
        Ok(())
    };
    if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
        check(a.shape())?;
        return Ok(a.as_array().rows().into_iter().map(|r| [r[0], r[1]]).collect());
    }
    if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
        check(a.shape())?;
        return Ok(a.as_array().rows().into_iter().map(|r| [r[0] as f32, r[1] as f32]).collect());
    }
    let rows: Vec<Vec<f64>> = actions.extract().map_err(|_| bad_action(actions))?;
    let shape = [rows.len(), rows.first().map_or(0, Vec::len)];
    check(&shape)?;
    rows.iter()
        .map(
            |r| if r.len() == 2 { Ok([r[0] as f32, r[1] as f32]) } else { Err(PyValueError::new_err("every action row has 2 components")) },
        )
        .collect()
}

fn bad_action(a: &Bound<'_, PyAny>) -> PyErr {
    let kind = a.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    PyValueError::new_err(format!("an action is a numpy array or a sequence of numbers; got a {kind}"))
}

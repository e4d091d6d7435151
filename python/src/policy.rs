//! Policies from Python: `Policy` runs a policy file with geonav's own inference (the plain-Rust
//! forward pass actors and `geonav eval` use), and `policy_weights` gives a policy's weights in
//! PyTorch's layout for `geonav.load_policy` to put into a `torch.nn.Module`.

use std::path::PathBuf;

use geonav_common::nn::network_file::{load_policy, read_policy_file};
use geonav_common::nn::policy::PolicySnapshot;
use geonav_common::nn::torch_layout::torch_tensors;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::settings::value_error;

/// A policy (a checkpoint, a run or checkpoint directory, a distilled student's directory, a
/// bare or an exported policy file) with geonav's own inference: `policy(obs)` for one
/// observation `[obs_dim]` or a batch `[n, obs_dim]`, float32.
#[pyclass(module = "geonav._geonav")]
pub struct Policy {
    snapshot: PolicySnapshot,
    path: PathBuf,
}

#[pymethods]
impl Policy {
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let (net, file) = load_policy(&path).map_err(value_error)?;
        Ok(Self { snapshot: net.snapshot().map_err(value_error)?, path: file })
    }

    fn __call__<'py>(&mut self, py: Python<'py>, obs: PyReadonlyArrayDyn<'py, f32>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let shape = self.snapshot.shape;
        let (n, d, single) = match obs.shape() {
            [d] => (1, *d, true),
            [n, d] => (*n, *d, false),
            other => return Err(PyValueError::new_err(format!("observations are [obs_dim] or [n, obs_dim]; got shape {other:?}"))),
        };
        if d != shape.obs_dim {
            return Err(PyValueError::new_err(format!("the policy observes {} values; got {d}", shape.obs_dim)));
        }
        let flat: Vec<f32> = obs.as_array().iter().copied().collect();
        let mut out = vec![0.0f32; n * shape.act_dim];
        for (o, a) in flat.chunks_exact(d).zip(out.chunks_exact_mut(shape.act_dim)) {
            self.snapshot.act_into(o, a);
        }
        let dims = if single { vec![shape.act_dim] } else { vec![n, shape.act_dim] };
        PyArray1::from_vec(py, out).reshape(dims)
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.snapshot.shape.obs_dim
    }

    #[getter]
    fn act_dim(&self) -> usize {
        self.snapshot.shape.act_dim
    }

    #[getter]
    fn hidden(&self) -> (usize, usize) {
        (self.snapshot.shape.hidden[0], self.snapshot.shape.hidden[1])
    }

    /// The file the weights came from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }
}

/// `(weights, meta)`: the policy's tensors as float32 arrays in PyTorch's layout (`fc1.weight`
/// `[h1, obs_dim]`, ...), and metadata as JSON text: an exported file's whole metadata, or for
/// geonav's own files, which keep only the shape, `{"shape": ...}`.
#[pyfunction]
pub fn policy_weights<'py>(py: Python<'py>, path: PathBuf) -> PyResult<(Bound<'py, PyDict>, String)> {
    let (net, exported) =
        if path.is_file() { read_policy_file(&path).map_err(value_error)? } else { (load_policy(&path).map_err(value_error)?.0, None) };
    let meta = match exported {
        Some(meta) => serde_json::to_string(&meta).map_err(value_error)?,
        None => serde_json::json!({ "shape": net.shape }).to_string(),
    };
    let weights = PyDict::new(py);
    for (name, t) in torch_tensors(&net).map_err(value_error)? {
        let dims = t.dims().to_vec();
        let values = t.flatten_all().and_then(|t| t.to_vec1::<f32>()).map_err(value_error)?;
        weights.set_item(name, PyArray1::from_vec(py, values).reshape(dims)?)?;
    }
    Ok((weights, meta))
}

//! `geonav._geonav`: the Rust core of the Python package `geonav` (PyO3, abi3 for CPython
//! 3.9 and later). The package's Python half (`python/geonav/`) wraps these in Gymnasium's
//! classes; what is here runs without Python overhead per env.
//!
//! # Layout
//! - [`settings`]: a validated [`Config`](geonav_common::Config) from a TOML path and Python
//!   overrides (`{"reward.alpha": 20}`), and geonav's errors as Python exceptions.
//! - [`env_core`]: one navigation env (`EnvCore`), the base class of `geonav.NavEnv`.
//! - [`vector_core`]: N envs stepped in one call (`VectorCore`), behind `geonav.NavVectorEnv`.
//! - [`step_info`]: the `info` of a step or reset, for one env (a dict) or N (arrays).
//! - [`actions`]: reading actions from numpy arrays and sequences, with clear errors.
//! - [`field`]: IGRF-14 at points and over grids, as numpy arrays.
//! - [`train`]: `geonav train`'s serial TD3 in this process (GIL released), with a callback
//!   at every validation evaluation that may stop it.
//! - [`evaluate`]: a Python policy on geonav's seeded suites, scored as `geonav eval` scores.
//! - [`policy`]: geonav's own inference of a policy file (`Policy`), and a policy's weights
//!   in PyTorch's layout for `geonav.load_policy`.

use pyo3::prelude::*;

mod actions;
mod env_core;
mod evaluate;
mod field;
mod policy;
mod settings;
mod step_info;
mod train;
mod vector_core;

#[pymodule]
fn _geonav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env_core::EnvCore>()?;
    m.add_class::<vector_core::VectorCore>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(field::field, m)?)?;
    m.add_function(wrap_pyfunction!(field::field_grid, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(policy::policy_weights, m)?)?;
    m.add_function(wrap_pyfunction!(settings::suite_names, m)?)?;
    m.add_function(wrap_pyfunction!(settings::config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add("OUTCOMES", step_info::OUTCOMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

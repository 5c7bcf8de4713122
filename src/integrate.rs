//! The integrators' stability limits.

use crate::convert::value_error;
use gaitmodes_core::integrate::{mode_step_limit, Method};
use pyo3::prelude::*;

/// The largest stable step of `method` on the mode `μ̈ = -γ μ̇ - k μ`.
#[pyfunction]
pub(crate) fn step_limit(method: &str, gamma: f64, k: f64) -> PyResult<f64> {
    Ok(mode_step_limit(
        Method::parse(method).map_err(value_error)?,
        gamma,
        k,
    ))
}

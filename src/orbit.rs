//! The orbit flow with its variational equations, and the Poincaré section.

use crate::convert::{one_params, state_of, value_error};
use gaitmodes_core::integrate::Method;
use gaitmodes_core::model::{ModelError, Params, DIM};
use gaitmodes_core::orbit;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub(crate) fn orbit_error(e: ModelError) -> PyErr {
    match e {
        ModelError::NonFinite(s) => pyo3::exceptions::PyArithmeticError::new_err(s),
        other => value_error(other),
    }
}

/// The parameters, the state and the method of an orbit call, checked.
pub(crate) fn orbit_inputs(
    params: &PyReadonlyArray2<f64>,
    n: &PyReadonlyArray3<f64>,
    y0: &PyReadonlyArray1<f64>,
    method: &str,
) -> PyResult<(Params, [f64; DIM], Method)> {
    Ok((
        one_params(params, n)?,
        state_of(y0)?,
        Method::parse(method).map_err(value_error)?,
    ))
}

/// The flow of one deterministic trajectory over `period` in `steps` steps,
/// with its variational equations; see `gaitmodes/_engine.pyi`.
#[pyfunction]
#[pyo3(signature = (params, n, omega, y0, period, steps, *, method, variations=true, sample=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn orbit_flow<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    n: PyReadonlyArray3<'py, f64>,
    omega: f64,
    y0: PyReadonlyArray1<'py, f64>,
    period: f64,
    steps: usize,
    method: &str,
    variations: bool,
    sample: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (p, y, m) = orbit_inputs(&params, &n, &y0, method)?;
    let f = py
        .detach(|| orbit::flow(&p, omega, &y, period, steps, m, variations, sample))
        .map_err(orbit_error)?;
    let d = PyDict::new(py);
    d.set_item(
        "end",
        ndarray::Array1::from(f.end.to_vec()).into_pyarray(py),
    )?;
    let mono = ndarray::Array2::from_shape_fn((DIM, DIM), |(a, b)| f.monodromy[a][b]);
    d.set_item("monodromy", mono.into_pyarray(py))?;
    d.set_item(
        "d_period",
        ndarray::Array1::from(f.d_period.to_vec()).into_pyarray(py),
    )?;
    let samples = ndarray::Array2::from_shape_fn((f.samples.len(), DIM), |(k, c)| f.samples[k][c]);
    d.set_item("samples", samples.into_pyarray(py))?;
    Ok(d)
}

/// From `y0`, the first state on the section `θ_LF ≡ 0 (mod 2π)` and the
/// time to it, or None within `max_time`.
#[pyfunction]
#[pyo3(signature = (params, n, omega, y0, dt, max_time, *, method))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn orbit_section<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    n: PyReadonlyArray3<'py, f64>,
    omega: f64,
    y0: PyReadonlyArray1<'py, f64>,
    dt: f64,
    max_time: f64,
    method: &str,
) -> PyResult<Option<(Bound<'py, numpy::PyArray1<f64>>, f64)>> {
    let (p, y, m) = orbit_inputs(&params, &n, &y0, method)?;
    let r = py
        .detach(|| orbit::to_section(&p, omega, &y, dt, m, max_time))
        .map_err(orbit_error)?;
    Ok(r.map(|(end, t)| (ndarray::Array1::from(end.to_vec()).into_pyarray(py), t)))
}

//! The gait measures of analysis windows from their events.

use crate::convert::value_error;
use crate::engine::set_measures;
use gaitmodes_core::engine::on_threads;
use gaitmodes_core::model::LEGS;
use numpy::{PyReadonlyArray1, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Gait measures of each trajectory's analysis window from its events
/// (`touchdown`, `liftoff`: `(B, 4, K)`, NaN where none; `t0`, `t1`: `(B,)`),
/// on `threads` threads as for `run_batch`.
#[pyfunction]
#[pyo3(signature = (touchdown, liftoff, t0, t1, *, threads=0))]
pub(crate) fn measure_windows<'py>(
    py: Python<'py>,
    touchdown: PyReadonlyArray3<'py, f64>,
    liftoff: PyReadonlyArray3<'py, f64>,
    t0: PyReadonlyArray1<'py, f64>,
    t1: PyReadonlyArray1<'py, f64>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (td, lo) = (touchdown.as_array(), liftoff.as_array());
    let (a, z) = (t0.as_array(), t1.as_array());
    let b = td.shape()[0];
    if td.shape()[1] != LEGS || lo.shape()[..2] != td.shape()[..2] || a.len() != b || z.len() != b {
        return Err(PyValueError::new_err(format!(
            "events: expected touchdown and liftoff of shape (B, {LEGS}, K) and windows of \
             length B, got {:?}, {:?}, {}, {}",
            td.shape(),
            lo.shape(),
            a.len(),
            z.len()
        )));
    }
    let m = py
        .detach(|| {
            on_threads(threads, || {
                gaitmodes_core::window::measure_batch(td, lo, a, z)
            })
        })
        .map_err(value_error)?;
    let d = PyDict::new(py);
    set_measures(&d, m, "")?;
    Ok(d)
}

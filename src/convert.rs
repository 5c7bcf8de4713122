//! Conversions between NumPy arrays and the core's types, and its errors as Python's.

use gaitmodes_core::model::{ModelError, Params, DIM, LEGS, MODES};
use gaitmodes_core::schedule::Schedule;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Number of columns of the parameter table: g, γ_P, γ_T, γ_B, k_P, k_T, k_B, σ.
pub(crate) const PARAM_COLS: usize = 8;

/// A refusal of the core as Python's ValueError (its message names the setting).
pub(crate) fn value_error(e: ModelError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The parameter table (one row of [`PARAM_COLS`] per trajectory) and the
/// coupling matrices as the core's [`Params`].
pub(crate) fn params_rows(
    table: &PyReadonlyArray2<f64>,
    n: &PyReadonlyArray3<f64>,
) -> PyResult<Vec<Params>> {
    let t = table.as_array();
    let n = n.as_array();
    if t.ncols() != PARAM_COLS {
        return Err(PyValueError::new_err(format!(
            "params: expected {PARAM_COLS} columns (g, gamma_P, gamma_T, gamma_B, k_P, k_T, k_B, sigma), got {}",
            t.ncols()
        )));
    }
    if n.shape()[1..] != [LEGS, MODES] || n.shape()[0] != t.nrows() {
        return Err(PyValueError::new_err(format!(
            "n: expected shape ({}, {LEGS}, {MODES}), got {:?}",
            t.nrows(),
            n.shape()
        )));
    }
    Ok(t.outer_iter()
        .zip(n.outer_iter())
        .map(|(r, m)| {
            let mut coupling = [[0.0; MODES]; LEGS];
            for i in 0..LEGS {
                for x in 0..MODES {
                    coupling[i][x] = m[[i, x]];
                }
            }
            Params {
                g: r[0],
                gamma: [r[1], r[2], r[3]],
                k: [r[4], r[5], r[6]],
                sigma: r[7],
                n: coupling,
            }
        })
        .collect())
}

/// The ω knots of each trajectory (times, values, counts) as [`Schedule`]s.
pub(crate) fn schedules(
    t: &PyReadonlyArray2<f64>,
    w: &PyReadonlyArray2<f64>,
    count: &PyReadonlyArray1<i64>,
) -> PyResult<Vec<Schedule>> {
    let (t, w, count) = (t.as_array(), w.as_array(), count.as_array());
    if t.shape() != w.shape() || count.len() != t.nrows() {
        return Err(PyValueError::new_err(
            "omega knots: times, values and counts disagree in shape",
        ));
    }
    t.outer_iter()
        .zip(w.outer_iter())
        .zip(count.iter())
        .map(|((tr, wr), &c)| {
            let c = usize::try_from(c)
                .ok()
                .filter(|&c| c <= tr.len())
                .ok_or_else(|| PyValueError::new_err("omega knots: bad knot count"))?;
            Schedule::new(
                tr.iter().take(c).copied().collect(),
                wr.iter().take(c).copied().collect(),
            )
            .map_err(value_error)
        })
        .collect()
}

/// The one parameter row of a call that takes one (an orbit, a controller).
pub(crate) fn one_params(
    table: &PyReadonlyArray2<f64>,
    n: &PyReadonlyArray3<f64>,
) -> PyResult<Params> {
    let rows = params_rows(table, n)?;
    match rows.as_slice() {
        [p] => Ok(*p),
        _ => Err(PyValueError::new_err("params: expected one row")),
    }
}

/// A state of [`DIM`] values.
pub(crate) fn state_of(y: &PyReadonlyArray1<f64>) -> PyResult<[f64; DIM]> {
    let y = y.as_array();
    if y.len() != DIM {
        return Err(PyValueError::new_err(format!(
            "state: expected {DIM} values, got {}",
            y.len()
        )));
    }
    Ok(std::array::from_fn(|i| y[i]))
}

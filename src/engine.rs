//! `run_batch` (the batch engine, watched for Ctrl-C) and `initial_phases`.

use crate::convert::{params_rows, schedules, value_error};
use gaitmodes_core::engine::{
    clear_interrupt, interrupt, run_batch_threads_from, steps_done, Batch, Carried, Origin, Record,
    RunConfig, Start, Stats,
};
use gaitmodes_core::integrate::Method;
use gaitmodes_core::model::{ModelError, LEGS};
use gaitmodes_core::noise;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::mpsc;
use std::time::Duration;

/// Runs of fewer trajectory-steps than this (a few ms) are not watched for Ctrl-C.
pub(crate) const WATCH_ABOVE: u64 = 1 << 21;
/// How often a watched run looks for a signal (Ctrl-C stops it within this
/// and one look of the kernel at the flag, a few thousand steps).
pub(crate) const WATCH_EVERY: Duration = Duration::from_millis(50);

/// Run `work` on a thread of its own while this thread, the caller's, looks
/// for signals every [`WATCH_EVERY`] with the GIL taken for that moment only.
/// On Ctrl-C (any signal whose Python handler raises) the engine is asked to
/// stop, its partial results are dropped, and the handler's exception
/// (KeyboardInterrupt) is raised. `on_steps(n)` is called at each look with
/// the trajectory-steps integrated since the start (an exception it raises
/// stops the run the same way).
pub(crate) fn watched<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, ModelError> + Send,
    on_steps: Option<&Py<PyAny>>,
) -> PyResult<T> {
    let mut raised: Option<PyErr> = None;
    let start = steps_done();
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            scope.spawn(move || {
                let _ = tx.send(work());
            });
            loop {
                match rx.recv_timeout(WATCH_EVERY) {
                    Ok(result) => return result,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if raised.is_none() {
                            let looked = Python::attach(|py| {
                                py.check_signals()?;
                                match on_steps {
                                    Some(f) => f.call1(py, (steps_done() - start,)).map(|_| ()),
                                    None => Ok(()),
                                }
                            });
                            if let Err(e) = looked {
                                raised = Some(e);
                                interrupt();
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        return Err(ModelError::Shape("the engine's thread ended early".into()))
                    }
                }
            }
        })
    });
    if let Some(e) = raised {
        clear_interrupt();
        return Err(e);
    }
    result.map_err(value_error)
}

/// Integrate a batch; see `gaitmodes/_engine.pyi` for the full contract.
#[pyfunction]
#[pyo3(signature = (params, n, knot_t, knot_w, knot_count, init, ids, *, method, dt, n_steps, seed,
                    record_start=None, record_every=1, stats_start=None, capacity=0, threads=0,
                    on_steps=None, step0=0, origin_step=0, origin_time=0.0, carry=None,
                    carry_touchdown=None, carry_liftoff=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_batch<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    n: PyReadonlyArray3<'py, f64>,
    knot_t: PyReadonlyArray2<'py, f64>,
    knot_w: PyReadonlyArray2<'py, f64>,
    knot_count: PyReadonlyArray1<'py, i64>,
    init: PyReadonlyArray2<'py, f64>,
    ids: PyReadonlyArray1<'py, u64>,
    method: &str,
    dt: f64,
    n_steps: u64,
    seed: u64,
    record_start: Option<u64>,
    record_every: u64,
    stats_start: Option<u64>,
    capacity: usize,
    threads: usize,
    on_steps: Option<Py<PyAny>>,
    step0: u64,
    origin_step: u64,
    origin_time: f64,
    carry: Option<PyReadonlyArray2<'py, f64>>,
    carry_touchdown: Option<PyReadonlyArray3<'py, f64>>,
    carry_liftoff: Option<PyReadonlyArray3<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = params_rows(&params, &n)?;
    let scheds = schedules(&knot_t, &knot_w, &knot_count)?;
    let cfg = RunConfig {
        method: Method::parse(method).map_err(value_error)?,
        dt,
        n_steps,
        seed,
        record: record_start.map(|start| Record {
            start,
            every: record_every,
        }),
        stats: stats_start.map(|start| Stats { start, capacity }),
    };
    let init = init.as_array();
    let ids = ids.as_slice()?;
    let batch = Batch {
        params: &rows,
        schedules: &scheds,
        init,
        ids,
    };
    let carried = match (&carry, &carry_touchdown, &carry_liftoff) {
        (Some(rows), Some(td), Some(lo)) => Some(Carried {
            rows: rows.as_array(),
            touchdown: td.as_array(),
            liftoff: lo.as_array(),
        }),
        (None, None, None) => None,
        _ => {
            return Err(PyValueError::new_err(
                "carry, carry_touchdown and carry_liftoff: give all three or none",
            ))
        }
    };
    let start = Start {
        step: step0,
        origin: Origin {
            step: origin_step,
            time: origin_time,
        },
        carry: carried,
    };
    let work = n_steps
        .saturating_sub(step0)
        .saturating_mul(ids.len() as u64);
    let out = if work < WATCH_ABOVE {
        py.detach(|| run_batch_threads_from(&batch, &cfg, &start, threads))
            .map_err(value_error)?
    } else {
        watched(
            py,
            || run_batch_threads_from(&batch, &cfg, &start, threads),
            on_steps.as_ref(),
        )?
    };
    let d = PyDict::new(py);
    d.set_item("status", out.status.into_pyarray(py))?;
    d.set_item("fail_time", out.fail_time.into_pyarray(py))?;
    d.set_item("state", out.state.into_pyarray(py))?;
    d.set_item("record_time", out.record_time.into_pyarray(py))?;
    d.set_item("records", out.records.into_pyarray(py))?;
    d.set_item("touchdown", out.touchdown.into_pyarray(py))?;
    d.set_item("liftoff", out.liftoff.into_pyarray(py))?;
    d.set_item("n_touchdown", out.n_touchdown.into_pyarray(py))?;
    d.set_item("n_liftoff", out.n_liftoff.into_pyarray(py))?;
    d.set_item("stance_time", out.stance_time.into_pyarray(py))?;
    d.set_item("mode_min", out.mode_min.into_pyarray(py))?;
    d.set_item("mode_max", out.mode_max.into_pyarray(py))?;
    d.set_item("mode_rms", out.mode_rms.into_pyarray(py))?;
    d.set_item("window_t0", out.window_t0.into_pyarray(py))?;
    d.set_item("window_t1", out.window_t1.into_pyarray(py))?;
    d.set_item("carry", out.carry.into_pyarray(py))?;
    if let Some(m) = out.measures {
        set_measures(&d, m, "gait_")?;
    }
    Ok(d)
}

/// The gait measures into `d`, each key prefixed with `prefix`.
pub(crate) fn set_measures(
    d: &Bound<'_, PyDict>,
    m: gaitmodes_core::window::BatchMeasures,
    prefix: &str,
) -> PyResult<()> {
    let py = d.py();
    d.set_item(
        format!("{prefix}stride_period"),
        m.stride_period.into_pyarray(py),
    )?;
    d.set_item(
        format!("{prefix}duty_factor"),
        m.duty_factor.into_pyarray(py),
    )?;
    d.set_item(format!("{prefix}phase_lag"), m.phase_lag.into_pyarray(py))?;
    d.set_item(format!("{prefix}lock"), m.lock.into_pyarray(py))?;
    d.set_item(
        format!("{prefix}n_touchdowns"),
        m.n_touchdowns.into_pyarray(py),
    )?;
    d.set_item(format!("{prefix}pair_lag"), m.pair_lag.into_pyarray(py))?;
    d.set_item(format!("{prefix}pair_lock"), m.pair_lock.into_pyarray(py))?;
    Ok(())
}

/// Initial phases in [0, 2π) drawn from `(seed, id)`, shape `(len(ids), 4)`.
#[pyfunction]
pub(crate) fn initial_phases<'py>(
    py: Python<'py>,
    seed: u64,
    ids: PyReadonlyArray1<'py, u64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let ids = ids.as_array();
    let mut out = ndarray::Array2::zeros((ids.len(), LEGS));
    for (mut row, &id) in out.outer_iter_mut().zip(ids.iter()) {
        let id = u32::try_from(id).map_err(|_| {
            PyValueError::new_err(format!("trajectory id = {id}: allowed <= {}", u32::MAX))
        })?;
        row.assign(&ndarray::aview1(&noise::initial_phases(seed, id)));
    }
    Ok(out.into_pyarray(py))
}

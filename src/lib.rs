//! PyO3 binding of `gaitmodes-core`: array conversion, GIL release, errors.
//! No numerics live here.

use gaitmodes_core::control::{Body, JointMap, JointMode, StepOut, JOINTS};
use gaitmodes_core::engine::{
    clear_interrupt, interrupt, on_threads, run_batch_threads_from, steps_done, Batch, Carried,
    Origin, Record, RunConfig, Simd, Start, Stats, CARRY_FIELDS,
};
use gaitmodes_core::integrate::{mode_step_limit, Method};
use gaitmodes_core::model::{ModelError, Params, DIM, LEGS, MODES};
use gaitmodes_core::noise;
use gaitmodes_core::orbit;
use gaitmodes_core::schedule::Schedule;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::mpsc;
use std::time::Duration;

/// Number of columns of the parameter table: g, γ_P, γ_T, γ_B, k_P, k_T, k_B, σ.
const PARAM_COLS: usize = 8;

/// Runs of fewer trajectory-steps than this (a few ms) are not watched for Ctrl-C.
const WATCH_ABOVE: u64 = 1 << 21;
/// How often a watched run looks for a signal (Ctrl-C stops it within this
/// and one look of the kernel at the flag, a few thousand steps).
const WATCH_EVERY: Duration = Duration::from_millis(50);

/// Run `work` on a thread of its own while this thread, the caller's, looks
/// for signals every [`WATCH_EVERY`] with the GIL taken for that moment only.
/// On Ctrl-C (any signal whose Python handler raises) the engine is asked to
/// stop, its partial results are dropped, and the handler's exception
/// (KeyboardInterrupt) is raised. `on_steps(n)` is called at each look with
/// the trajectory-steps integrated since the start (an exception it raises
/// stops the run the same way).
fn watched<T: Send>(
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

fn value_error(e: ModelError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn params_rows(table: &PyReadonlyArray2<f64>, n: &PyReadonlyArray3<f64>) -> PyResult<Vec<Params>> {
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

fn schedules(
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

/// Integrate a batch; see `gaitmodes/_engine.pyi` for the full contract.
#[pyfunction]
#[pyo3(signature = (params, n, knot_t, knot_w, knot_count, init, ids, *, method, dt, n_steps, seed,
                    record_start=None, record_every=1, stats_start=None, capacity=0, threads=0,
                    on_steps=None, step0=0, origin_step=0, origin_time=0.0, carry=None,
                    carry_touchdown=None, carry_liftoff=None))]
#[allow(clippy::too_many_arguments)]
fn run_batch<'py>(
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
fn set_measures(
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
fn initial_phases<'py>(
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

/// The largest stable step of `method` on the mode `μ̈ = -γ μ̇ - k μ`.
#[pyfunction]
fn step_limit(method: &str, gamma: f64, k: f64) -> PyResult<f64> {
    Ok(mode_step_limit(
        Method::parse(method).map_err(value_error)?,
        gamma,
        k,
    ))
}

/// Gait measures of each trajectory's analysis window from its events
/// (`touchdown`, `liftoff`: `(B, 4, K)`, NaN where none; `t0`, `t1`: `(B,)`),
/// on `threads` threads as for `run_batch`.
#[pyfunction]
#[pyo3(signature = (touchdown, liftoff, t0, t1, *, threads=0))]
fn measure_windows<'py>(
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

/// The one parameter row of an orbit call.
fn one_params(table: &PyReadonlyArray2<f64>, n: &PyReadonlyArray3<f64>) -> PyResult<Params> {
    let rows = params_rows(table, n)?;
    match rows.as_slice() {
        [p] => Ok(*p),
        _ => Err(PyValueError::new_err("params: expected one row")),
    }
}

fn orbit_error(e: ModelError) -> PyErr {
    match e {
        ModelError::NonFinite(s) => pyo3::exceptions::PyArithmeticError::new_err(s),
        other => value_error(other),
    }
}

fn state_of(y: &PyReadonlyArray1<f64>) -> PyResult<[f64; DIM]> {
    let y = y.as_array();
    if y.len() != DIM {
        return Err(PyValueError::new_err(format!(
            "state: expected {DIM} values, got {}",
            y.len()
        )));
    }
    Ok(std::array::from_fn(|i| y[i]))
}

/// The parameters, the state and the method of an orbit call, checked.
fn orbit_inputs(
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
fn orbit_flow<'py>(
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
fn orbit_section<'py>(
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

/// One Philox4x32-10 block (exposed for tests of the noise).
#[pyfunction]
fn philox4x32_10(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    noise::philox4x32_10(ctr, key)
}

/// Four standard normals for `(seed, trajectory, step)` (exposed for tests).
#[pyfunction]
fn normals4(seed: u64, traj: u32, step: u64) -> [f64; 4] {
    noise::normals4(seed, traj, step)
}

/// The instruction set the kernel runs on in this process (`generic`, `avx2`
/// or `avx512`): the best the CPU has, or a lower one asked for by
/// `GAITMODES_SIMD`.
#[pyfunction]
fn simd_level() -> &'static str {
    Simd::detect().name()
}

/// The instruction sets this CPU can run, lowest first.
#[pyfunction]
fn simd_levels() -> Vec<&'static str> {
    Simd::available().into_iter().map(Simd::name).collect()
}

/// The joint map from its settings by name (unknown names refused).
fn joint_map(settings: Option<&Bound<'_, PyDict>>) -> PyResult<JointMap> {
    let mut m = JointMap::default();
    if let Some(d) = settings {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            if key == "mode" {
                let name: String = v.extract()?;
                m.mode = JointMode::parse(&name).map_err(value_error)?;
                continue;
            }
            let x: f64 = v.extract().map_err(|_| {
                PyValueError::new_err(format!("joint map '{key}': allowed: a number"))
            })?;
            let slot = match key.as_str() {
                "hip_amplitude" => &mut m.hip_amplitude,
                "hip_offset" => &mut m.hip_offset,
                "knee_lift" => &mut m.knee_lift,
                "knee_offset" => &mut m.knee_offset,
                "step_length" => &mut m.step_length,
                "clearance" => &mut m.clearance,
                "lift_power" => &mut m.lift_power,
                "stance_height" => &mut m.stance_height,
                "press" => &mut m.press,
                "thigh" => &mut m.thigh,
                "shin" => &mut m.shin,
                "fore_knee" => &mut m.fore_knee,
                "hind_knee" => &mut m.hind_knee,
                "kp" => &mut m.kp,
                "kd" => &mut m.kd,
                "torque_limit" => &mut m.torque_limit,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "joint map '{key}': not a setting (allowed: {})",
                        JOINT_MAP_KEYS.join(", ")
                    )))
                }
            };
            *slot = x;
        }
    }
    m.validate().map_err(value_error)?;
    Ok(m)
}

/// The joint map's settings, in the order the docs list them.
const JOINT_MAP_KEYS: [&str; 17] = [
    "mode",
    "hip_amplitude",
    "hip_offset",
    "knee_lift",
    "knee_offset",
    "step_length",
    "clearance",
    "lift_power",
    "stance_height",
    "press",
    "thigh",
    "shin",
    "fore_knee",
    "hind_knee",
    "kp",
    "kd",
    "torque_limit",
];

/// What one controller step gives (see `gaitmodes.control`).
#[pyclass(frozen, module = "gaitmodes._engine")]
struct ControllerOutput {
    out: StepOut,
    joints: [[f64; JOINTS]; LEGS],
    feet: [[f64; 2]; LEGS],
    torques: Option<[[f64; JOINTS]; LEGS]>,
}

fn legs_array<'py>(py: Python<'py>, v: &[[f64; 2]; LEGS]) -> Bound<'py, PyArray2<f64>> {
    ndarray::Array2::from_shape_fn((LEGS, 2), |(i, j)| v[i][j]).into_pyarray(py)
}

#[pymethods]
impl ControllerOutput {
    /// Time at the end of the step (model units).
    #[getter]
    fn t(&self) -> f64 {
        self.out.t
    }
    /// ω at the end of the step.
    #[getter]
    fn omega(&self) -> f64 {
        self.out.omega
    }
    /// Phases wrapped to [0, 2π), legs LF, RF, LH, RH.
    #[getter]
    fn phase<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.phase.to_vec().into_pyarray(py)
    }
    /// Unwrapped phases.
    #[getter]
    fn phase_unwrapped<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.phase_unwrapped.to_vec().into_pyarray(py)
    }
    /// Stance flags (sin θ ≤ 0).
    #[getter]
    fn stance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.out.stance.to_vec().into_pyarray(py)
    }
    /// Touchdown time within the step per leg (NaN: none).
    #[getter]
    fn touchdown<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.touchdown.to_vec().into_pyarray(py)
    }
    /// Lift-off time within the step per leg (NaN: none).
    #[getter]
    fn liftoff<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.liftoff.to_vec().into_pyarray(py)
    }
    /// Body modes μ_P, μ_T, μ_B at the end of the step.
    #[getter]
    fn mu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.mu.to_vec().into_pyarray(py)
    }
    /// Their rates.
    #[getter]
    fn dmu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.out.dmu.to_vec().into_pyarray(py)
    }
    /// Joint angle targets (rad), shape (4, 2): hip, knee per leg.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        legs_array(py, &self.joints)
    }
    /// Foot targets below the hip (m), shape (4, 2): forward, up.
    #[getter]
    fn feet<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        legs_array(py, &self.feet)
    }
    /// PD torques (N·m), shape (4, 2), in torque mode with measured joints; else None.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.torques.as_ref().map(|t| legs_array(py, t))
    }
    /// The state went non-finite.
    #[getter]
    fn failed(&self) -> bool {
        self.out.failed
    }
    fn __repr__(&self) -> String {
        format!(
            "ControllerOutput(t={}, omega={}, phase={:?}, stance={:?})",
            self.out.t, self.out.omega, self.out.phase, self.out.stance
        )
    }
}

/// The model stepped once a call, with its joint map (see `gaitmodes.control`).
#[pyclass(module = "gaitmodes._engine")]
struct Stepper {
    inner: gaitmodes_core::control::Stepper,
    map: JointMap,
}

/// Numbers from a float64 array (no copy through Python objects) or any sequence.
fn numbers(v: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
    if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
        return Some(a.as_array().to_vec());
    }
    v.extract().ok()
}

fn fixed<const K: usize>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; K]> {
    let xs: Vec<f64> =
        numbers(v).ok_or_else(|| PyValueError::new_err(format!("{name}: allowed: {K} numbers")))?;
    <[f64; K]>::try_from(xs.as_slice()).map_err(|_| {
        PyValueError::new_err(format!("{name}: allowed: {K} numbers, got {}", xs.len()))
    })
}

#[pymethods]
impl Stepper {
    #[new]
    #[pyo3(signature = (params, n, y0, *, method, seed, id, omega, joints=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: PyReadonlyArray2<'_, f64>,
        n: PyReadonlyArray3<'_, f64>,
        y0: PyReadonlyArray1<'_, f64>,
        method: &str,
        seed: u64,
        id: u32,
        omega: f64,
        joints: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let p = one_params(&params, &n)?;
        let y = state_of(&y0)?;
        let method = Method::parse(method).map_err(value_error)?;
        Ok(Self {
            inner: gaitmodes_core::control::Stepper::new(p, method, seed, id, &y, omega)
                .map_err(value_error)?,
            map: joint_map(joints)?,
        })
    }

    /// One step: see `gaitmodes.control.GaitController.step`.
    #[pyo3(signature = (dt, omega=None, body=None, q=None, qd=None))]
    fn step(
        &mut self,
        dt: f64,
        omega: Option<f64>,
        body: Option<&Bound<'_, PyAny>>,
        q: Option<&Bound<'_, PyAny>>,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<ControllerOutput> {
        let body = match body {
            None => None,
            Some(b) => {
                let xs: Vec<f64> = numbers(b).ok_or_else(|| {
                    PyValueError::new_err("body: allowed: 3 mode deflections or 4 heights")
                })?;
                Some(match xs.len() {
                    MODES => Body::Modes([xs[0], xs[1], xs[2]]),
                    LEGS => Body::Heights([xs[0], xs[1], xs[2], xs[3]]),
                    k => {
                        return Err(PyValueError::new_err(format!(
                            "body: allowed: 3 mode deflections (P, T, B) or 4 heights (LF, RF, LH, RH), got {k} values"
                        )))
                    }
                })
            }
        };
        let measured = match (q, qd) {
            (Some(q), Some(qd)) => Some((
                fixed::<{ LEGS * JOINTS }>("q", q)?,
                fixed::<{ LEGS * JOINTS }>("qd", qd)?,
            )),
            (None, None) => None,
            _ => {
                return Err(PyValueError::new_err(
                    "q, qd: give both measured joint angles and rates, or neither",
                ))
            }
        };
        if let Some((q, qd)) = &measured {
            if let Some(v) = q.iter().chain(qd).find(|v| !v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "q, qd = {v}: allowed: finite numbers"
                )));
            }
        }
        let out = self.inner.step(dt, omega, body).map_err(value_error)?;
        let map = &self.map;
        let joints: [[f64; JOINTS]; LEGS] = std::array::from_fn(|i| map.targets(i, out.phase[i]));
        let feet: [[f64; 2]; LEGS] = std::array::from_fn(|i| {
            let (x, z) = map.forward_kinematics(joints[i]);
            [x, z]
        });
        let torques = match (map.mode, &measured) {
            (JointMode::Torque, Some((q, qd))) => Some(std::array::from_fn(|i| {
                let k = i * JOINTS;
                map.torques(joints[i], [q[k], q[k + 1]], [qd[k], qd[k + 1]])
            })),
            _ => None,
        };
        Ok(ControllerOutput {
            out,
            joints,
            feet,
            torques,
        })
    }

    /// The state, phases unwrapped.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.state().to_vec().into_pyarray(py)
    }
    /// The carried state as one packed row (`CARRY_FIELDS`).
    #[getter]
    fn carry<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut row = vec![0.0; gaitmodes_core::engine::Carry::COLS];
        self.inner.carry().to_row(&mut row);
        row.into_pyarray(py)
    }
    /// The time now.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    /// The last step's length (NaN before the first).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// The clock: (step, time) where the current step length began.
    #[getter]
    fn origin(&self) -> (u64, f64) {
        let o = self.inner.origin();
        (o.step, o.time)
    }
    /// ω now.
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega()
    }
    /// Whether `body` may be given as four heights.
    #[getter]
    fn takes_heights(&self) -> bool {
        self.inner.takes_heights()
    }
    /// The joint map's settings.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.map;
        let d = PyDict::new(py);
        let mode = JointMode::NAMES
            .iter()
            .find(|(x, _)| *x == m.mode)
            .map_or("", |(_, n)| n);
        d.set_item("mode", mode)?;
        for (k, v) in JOINT_MAP_KEYS[1..].iter().zip([
            m.hip_amplitude,
            m.hip_offset,
            m.knee_lift,
            m.knee_offset,
            m.step_length,
            m.clearance,
            m.lift_power,
            m.stance_height,
            m.press,
            m.thigh,
            m.shin,
            m.fore_knee,
            m.hind_knee,
            m.kp,
            m.kd,
            m.torque_limit,
        ]) {
            d.set_item(*k, v)?;
        }
        Ok(d)
    }
    /// The joint map's hip and knee targets of leg `leg` at a phase.
    fn targets(&self, leg: usize, phase: f64) -> PyResult<(f64, f64)> {
        if leg >= LEGS {
            return Err(PyValueError::new_err(format!(
                "leg = {leg}: allowed 0..3 (LF, RF, LH, RH)"
            )));
        }
        let q = self.map.targets(leg, phase);
        Ok((q[0], q[1]))
    }
    /// Joint angles that put leg `leg`'s foot at `(x, z)` below its hip.
    fn inverse_kinematics(&self, leg: usize, x: f64, z: f64) -> PyResult<(f64, f64)> {
        if leg >= LEGS {
            return Err(PyValueError::new_err(format!(
                "leg = {leg}: allowed 0..3 (LF, RF, LH, RH)"
            )));
        }
        let q = self.map.inverse_kinematics(leg, x, z);
        Ok((q[0], q[1]))
    }
    /// Where joint angles put a foot below its hip.
    fn forward_kinematics(&self, hip: f64, knee: f64) -> (f64, f64) {
        self.map.forward_kinematics([hip, knee])
    }
}

#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // rust-numpy loads NumPy's C API and its borrow checker on first use, by
    // running Python code, and panics if that fails. A Ctrl-C landing on the
    // first `run_batch` of a process turned into a PanicException (a
    // traceback, not exit 130). Load both here, where a KeyboardInterrupt is
    // an ordinary failed import.
    drop(numpy::PyArrayMethods::try_readonly(
        &PyArray1::<f64>::zeros(m.py(), 0, false),
    )?);
    // The vocabularies, defined once in the core.
    m.add("METHODS", Method::ALL.map(Method::name).to_vec())?;
    m.add("STATUS", gaitmodes_core::engine::status::NAMES.to_vec())?;
    m.add("LEGS", gaitmodes_core::model::LEG_NAMES.to_vec())?;
    m.add("MODES", gaitmodes_core::model::MODE_NAMES.to_vec())?;
    m.add("PAIRS", gaitmodes_core::window::PAIR_NAMES.to_vec())?;
    m.add("CARRY_FIELDS", CARRY_FIELDS.to_vec())?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(initial_phases, m)?)?;
    m.add_function(wrap_pyfunction!(step_limit, m)?)?;
    m.add_function(wrap_pyfunction!(measure_windows, m)?)?;
    m.add_function(wrap_pyfunction!(orbit_flow, m)?)?;
    m.add_function(wrap_pyfunction!(orbit_section, m)?)?;
    m.add_function(wrap_pyfunction!(philox4x32_10, m)?)?;
    m.add_function(wrap_pyfunction!(normals4, m)?)?;
    m.add_function(wrap_pyfunction!(simd_level, m)?)?;
    m.add_function(wrap_pyfunction!(simd_levels, m)?)?;
    m.add("PARAM_COLS", PARAM_COLS)?;
    m.add("JOINT_MODES", JointMode::NAMES.map(|(_, n)| n).to_vec())?;
    m.add("JOINT_MAP_KEYS", JOINT_MAP_KEYS.to_vec())?;
    m.add_class::<Stepper>()?;
    m.add_class::<ControllerOutput>()?;
    Ok(())
}

//! The gait controller's stepper and joint map.

use crate::convert::{one_params, state_of, value_error};
use gaitmodes_core::control::{Body, JointMap, JointMode, StepOut, JOINTS};
use gaitmodes_core::integrate::Method;
use gaitmodes_core::model::{LEGS, MODES};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The joint map from its settings by name (unknown names refused).
pub(crate) fn joint_map(settings: Option<&Bound<'_, PyDict>>) -> PyResult<JointMap> {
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
            let slot = m.setting_mut(&key).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "joint map '{key}': not a setting (allowed: mode, {})",
                    JointMap::SETTINGS.join(", ")
                ))
            })?;
            *slot = x;
        }
    }
    m.validate().map_err(value_error)?;
    Ok(m)
}

/// The joint map's settings by name: `mode`, then the core's numeric ones.
pub(crate) fn joint_map_keys() -> Vec<&'static str> {
    std::iter::once("mode")
        .chain(JointMap::SETTINGS.iter().copied())
        .collect()
}

/// What one controller step gives (see `gaitmodes.control`).
#[pyclass(frozen, module = "gaitmodes._engine")]
pub(crate) struct ControllerOutput {
    out: StepOut,
    joints: [[f64; JOINTS]; LEGS],
    feet: [[f64; 2]; LEGS],
    torques: Option<[[f64; JOINTS]; LEGS]>,
}

pub(crate) fn legs_array<'py>(py: Python<'py>, v: &[[f64; 2]; LEGS]) -> Bound<'py, PyArray2<f64>> {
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
pub(crate) struct Stepper {
    inner: gaitmodes_core::control::Stepper,
    map: JointMap,
}

/// Numbers from a float64 array (no copy through Python objects) or any sequence.
pub(crate) fn numbers(v: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
    if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
        return Some(a.as_array().to_vec());
    }
    v.extract().ok()
}

pub(crate) fn fixed<const K: usize>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; K]> {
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
        for (k, v) in JointMap::SETTINGS.iter().zip(m.values()) {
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

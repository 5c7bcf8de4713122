//! PyO3 binding of `gaitmodes-core`: array conversion, GIL release, errors.
//! No numerics live here. One module per core module it binds (`engine`,
//! `integrate`, `window`, `orbit`, `noise`, `simd`, `control`), their
//! shared conversions in `convert`; this file holds the `#[pymodule]` only.

use gaitmodes_core::control::JointMode;
use gaitmodes_core::engine::CARRY_FIELDS;
use gaitmodes_core::integrate::Method;
use numpy::PyArray1;
use pyo3::prelude::*;

mod control;
mod convert;
mod engine;
mod integrate;
mod noise;
mod orbit;
mod simd;
mod window;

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
    m.add("MAX_OMEGA_DT", gaitmodes_core::control::MAX_OMEGA_DT)?;
    m.add("MAX_BODY", gaitmodes_core::control::MAX_BODY)?;
    m.add_function(wrap_pyfunction!(engine::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(engine::initial_phases, m)?)?;
    m.add_function(wrap_pyfunction!(integrate::step_limit, m)?)?;
    m.add_function(wrap_pyfunction!(window::measure_windows, m)?)?;
    m.add_function(wrap_pyfunction!(orbit::orbit_flow, m)?)?;
    m.add_function(wrap_pyfunction!(orbit::orbit_section, m)?)?;
    m.add_function(wrap_pyfunction!(noise::philox4x32_10, m)?)?;
    m.add_function(wrap_pyfunction!(noise::normals4, m)?)?;
    m.add_function(wrap_pyfunction!(simd::simd_level, m)?)?;
    m.add_function(wrap_pyfunction!(simd::simd_levels, m)?)?;
    m.add("PARAM_COLS", convert::PARAM_COLS)?;
    m.add("JOINT_MODES", JointMode::NAMES.map(|(_, n)| n).to_vec())?;
    m.add("JOINT_MAP_KEYS", control::joint_map_keys())?;
    m.add_class::<control::Stepper>()?;
    m.add_class::<control::ControllerOutput>()?;
    Ok(())
}

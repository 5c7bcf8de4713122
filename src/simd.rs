//! The instruction sets the kernel can run on.

use gaitmodes_core::engine::Simd;
use pyo3::prelude::*;

/// The instruction set the kernel runs on in this process (`generic`, `avx2`
/// or `avx512`): the best the CPU has, or a lower one asked for by
/// `GAITMODES_SIMD`.
#[pyfunction]
pub(crate) fn simd_level() -> &'static str {
    Simd::detect().name()
}

/// The instruction sets this CPU can run, lowest first.
#[pyfunction]
pub(crate) fn simd_levels() -> Vec<&'static str> {
    Simd::available().into_iter().map(Simd::name).collect()
}

//! The counter-based noise, exposed for its tests.

use gaitmodes_core::noise;
use pyo3::prelude::*;

/// One Philox4x32-10 block (exposed for tests of the noise).
#[pyfunction]
pub(crate) fn philox4x32_10(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    noise::philox4x32_10(ctr, key)
}

/// Four standard normals for `(seed, trajectory, step)` (exposed for tests).
#[pyfunction]
pub(crate) fn normals4(seed: u64, traj: u32, step: u64) -> [f64; 4] {
    noise::normals4(seed, traj, step)
}

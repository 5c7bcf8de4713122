//! The model's drift, its one right-hand side: generic over the lanes of a
//! SIMD vector for the kernel, on one `f64` trajectory for the orbit code and
//! [`Params::drift`], and its analytic Jacobian beside it.

use crate::model::{Params, DIM, LEGS, MODES};
use crate::simd::Vector;

/// A `DIM × DIM` matrix, row-major.
pub type Matrix = [[f64; DIM]; DIM];

/// Parameters of the lanes of one vector.
pub(crate) struct VecParams<V> {
    pub(crate) g: V,
    pub(crate) gamma: [V; MODES],
    pub(crate) k: [V; MODES],
    pub(crate) n: [[V; MODES]; LEGS],
    pub(crate) noise: V,
}

/// The drift of the model on the lanes of one vector.
#[inline(always)]
pub(crate) fn drift<V: Vector>(p: &VecParams<V>, omega: V, y: &[V; DIM], held: bool) -> [V; DIM] {
    // Written out: a loop this large would not be unrolled, and its arrays
    // would stay in memory.
    let sc = [
        crate::vmath::sin_cos(y[0]),
        crate::vmath::sin_cos(y[1]),
        crate::vmath::sin_cos(y[2]),
        crate::vmath::sin_cos(y[3]),
    ];
    let mut dy = [V::splat(0.0); DIM];
    for i in 0..LEGS {
        let n = &p.n[i];
        // N_i = −g + Σ_X n_iX μ_X
        let normal = n[0].mul_add(y[4], n[1].mul_add(y[5], n[2].mul_add(y[6], -p.g)));
        dy[i] = normal.mul_add(sc[i].1, omega);
    }
    for x in 0..MODES {
        let mut force = p.n[0][x] * sc[0].0;
        for i in 1..LEGS {
            force = p.n[i][x].mul_add(sc[i].0, force);
        }
        let v = y[LEGS + MODES + x];
        dy[LEGS + x] = v;
        dy[LEGS + MODES + x] = (-p.gamma[x]).mul_add(v, (-p.k[x]).mul_add(y[LEGS + x], force));
    }
    if held {
        // A constant at each call site: the engine's own steps never test it.
        for d in &mut dy[LEGS..] {
            *d = V::splat(0.0);
        }
    }
    dy
}

/// The drift of one trajectory: `drift` on `f64`, the model's one
/// right-hand side (behind [`Params::drift`]).
#[inline(always)]
pub fn drift_one(p: &Params, omega: f64, y: &[f64; DIM]) -> [f64; DIM] {
    let vp = VecParams::<f64> {
        g: p.g,
        gamma: p.gamma,
        k: p.k,
        n: p.n,
        noise: 0.0,
    };
    drift::<f64>(&vp, omega, y, false)
}

/// The Jacobian `∂f/∂y` of the drift at `y` (analytic).
///
/// With `N_i = −g + Σ_X n_iX μ_X`: `∂θ̇_i/∂θ_i = −N_i sin θ_i`,
/// `∂θ̇_i/∂μ_X = n_iX cos θ_i`, `∂μ̇_X/∂v_X = 1`,
/// `∂v̇_X/∂θ_i = n_iX cos θ_i`, `∂v̇_X/∂μ_X = −k_X`, `∂v̇_X/∂v_X = −γ_X`.
#[inline(always)]
pub fn jacobian(p: &Params, y: &[f64; DIM]) -> Matrix {
    let mut j = [[0.0; DIM]; DIM];
    for i in 0..LEGS {
        let (s, c) = crate::vmath::sin_cos(y[i]);
        let mut normal = -p.g;
        for x in 0..MODES {
            normal += p.n[i][x] * y[LEGS + x];
        }
        j[i][i] = -normal * s;
        for x in 0..MODES {
            j[i][LEGS + x] = p.n[i][x] * c;
            j[LEGS + MODES + x][i] = p.n[i][x] * c;
        }
    }
    for x in 0..MODES {
        j[LEGS + x][LEGS + MODES + x] = 1.0;
        j[LEGS + MODES + x][LEGS + x] = -p.k[x];
        j[LEGS + MODES + x][LEGS + MODES + x] = -p.gamma[x];
    }
    j
}

//! Periodic orbits: one deterministic trajectory over a given time with its
//! variational equations, for Newton shooting and Floquet multipliers.
//!
//! The flow is integrated in the time scaled to `τ = t / T ∈ [0, 1]`, in
//! `steps` equal steps of an explicit Runge–Kutta method, together with
//! `Φ' = T·J(y)·Φ` (`Φ(0) = I`, the monodromy at the end) and
//! `z' = T·J(y)·z + f(y)` (`z = ∂y(T)/∂T`). An explicit Runge–Kutta method
//! applied to this augmented system gives the exact derivatives of its own
//! discrete map, so Newton's method converges to the discrete orbit at its
//! quadratic rate, and the multipliers are those of the discrete map (which
//! tend to the flow's at the method's order as `steps` grows).

use std::f64::consts::TAU;

use crate::integrate::{Method, Node, StageDrift, Stages};
use crate::model::drift::{drift_one, jacobian};
use crate::model::{ModelError, Params, DIM};

pub use crate::model::drift::Matrix;

/// The end of a flow with its derivatives.
#[derive(Clone, Debug)]
pub struct Flow {
    /// `y(T)`.
    pub end: [f64; DIM],
    /// `∂y(T)/∂y(0)`: the monodromy matrix when `y` is on a periodic orbit of period `T`.
    pub monodromy: Matrix,
    /// `∂y(T)/∂T`.
    pub d_period: [f64; DIM],
    /// The states at `τ = k / steps`, `k = 0..=steps` (when asked for).
    pub samples: Vec<[f64; DIM]>,
}

/// The augmented state: y, Φ (row-major), z.
#[derive(Clone, Copy)]
struct Aug {
    y: [f64; DIM],
    phi: Matrix,
    z: [f64; DIM],
}

/// The augmented state steps through [`crate::integrate::step`], as the
/// kernel's does: the same stages and weights.
impl Stages for Aug {
    #[inline(always)]
    fn axpy(&self, h: f64, k: &Aug) -> Aug {
        self.zip(k, |a, b| h.mul_add(b, a))
    }

    #[inline(always)]
    fn twice_plus(&self, b: &Aug) -> Aug {
        self.zip(b, |a, b| a.mul_add(2.0, b))
    }

    #[inline(always)]
    fn plus(&self, b: &Aug) -> Aug {
        self.zip(b, |a, b| a + b)
    }
}

impl Aug {
    /// `op` element by element.
    #[inline(always)]
    fn zip(&self, k: &Aug, op: impl Fn(f64, f64) -> f64) -> Aug {
        let mut out = *self;
        for a in 0..DIM {
            out.y[a] = op(self.y[a], k.y[a]);
            out.z[a] = op(self.z[a], k.z[a]);
            for b in 0..DIM {
                out.phi[a][b] = op(self.phi[a][b], k.phi[a][b]);
            }
        }
        out
    }
}

/// The columns where row `a` of [`jacobian`] can be non-zero, in ascending
/// order: a leg's phase, the three modes; a mode, its velocity; a velocity,
/// the four legs, its mode and itself. The product `J·Φ` visits only these,
/// in the order a full row would, so its bits are those of the full product
/// (which skips the zeros too).
const NONZERO: [&[usize]; DIM] = [
    &[0, 4, 5, 6],
    &[1, 4, 5, 6],
    &[2, 4, 5, 6],
    &[3, 4, 5, 6],
    &[7],
    &[8],
    &[9],
    &[0, 1, 2, 3, 4, 7],
    &[0, 1, 2, 3, 5, 8],
    &[0, 1, 2, 3, 6, 9],
];

/// The scaled right-hand side of the augmented system (`variations`: with Φ and z).
#[inline(always)]
fn rhs(p: &Params, omega: f64, period: f64, s: &Aug, variations: bool) -> Aug {
    let f = drift_one(p, omega, &s.y);
    let mut d = Aug {
        y: f.map(|v| period * v),
        phi: [[0.0; DIM]; DIM],
        z: [0.0; DIM],
    };
    if variations {
        let j = jacobian(p, &s.y);
        for (a, cols) in NONZERO.iter().enumerate() {
            let mut zz = 0.0;
            for &c in cols.iter() {
                let jac = j[a][c];
                if jac == 0.0 {
                    continue;
                }
                zz += jac * s.z[c];
                for b in 0..DIM {
                    d.phi[a][b] += jac * s.phi[c][b];
                }
            }
            d.z[a] = period * zz + f[a];
            for b in 0..DIM {
                d.phi[a][b] *= period;
            }
        }
    }
    d
}

/// One step `h` (in τ) of `method` on the augmented system.
#[inline(always)]
fn step(p: &Params, omega: f64, period: f64, s: &Aug, h: f64, m: Method, var: bool) -> Aug {
    crate::integrate::step(
        m,
        s,
        h,
        &mut Rhs {
            p,
            omega,
            period,
            var,
        },
    )
}

/// The augmented system's right-hand side; ω is constant, so every node's is the same.
struct Rhs<'a> {
    p: &'a Params,
    omega: f64,
    period: f64,
    var: bool,
}

impl StageDrift<Aug> for Rhs<'_> {
    #[inline(always)]
    fn at(&mut self, _node: Node, s: &Aug) -> Aug {
        rhs(self.p, self.omega, self.period, s, self.var)
    }
}

fn check(p: &Params, omega: f64, y0: &[f64; DIM], period: f64) -> Result<(), ModelError> {
    p.validate()?;
    let bad = |name: &str, value: f64, allowed: &str| ModelError::Param {
        name: name.into(),
        value,
        allowed: allowed.into(),
    };
    if !omega.is_finite() {
        return Err(bad("omega", omega, "a finite number"));
    }
    if !(period.is_finite() && period > 0.0) {
        return Err(bad("period", period, "> 0 and finite"));
    }
    if let Some(v) = y0.iter().find(|v| !v.is_finite()) {
        return Err(bad("initial state", *v, "finite values"));
    }
    Ok(())
}

/// Integrate `y0` over `[0, period]` in `steps` steps of `method` (at the
/// constant `omega`, without noise), with the variational equations when
/// `variations`, and the states at every step when `sample`.
#[allow(clippy::too_many_arguments)]
pub fn flow(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    period: f64,
    steps: usize,
    method: Method,
    variations: bool,
    sample: bool,
) -> Result<Flow, ModelError> {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("fma") {
        // SAFETY: the feature was just detected.
        return unsafe { flow_fma(p, omega, y0, period, steps, method, variations, sample) };
    }
    flow_in(p, omega, y0, period, steps, method, variations, sample)
}

/// [`flow`] compiled with hardware fused multiply-add. The model's `mul_add`
/// is exact either way (one rounding), so the bits are the same; without the
/// target feature each one is a call to a software `fma`, which made an
/// orbit's flow about 3× slower. (A function, not a closure: a closure would
/// be compiled on its own, without the feature.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
#[allow(clippy::too_many_arguments)]
fn flow_fma(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    period: f64,
    steps: usize,
    method: Method,
    variations: bool,
    sample: bool,
) -> Result<Flow, ModelError> {
    flow_in(p, omega, y0, period, steps, method, variations, sample)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn flow_in(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    period: f64,
    steps: usize,
    method: Method,
    variations: bool,
    sample: bool,
) -> Result<Flow, ModelError> {
    check(p, omega, y0, period)?;
    if steps == 0 {
        return Err(ModelError::Param {
            name: "steps".into(),
            value: 0.0,
            allowed: ">= 1".into(),
        });
    }
    let mut phi = [[0.0; DIM]; DIM];
    for (a, row) in phi.iter_mut().enumerate() {
        row[a] = 1.0;
    }
    let mut s = Aug {
        y: *y0,
        phi,
        z: [0.0; DIM],
    };
    let h = 1.0 / steps as f64;
    let mut samples = Vec::with_capacity(if sample { steps + 1 } else { 0 });
    if sample {
        samples.push(s.y);
    }
    for _ in 0..steps {
        s = step(p, omega, period, &s, h, method, variations);
        if sample {
            samples.push(s.y);
        }
    }
    if s.y.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite(
            "the orbit's flow went non-finite (a period or a state far off the orbit)".into(),
        ));
    }
    Ok(Flow {
        end: s.y,
        monodromy: s.phi,
        d_period: s.z,
        samples,
    })
}

/// From `y0`, the first state with `θ_LF` on a multiple of 2π above its
/// start (the Poincaré section), and the time it took: steps of `dt` until
/// the crossing, then the partial step that lands on it, by bisection to
/// rounding. `None` if no crossing within `max_time`.
pub fn to_section(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    dt: f64,
    method: Method,
    max_time: f64,
) -> Result<Option<([f64; DIM], f64)>, ModelError> {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("fma") {
        // SAFETY: the feature was just detected.
        return unsafe { section_fma(p, omega, y0, dt, method, max_time) };
    }
    section_in(p, omega, y0, dt, method, max_time)
}

/// [`to_section`] with hardware fused multiply-add (as [`flow_fma`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn section_fma(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    dt: f64,
    method: Method,
    max_time: f64,
) -> Result<Option<([f64; DIM], f64)>, ModelError> {
    section_in(p, omega, y0, dt, method, max_time)
}

#[inline(always)]
fn section_in(
    p: &Params,
    omega: f64,
    y0: &[f64; DIM],
    dt: f64,
    method: Method,
    max_time: f64,
) -> Result<Option<([f64; DIM], f64)>, ModelError> {
    check(p, omega, y0, dt)?;
    let level = ((y0[0] / TAU).floor() + 1.0) * TAU;
    let one = |y: &[f64; DIM], h: f64| -> [f64; DIM] {
        let s = Aug {
            y: *y,
            phi: [[0.0; DIM]; DIM],
            z: [0.0; DIM],
        };
        step(p, omega, h, &s, 1.0, method, false).y
    };
    let mut y = *y0;
    let mut t = 0.0;
    while t < max_time {
        let next = one(&y, dt);
        if next.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite(
                "non-finite state before the section".into(),
            ));
        }
        if next[0] >= level {
            // θ_LF(h) − level changes sign on [0, dt]: bisect the step size.
            let (mut a, mut b) = (0.0, dt);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if one(&y, m)[0] >= level {
                    b = m;
                } else {
                    a = m;
                }
            }
            let mut end = one(&y, b);
            end[0] = level;
            return Ok(Some((end, t + b)));
        }
        y = next;
        t += dt;
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LEGS;

    fn state(seed: u64) -> [f64; DIM] {
        let mut y = [0.0; DIM];
        let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
        for v in y.iter_mut() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            *v = (s >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0;
        }
        y
    }

    /// The analytic Jacobian against central differences of the drift.
    #[test]
    fn jacobian_matches_finite_differences() {
        for (seed, p) in [
            (1, Params::horse()),
            (2, Params::camel()),
            (3, Params::horse()),
        ] {
            let y = state(seed);
            let j = jacobian(&p, &y);
            for c in 0..DIM {
                let e = 1e-6;
                let (mut a, mut b) = (y, y);
                a[c] += e;
                b[c] -= e;
                let (fa, fb) = (drift_one(&p, 1.3, &a), drift_one(&p, 1.3, &b));
                for r in 0..DIM {
                    let fd = (fa[r] - fb[r]) / (2.0 * e);
                    assert!(
                        (fd - j[r][c]).abs() < 1e-8,
                        "J[{r}][{c}] = {} vs {fd}",
                        j[r][c]
                    );
                }
            }
        }
    }

    /// Every entry of the Jacobian outside [`NONZERO`] is zero, at any state.
    #[test]
    fn the_jacobian_is_zero_outside_its_structure() {
        for seed in 1..20 {
            let p = if seed % 2 == 0 {
                Params::horse()
            } else {
                Params::camel()
            };
            let j = jacobian(&p, &state(seed));
            for (a, row) in j.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    assert!(NONZERO[a].contains(&c) || *v == 0.0, "J[{a}][{c}] = {v}");
                }
                assert!(NONZERO[a].windows(2).all(|w| w[0] < w[1]));
            }
        }
    }

    /// The monodromy is the derivative of the discrete flow map, for every method.
    #[test]
    fn monodromy_is_the_derivative_of_the_discrete_map() {
        let p = Params::camel();
        let y0 = state(9);
        for m in Method::ALL {
            let f = flow(&p, 1.5, &y0, 3.0, 300, m, true, false).unwrap();
            for c in 0..DIM {
                let e = 1e-6;
                let (mut a, mut b) = (y0, y0);
                a[c] += e;
                b[c] -= e;
                let fa = flow(&p, 1.5, &a, 3.0, 300, m, false, false).unwrap().end;
                let fb = flow(&p, 1.5, &b, 3.0, 300, m, false, false).unwrap().end;
                for r in 0..DIM {
                    let fd = (fa[r] - fb[r]) / (2.0 * e);
                    assert!(
                        (fd - f.monodromy[r][c]).abs() < 1e-6 * (1.0 + fd.abs()),
                        "{m:?}"
                    );
                }
            }
            let e = 1e-6;
            let fa = flow(&p, 1.5, &y0, 3.0 + e, 300, m, false, false)
                .unwrap()
                .end;
            let fb = flow(&p, 1.5, &y0, 3.0 - e, 300, m, false, false)
                .unwrap()
                .end;
            for r in 0..DIM {
                let fd = (fa[r] - fb[r]) / (2.0 * e);
                assert!(
                    (fd - f.d_period[r]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{m:?} dT"
                );
            }
        }
    }

    /// The pronk with the body at rest: `θ̇ = ω − g cos θ`, period
    /// `2π / √(ω² − g²)`; the section is reached at the analytic time.
    #[test]
    fn the_pronk_period_is_analytic() {
        let p = Params::horse();
        let (omega, g) = (1.5, p.g);
        let period = TAU / (omega * omega - g * g).sqrt();
        let mut y0 = [0.0; DIM];
        let (end, t) = to_section(&p, omega, &y0, 0.01, Method::Rk4, 100.0)
            .unwrap()
            .unwrap();
        assert!((t - period).abs() < 1e-8, "{t} vs {period}");
        assert_eq!(end[0], TAU);
        y0[1] = 0.0;
        let f = flow(&p, omega, &y0, period, 2000, Method::Rk4, false, false).unwrap();
        for i in 0..LEGS {
            assert!((f.end[i] - TAU).abs() < 1e-10);
        }
    }
}

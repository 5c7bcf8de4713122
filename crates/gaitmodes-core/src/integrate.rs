//! Fixed-step integrators: Euler–Maruyama, stochastic Heun, classic RK4.
//!
//! The noise is additive and acts on the phases only, so Itô and
//! Stratonovich readings coincide. Euler–Maruyama has deterministic order 1,
//! Heun order 2 (strong order 1 with noise), RK4 order 4 (σ = 0 only).

use crate::model::{ModelError, Params, MODES, MODE_NAMES};

/// An integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Euler–Maruyama (the default).
    Euler,
    /// Stochastic Heun (predictor–corrector, trapezoidal).
    Heun,
    /// Classic fourth-order Runge–Kutta, deterministic runs only.
    Rk4,
}

/// Where in a step a stage evaluates the drift (its time, for a schedule of ω).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    /// `t`.
    Start,
    /// `t + h/2`.
    Half,
    /// `t + h`.
    End,
}

/// A state the methods step, with the three element-wise operations their
/// stages need. Each is one IEEE operation an element (`axpy` and
/// `twice_plus` one fused multiply-add), so a lane of a SIMD state and a
/// scalar state give the same bits.
pub trait Stages: Sized {
    /// `self + h·k`.
    fn axpy(&self, h: f64, k: &Self) -> Self;
    /// `2·self + b`.
    fn twice_plus(&self, b: &Self) -> Self;
    /// `self + b`.
    fn plus(&self, b: &Self) -> Self;
}

/// The drift a method's stages evaluate: at a node of the step, and what a
/// step adds to Heun's predictor (the noise increment; nothing by default).
///
/// A trait, not closures: the kernel calls [`step`] from functions compiled
/// for an instruction set, and a closure would be compiled without it.
pub trait StageDrift<S> {
    /// The drift at `node` in the state `s`.
    fn at(&mut self, node: Node, s: &S) -> S;
    /// Heun's predictor with the step's additions.
    #[inline(always)]
    fn predict(&self, s: S) -> S {
        s
    }
}

/// One step `h` of `method` from `s`: the stages of Euler, Heun and RK4 and
/// their weights, written once (the kernel's SIMD lanes and the orbit's
/// variational system both step through here).
#[inline(always)]
pub fn step<S: Stages, D: StageDrift<S>>(method: Method, s: &S, h: f64, f: &mut D) -> S {
    match method {
        Method::Euler => s.axpy(h, &f.at(Node::Start, s)),
        Method::Heun => {
            let k1 = f.at(Node::Start, s);
            let pred = f.predict(s.axpy(h, &k1));
            let k2 = f.at(Node::End, &pred);
            s.axpy(0.5 * h, &k1.plus(&k2))
        }
        Method::Rk4 => {
            let k1 = f.at(Node::Start, s);
            let k2 = f.at(Node::Half, &s.axpy(0.5 * h, &k1));
            let k3 = f.at(Node::Half, &s.axpy(0.5 * h, &k2));
            let k4 = f.at(Node::End, &s.axpy(h, &k3));
            s.axpy(h / 6.0, &k2.twice_plus(&k1).plus(&k3.twice_plus(&k4)))
        }
    }
}

impl Method {
    /// Every method, in the order users see them (the first is the default).
    pub const ALL: [Method; 3] = [Method::Euler, Method::Heun, Method::Rk4];

    /// Parse `"euler" | "heun" | "rk4"`.
    pub fn parse(name: &str) -> Result<Self, ModelError> {
        match name {
            "euler" => Ok(Method::Euler),
            "heun" => Ok(Method::Heun),
            "rk4" => Ok(Method::Rk4),
            other => Err(ModelError::Shape(format!(
                "method = {other:?}: allowed 'euler', 'heun', 'rk4'"
            ))),
        }
    }

    /// The method's name as users write it.
    pub fn name(self) -> &'static str {
        match self {
            Method::Euler => "euler",
            Method::Heun => "heun",
            Method::Rk4 => "rk4",
        }
    }

    /// Deterministic order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
        }
    }

    /// |R(z)| of the method's stability polynomial at `z = re + i·im`.
    fn amplification(self, re: f64, im: f64) -> f64 {
        // Horner on 1 + z + z²/2 + … truncated at the method's order.
        let coeffs: &[f64] = match self {
            Method::Euler => &[1.0, 1.0],
            Method::Heun => &[1.0, 1.0, 0.5],
            Method::Rk4 => &[1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0],
        };
        let (mut pr, mut pi) = (0.0, 0.0);
        for &c in coeffs.iter().rev() {
            let (nr, ni) = (pr * re - pi * im + c, pr * im + pi * re);
            pr = nr;
            pi = ni;
        }
        pr.hypot(pi)
    }
}

/// The step limit of `method` on the linear body mode `μ̈ = -γ μ̇ - k μ`:
/// the mode decays (`|R(λ dt)| < 1` for both eigenvalues λ) for every
/// `dt` below it, and `dt` at or above it is refused.
///
/// Returns 0 when no step is stable (an undamped mode under Euler or Heun).
///
/// ```
/// use gaitmodes_core::integrate::{mode_step_limit, Method};
/// // Euler on an underdamped mode is stable for dt < γ/k.
/// assert!((mode_step_limit(Method::Euler, 4.0, 16.0) - 0.25).abs() < 1e-9);
/// ```
pub fn mode_step_limit(method: Method, gamma: f64, k: f64) -> f64 {
    // In units of the mode's own rate s (γ/s and k/s² at most 1): the
    // eigenvalues of a mode as stiff or as damped as 1e308 do not overflow,
    // and the limit is the scaled one over s.
    let s = gamma.abs().max(k.abs().sqrt());
    if !s.is_finite() {
        return 0.0;
    }
    if s == 0.0 {
        return f64::INFINITY;
    }
    scaled_step_limit(method, gamma / s, k / s / s) / s
}

/// [`mode_step_limit`] of a mode with |γ| ≤ 1 and |k| ≤ 1.
fn scaled_step_limit(method: Method, gamma: f64, k: f64) -> f64 {
    let disc = gamma * gamma - 4.0 * k;
    let eig: [(f64, f64); 2] = if disc >= 0.0 {
        let r = disc.sqrt();
        // The smaller root from the product of the two (k), not a difference
        // that cancels when k is small beside γ².
        let big = -(gamma + r) / 2.0;
        let small = if big != 0.0 { k / big } else { 0.0 };
        [(big, 0.0), (small, 0.0)]
    } else {
        let r = (-disc).sqrt();
        [(-gamma / 2.0, r / 2.0), (-gamma / 2.0, -r / 2.0)]
    };
    let mut limit = f64::INFINITY;
    for (re, im) in eig {
        let mag = re.hypot(im);
        if mag == 0.0 {
            continue;
        }
        // On the imaginary axis only RK4's region has an interval; Euler's and
        // Heun's touch it at z = 0 alone.
        if re >= 0.0 && method != Method::Rk4 {
            return 0.0;
        }
        let unstable = |h: f64| method.amplification(re * h, im * h) > 1.0;
        // Every explicit RK region here lies within |z| < 3: scan, then bisect.
        let h_max = 3.0 / mag;
        let scan = 3000;
        let mut lo = 0.0;
        let mut hi = None;
        for j in 1..=scan {
            let h = h_max * j as f64 / scan as f64;
            if unstable(h) {
                hi = Some(h);
                break;
            }
            lo = h;
        }
        let Some(mut hi) = hi else { continue };
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if unstable(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        // |R| = 1 on the boundary itself is not decay (Heun at dt = 0.5 on the
        // pitch mode keeps |R| = 1, and the legs' forcing grows μ_B), and the
        // bisection finds the boundary only to rounding: the limit is taken a
        // relative 1e-12 on the safe side, so that a dt at the documented
        // limit (0.25, 0.5) is refused.
        limit = limit.min(lo * (1.0 - 1e-12));
    }
    limit
}

/// The step limit over all three body modes, with the mode that sets it.
pub fn step_limit(method: Method, p: &Params) -> (f64, usize) {
    let mut best = (f64::INFINITY, 0);
    for x in 0..MODES {
        let h = mode_step_limit(method, p.gamma[x], p.k[x]);
        if h < best.0 {
            best = (h, x);
        }
    }
    best
}

/// Check `dt` against the method: positive, finite, below the stability limit,
/// and RK4 only without noise.
pub fn check_step(method: Method, p: &Params, dt: f64) -> Result<(), ModelError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ModelError::Param {
            name: "dt".into(),
            value: dt,
            allowed: "a finite number > 0".into(),
        });
    }
    if method == Method::Rk4 && p.sigma != 0.0 {
        return Err(ModelError::Param {
            name: "sigma".into(),
            value: p.sigma,
            allowed: "0 with method 'rk4' (use 'euler' or 'heun' for noise)".into(),
        });
    }
    let (limit, x) = step_limit(method, p);
    if limit == 0.0 {
        return Err(ModelError::Param {
            name: format!("gamma_{}", MODE_NAMES[x]),
            value: p.gamma[x],
            allowed: format!(
                "> 0 with method '{}' (an undamped mode is unstable at every dt; use 'rk4')",
                method.name()
            ),
        });
    }
    if dt >= limit {
        return Err(ModelError::Param {
            name: "dt".into(),
            value: dt,
            allowed: format!(
                "< {limit:.6} for method '{}' (stability limit of mode {} with gamma_{} = {}, k_{} = {})",
                method.name(),
                MODE_NAMES[x],
                MODE_NAMES[x],
                p.gamma[x],
                MODE_NAMES[x],
                p.k[x]
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::DIM;
    use crate::schedule::Schedule;

    #[test]
    fn euler_limit_is_gamma_over_k_when_underdamped() {
        for (g, k) in [(2.0, 3.9), (1.8, 4.0), (4.0, 16.0), (0.5, 1.0)] {
            let h = mode_step_limit(Method::Euler, g, k);
            assert!((h - g / k).abs() < 1e-9, "{g} {k}: {h}");
        }
    }

    #[test]
    fn a_step_at_the_limit_is_refused_and_one_just_below_runs() {
        // The pitch mode (γ_B = 4, k_B = 16) has exact limits 0.25 (Euler,
        // γ/k) and 0.5 (Heun: z = −1 ± i√3 gives R(z) = −1). |R| = 1 there
        // is no decay, so dt at the limit is refused, as documented.
        let p = Params::horse();
        for (method, exact) in [(Method::Euler, 0.25), (Method::Heun, 0.5)] {
            let (limit, x) = step_limit(method, &p);
            assert_eq!(MODE_NAMES[x], "B");
            assert!(limit < exact && exact - limit < 1e-9, "{method:?}: {limit}");
            assert!(
                check_step(method, &p, exact).is_err(),
                "{method:?} at {exact}"
            );
            assert!(check_step(method, &p, exact * (1.0 - 1e-9)).is_ok());
        }
        let (limit, _) = step_limit(Method::Rk4, &p);
        assert!(check_step(Method::Rk4, &p, limit).is_err());
        assert!(check_step(Method::Rk4, &p, limit * (1.0 - 1e-9)).is_ok());
        // Below the limit the mode decays: |R| < 1 at both eigenvalues.
        for method in [Method::Euler, Method::Heun, Method::Rk4] {
            let (limit, _) = step_limit(method, &p);
            let h = limit * (1.0 - 1e-9);
            let r = (4.0f64 * 16.0 - 4.0 * 4.0).sqrt() / 2.0;
            assert!(method.amplification(-2.0 * h, r * h) < 1.0);
        }
    }

    #[test]
    fn euler_limit_overdamped_is_two_over_fastest_rate() {
        let (g, k) = (10.0f64, 1.0f64);
        let fast = (g + (g * g - 4.0 * k).sqrt()) / 2.0;
        assert!((mode_step_limit(Method::Euler, g, k) - 2.0 / fast).abs() < 1e-9);
    }

    #[test]
    fn extreme_modes_give_tiny_limits_not_overflow() {
        // As stiff as 1e308: RK4's limit on the imaginary axis, 2√2/√k.
        let h = mode_step_limit(Method::Rk4, 0.0, 1e308);
        assert!((h * 1e154 - 2.0 * 2.0f64.sqrt()).abs() < 1e-6, "{h}");
        // As damped as 1e300: Euler's 2/γ on the fast eigenvalue −γ.
        let h = mode_step_limit(Method::Euler, 1e300, 1.0);
        assert!((h * 1e300 - 2.0).abs() < 1e-9, "{h}");
        for m in [Method::Euler, Method::Heun, Method::Rk4] {
            let h = mode_step_limit(m, 1e308, 1e308);
            assert!(h > 0.0 && h < 1e-300, "{m:?} {h}");
            assert_eq!(mode_step_limit(m, f64::INFINITY, 1.0), 0.0);
        }
    }

    #[test]
    fn undamped_mode() {
        assert_eq!(mode_step_limit(Method::Euler, 0.0, 4.0), 0.0);
        assert_eq!(mode_step_limit(Method::Heun, 0.0, 4.0), 0.0);
        // RK4 is stable on the imaginary axis up to |z| = 2√2.
        let h = mode_step_limit(Method::Rk4, 0.0, 4.0);
        assert!((h - 2.0f64.sqrt()).abs() < 1e-6, "{h}");
    }

    #[test]
    fn overdamped_limits_are_set_by_the_fast_eigenvalue() {
        // γ = 5, k = 4: eigenvalues −1 and −4. On the real axis Euler and
        // Heun are stable for z ∈ [−2, 0], so both allow dt < 2/4.
        for method in [Method::Euler, Method::Heun] {
            let h = mode_step_limit(method, 5.0, 4.0);
            assert!((h - 0.5).abs() < 1e-9, "{method:?}: {h}");
        }
        let h = mode_step_limit(Method::Rk4, 5.0, 4.0) * 4.0;
        assert!((h - 2.785_293_563).abs() < 1e-6, "{h}");
        // Whatever the damping, the slow eigenvalue never sets the limit:
        // 2 / |fast| for Euler, with |fast| = (γ + √(γ² − 4k)) / 2.
        for (g, k) in [(5.0f64, 5.0f64), (4.0, 3.99), (10.0, 0.5)] {
            let fast = (g + (g * g - 4.0 * k).sqrt()) / 2.0;
            let h = mode_step_limit(Method::Euler, g, k);
            assert!((h - 2.0 / fast).abs() < 1e-9, "{g} {k}: {h}");
        }
    }

    #[test]
    fn a_slow_mode_has_a_long_limit() {
        // |λ| = 0.1 (γ = 0.2, k = 0.01): Euler's limit γ/k = 20, found even
        // though it lies far beyond 1.
        let h = mode_step_limit(Method::Euler, 0.2, 0.01);
        assert!((h - 20.0).abs() < 1e-6, "{h}");
    }

    #[test]
    fn check_step_refuses_non_positive_and_non_finite_steps() {
        let p = Params::horse();
        for dt in [0.0, -0.01, -0.0, f64::INFINITY, f64::NAN, f64::NEG_INFINITY] {
            assert!(check_step(Method::Euler, &p, dt).is_err(), "{dt}");
        }
        assert!(check_step(Method::Euler, &p, 0.01).is_ok());
    }

    #[test]
    fn the_first_mode_at_the_limit_is_named() {
        // Three identical modes: the error names P, the first.
        let p = Params {
            gamma: [2.0; 3],
            k: [4.0; 3],
            ..Params::horse()
        };
        let (limit, x) = step_limit(Method::Euler, &p);
        assert_eq!((limit, x), (mode_step_limit(Method::Euler, 2.0, 4.0), 0));
        let msg = check_step(Method::Euler, &p, 0.6).unwrap_err().to_string();
        assert!(msg.contains("stability limit of mode P"), "{msg}");
        // The mode that sets the limit is named, whichever it is.
        let p = Params {
            k: [3.9, 40.0, 16.0],
            ..Params::horse()
        };
        assert_eq!(step_limit(Method::Euler, &p).1, 1);
    }

    #[test]
    fn each_method_converges_at_its_order() {
        // A step of h from the same state, against a 64× finer RK4 run: the
        // error over a fixed time falls as h^order (Richardson: the log2 of
        // the ratio of the errors at h and h/2).
        let p = Params::camel();
        let s = Schedule::new(vec![0.0, 2.0], vec![0.8, 2.4]).unwrap();
        let y0 = [0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.0, 0.3, -0.1];
        // Through the engine (its kernel is the only stepper), one trajectory.
        let run = |method: Method, h: f64| {
            use crate::engine::{run_batch, Batch, RunConfig};
            let init = ndarray::Array2::from_shape_vec((1, DIM), y0.to_vec()).unwrap();
            let (params, schedules) = ([p], [s.clone()]);
            let batch = Batch {
                params: &params,
                schedules: &schedules,
                init: init.view(),
                ids: &[0],
            };
            let cfg = RunConfig {
                method,
                dt: h,
                n_steps: (2.0 / h).round() as u64,
                seed: 0,
                record: None,
                stats: None,
            };
            let out = run_batch(&batch, &cfg).unwrap();
            let y: [f64; DIM] = std::array::from_fn(|j| out.state[[0, j]]);
            y
        };
        let exact = run(Method::Rk4, 0.05 / 64.0);
        let err = |y: [f64; DIM]| {
            y.iter()
                .zip(&exact)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        for method in [Method::Euler, Method::Heun, Method::Rk4] {
            let (e1, e2) = (err(run(method, 0.05)), err(run(method, 0.025)));
            let order = (e1 / e2).log2();
            assert!(
                (order - method.order() as f64).abs() < 0.25,
                "{method:?}: {order} ({e1}, {e2})"
            );
        }
    }

    #[test]
    fn rk4_real_axis_limit() {
        // Overdamped, nearly real eigenvalue: RK4's real-axis interval is ~2.7853.
        let (g, k) = (100.0f64, 1e-6f64);
        let fast = (g + (g * g - 4.0 * k).sqrt()) / 2.0;
        let h = mode_step_limit(Method::Rk4, g, k) * fast;
        assert!((h - 2.785_293_563).abs() < 1e-6, "{h}");
    }
}

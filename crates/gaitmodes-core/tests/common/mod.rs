//! A plain scalar implementation of the model, written from the paper
//! (Tero et al., eqs. for θ̇_i and μ̈_X, and the caption of Fig. 1), for the
//! tests to compare the engine with.
//!
//! It shares no code with the crate's numerics: its own parameters and
//! presets, its own drift (the paper's equations term by term), its own
//! integrators, phase wrapping, event location, ω(t) interpolation and
//! window statistics, one trajectory at a time with `std`'s `sin`/`cos`. Only
//! the standard normals come from the crate (`noise::normals4`, whose Philox
//! and Box–Muller the Python tests check against known answers and an
//! independent NumPy implementation).

#![allow(dead_code, clippy::needless_range_loop)]

use std::f64::consts::{PI, TAU};

use gaitmodes_core::noise::normals4;

/// Parameters as the paper names them: `N_i = −g + Σ_X n_iX μ_X`,
/// `μ̈_X = −γ_X μ̇_X − k_X μ_X + Σ_i n_iX sin θ_i`.
#[derive(Clone, Copy, Debug)]
pub struct RefParams {
    pub g: f64,
    /// γ_P, γ_T, γ_B.
    pub gamma: [f64; 3],
    /// k_P, k_T, k_B.
    pub k: [f64; 3],
    pub sigma: f64,
    /// n_iX, rows LF (0), RF (1), LH (2), RH (3); columns P, T, B.
    pub n: [[f64; 3]; 4],
}

/// The paper's coupling: "let n_0P = n_2P = −1 and n_1P = n_3P = 1. Similarly,
/// let n_0T = n_3T = −1 and n_1T = n_2T = 1 and let n_0B = n_1B = −1,
/// n_2B = n_3B = 1."
pub const PAPER_N: [[f64; 3]; 4] = {
    let (p, t, b) = (
        [-1.0, 1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0, 1.0],
    );
    [
        [p[0], t[0], b[0]],
        [p[1], t[1], b[1]],
        [p[2], t[2], b[2]],
        [p[3], t[3], b[3]],
    ]
};

/// "In all of the numerical calculations, g = 0.5, γ_B = 4.0, k_P = 3.9,
/// k_T = 4.0 and k_B = 16.0"; (c)–(e): γ_P = 2.0 and γ_T = 1.8.
pub fn horse() -> RefParams {
    RefParams {
        g: 0.5,
        gamma: [2.0, 1.8, 4.0],
        k: [3.9, 4.0, 16.0],
        sigma: 0.0,
        n: PAPER_N,
    }
}

/// (f)–(h): γ_P = 1.8 and γ_T = 2.0.
pub fn camel() -> RefParams {
    RefParams {
        gamma: [1.8, 2.0, 4.0],
        ..horse()
    }
}

impl RefParams {
    /// The same numbers as the crate's parameter type.
    pub fn to_engine(self) -> gaitmodes_core::Params {
        gaitmodes_core::Params {
            g: self.g,
            gamma: self.gamma,
            k: self.k,
            sigma: self.sigma,
            n: self.n,
        }
    }
}

/// State `[θ_LF, θ_RF, θ_LH, θ_RH, μ_P, μ_T, μ_B, μ̇_P, μ̇_T, μ̇_B]`.
pub type State = [f64; 10];

/// The right-hand side, one equation per line as the paper writes it.
pub fn drift(p: &RefParams, omega: f64, y: &State) -> State {
    let (mu_p, mu_t, mu_b) = (y[4], y[5], y[6]);
    let n = &p.n;
    let mut dy = [0.0; 10];
    for i in 0..4 {
        let normal = -p.g + n[i][0] * mu_p + n[i][1] * mu_t + n[i][2] * mu_b;
        dy[i] = omega + normal * y[i].cos();
    }
    let s = [y[0].sin(), y[1].sin(), y[2].sin(), y[3].sin()];
    for x in 0..3 {
        let force = n[0][x] * s[0] + n[1][x] * s[1] + n[2][x] * s[2] + n[3][x] * s[3];
        dy[4 + x] = y[7 + x];
        dy[7 + x] = -p.gamma[x] * y[7 + x] - p.k[x] * y[4 + x] + force;
    }
    dy
}

/// ω(t) through knots, constant outside them.
pub fn interp(knots: &[(f64, f64)], t: f64) -> f64 {
    let (first, last) = (knots[0], knots[knots.len() - 1]);
    if t <= first.0 {
        return first.1;
    }
    if t >= last.0 {
        return last.1;
    }
    let j = knots.iter().rposition(|&(tj, _)| tj <= t).unwrap();
    let ((t0, w0), (t1, w1)) = (knots[j], knots[j + 1]);
    w0 + (w1 - w0) * (t - t0) / (t1 - t0)
}

fn add(y: &State, h: f64, k: &State) -> State {
    std::array::from_fn(|j| y[j] + h * k[j])
}

/// One step of `method` ("euler", "heun", "rk4") with phase noise `dw`.
pub fn step(
    method: &str,
    p: &RefParams,
    w: &dyn Fn(f64) -> f64,
    t: f64,
    dt: f64,
    y: &State,
    dw: &[f64; 4],
) -> State {
    let mut out = match method {
        "euler" => add(y, dt, &drift(p, w(t), y)),
        "heun" => {
            let k1 = drift(p, w(t), y);
            let mut pred = add(y, dt, &k1);
            for i in 0..4 {
                pred[i] += dw[i];
            }
            let k2 = drift(p, w(t + dt), &pred);
            std::array::from_fn(|j| y[j] + 0.5 * dt * (k1[j] + k2[j]))
        }
        "rk4" => {
            let k1 = drift(p, w(t), y);
            let k2 = drift(p, w(t + dt / 2.0), &add(y, dt / 2.0, &k1));
            let k3 = drift(p, w(t + dt / 2.0), &add(y, dt / 2.0, &k2));
            let k4 = drift(p, w(t + dt), &add(y, dt, &k3));
            std::array::from_fn(|j| y[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]))
        }
        other => panic!("unknown method {other}"),
    };
    for i in 0..4 {
        out[i] += dw[i];
    }
    out
}

/// What one run gives, in the engine's terms.
#[derive(Clone, Debug)]
pub struct RefRun {
    /// Final state, phases unwrapped.
    pub state: State,
    /// Recorded states (phases unwrapped) at steps `start, start + every, …`.
    pub records: Vec<State>,
    /// Every touchdown / lift-off of the window, per leg, in time order.
    pub touchdown: [Vec<f64>; 4],
    pub liftoff: [Vec<f64>; 4],
    /// Time in stance within the window, per leg.
    pub stance: [f64; 4],
    /// Min, max and RMS of μ_X over the states of the window (its two ends included).
    pub mode_min: [f64; 3],
    pub mode_max: [f64; 3],
    pub mode_rms: [f64; 3],
}

/// Settings of a run.
#[derive(Clone, Copy, Debug)]
pub struct RefConfig<'a> {
    pub method: &'a str,
    pub dt: f64,
    pub n_steps: u64,
    pub seed: u64,
    /// First step of the analysis window.
    pub window_start: u64,
    /// `(start, every)` of the recorded states.
    pub record: Option<(u64, u64)>,
}

/// Integrate one trajectory; phases are kept in [0, 2π) with their whole
/// cycles counted apart (the model's phases are unbounded).
pub fn run(p: &RefParams, knots: &[(f64, f64)], y0: &State, id: u32, cfg: &RefConfig) -> RefRun {
    let w = |t: f64| interp(knots, t);
    let dt = cfg.dt;
    let mut y = *y0;
    let mut cycles = [0.0; 4];
    // Highest half-cycle reached: touchdown when an odd one is passed
    // (θ mod 2π crosses π), lift-off when an even one is (crosses 2π).
    let mut top = [0i64; 4];
    for i in 0..4 {
        cycles[i] = (y[i] / TAU).floor();
        y[i] -= cycles[i] * TAU;
        top[i] = 2 * cycles[i] as i64 + (y[i] / PI).floor() as i64;
    }
    let unwrapped = |y: &State, cycles: &[f64; 4]| -> State {
        std::array::from_fn(|j| if j < 4 { y[j] + cycles[j] * TAU } else { y[j] })
    };
    let mut out = RefRun {
        state: [0.0; 10],
        records: vec![],
        touchdown: Default::default(),
        liftoff: Default::default(),
        stance: [0.0; 4],
        mode_min: [f64::INFINITY; 3],
        mode_max: [f64::NEG_INFINITY; 3],
        mode_rms: [0.0; 3],
    };
    let mut sumsq = [0.0; 3];
    let mut samples = 0u64;
    let mut sample = |y: &State, out: &mut RefRun| {
        for x in 0..3 {
            out.mode_min[x] = out.mode_min[x].min(y[4 + x]);
            out.mode_max[x] = out.mode_max[x].max(y[4 + x]);
            sumsq[x] += y[4 + x] * y[4 + x];
        }
        samples += 1;
    };
    let recorded = |n: u64| match cfg.record {
        Some((start, every)) => n >= start && (n - start).is_multiple_of(every),
        None => false,
    };
    let mut stance_since: [Option<f64>; 4] = [None; 4];
    for n in 0..cfg.n_steps {
        let t = n as f64 * dt;
        if recorded(n) {
            out.records.push(unwrapped(&y, &cycles));
        }
        let in_window = n >= cfg.window_start;
        if n == cfg.window_start {
            for i in 0..4 {
                // In stance where sin θ ≤ 0: the wrapped phase is in [π, 2π).
                stance_since[i] = (y[i] >= PI).then_some(t);
            }
        }
        if in_window {
            sample(&y, &mut out);
        }
        let mut dw = [0.0; 4];
        if p.sigma > 0.0 {
            let z = normals4(cfg.seed, id, n);
            for i in 0..4 {
                dw[i] = p.sigma * dt.sqrt() * z[i];
            }
        }
        let new = step(cfg.method, p, &w, t, dt, &y, &dw);
        assert!(
            new.iter().all(|v| v.is_finite()),
            "reference went non-finite"
        );
        for i in 0..4 {
            // Half-cycle levels in this leg's frame of whole cycles.
            let reached = 2 * cycles[i] as i64 + (new[i] / PI).floor() as i64;
            while reached > top[i] {
                top[i] += 1;
                if !in_window {
                    continue;
                }
                let level = (top[i] - 2 * cycles[i] as i64) as f64 * PI;
                let te = t + ((level - y[i]) / (new[i] - y[i])).clamp(0.0, 1.0) * dt;
                if top[i] % 2 != 0 {
                    out.touchdown[i].push(te);
                    stance_since[i] = Some(te);
                } else {
                    out.liftoff[i].push(te);
                    if let Some(since) = stance_since[i].take() {
                        out.stance[i] += te - since;
                    }
                }
            }
        }
        let prev = y;
        y = new;
        for i in 0..4 {
            let m = (y[i] / TAU).floor();
            y[i] -= m * TAU;
            cycles[i] += m;
            // A change of stance without an event (a leg that slid back, or
            // came forward again below its highest half-cycle).
            let now = y[i] >= PI;
            if in_window && now != stance_since[i].is_some() {
                let (a, b) = (prev[i], new[i]);
                let level = if b > a {
                    (b / PI).floor()
                } else {
                    (b / PI).ceil()
                } * PI;
                let te = t + ((level - a) / (b - a)).clamp(0.0, 1.0) * dt;
                match stance_since[i].take() {
                    Some(since) => out.stance[i] += te - since,
                    None => stance_since[i] = Some(te),
                }
            }
        }
    }
    let t_end = cfg.n_steps as f64 * dt;
    if recorded(cfg.n_steps) {
        out.records.push(unwrapped(&y, &cycles));
    }
    if cfg.n_steps >= cfg.window_start {
        sample(&y, &mut out);
        for i in 0..4 {
            if let Some(since) = stance_since[i] {
                out.stance[i] += t_end - since;
            }
        }
    }
    for x in 0..3 {
        out.mode_rms[x] = (sumsq[x] / samples as f64).sqrt();
    }
    out.state = unwrapped(&y, &cycles);
    out
}

/// A small deterministic generator for test inputs (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[a, b)`.
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

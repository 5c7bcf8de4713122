//! The time loop over a block of `L` trajectories in structure-of-arrays form.
//!
//! Every quantity is an `[f64; L]` (one lane per trajectory) and every lane
//! loop is branch-free, so LLVM turns it into SIMD code; rare work (events,
//! records, failures) is done lane by lane behind a cheap vector test. Each
//! lane's arithmetic is exactly the same sequence of IEEE operations whatever
//! `L` or the instruction set, so results are bit-identical across blocks,
//! threads and machines.

use std::f64::consts::{PI, TAU};

use ndarray::ArrayViewMut3;

use crate::integrate::Method;
use crate::model::{Params, DIM, LEGS, MODES};
use crate::run::{status, Carry, Origin, RunConfig, Summary, FLUSH_BELOW};
use crate::schedule::{Cursor, Schedule};
use crate::simd::Vector;

type Lanes<const L: usize> = [f64; L];

/// Steps between two flushes of subnormal-bound body-mode values.
const FLUSH_EVERY: u64 = 16;
/// Steps between two looks at the interrupt flag (a relaxed atomic load).
const INTERRUPT_EVERY: u64 = 4096;

/// More half-cycles than this in one step count as a failed (diverged) trajectory.
const MAX_HALF_CYCLES_PER_STEP: f64 = 1000.0;
type State<const L: usize> = [Lanes<L>; DIM];

/// Parameters of the lanes of a block.
struct LaneParams<const L: usize> {
    g: Lanes<L>,
    gamma: [Lanes<L>; MODES],
    k: [Lanes<L>; MODES],
    n: [[Lanes<L>; MODES]; LEGS],
    noise: Lanes<L>,
}

impl<const L: usize> LaneParams<L> {
    fn gather(ps: &[&Params], dt: f64) -> Self {
        let mut out = Self {
            g: [0.0; L],
            gamma: [[0.0; L]; MODES],
            k: [[0.0; L]; MODES],
            n: [[[0.0; L]; MODES]; LEGS],
            noise: [0.0; L],
        };
        for (l, p) in ps.iter().enumerate() {
            out.g[l] = p.g;
            out.noise[l] = p.sigma * dt.sqrt();
            for x in 0..MODES {
                out.gamma[x][l] = p.gamma[x];
                out.k[x][l] = p.k[x];
                for i in 0..LEGS {
                    out.n[i][x][l] = p.n[i][x];
                }
            }
        }
        out
    }
}

/// Parameters of the lanes of one vector.
struct VecParams<V> {
    g: V,
    gamma: [V; MODES],
    k: [V; MODES],
    n: [[V; MODES]; LEGS],
    noise: V,
}

impl<const L: usize> LaneParams<L> {
    /// The parameters of lanes `at..at + V::W`.
    #[inline(always)]
    fn vector<V: Vector>(&self, at: usize) -> VecParams<V> {
        let zero = V::splat(0.0);
        let mut out = VecParams {
            g: V::load(&self.g[at..]),
            gamma: [zero; MODES],
            k: [zero; MODES],
            n: [[zero; MODES]; LEGS],
            noise: V::load(&self.noise[at..]),
        };
        for x in 0..MODES {
            out.gamma[x] = V::load(&self.gamma[x][at..]);
            out.k[x] = V::load(&self.k[x][at..]);
            for i in 0..LEGS {
                out.n[i][x] = V::load(&self.n[i][x][at..]);
            }
        }
        out
    }
}

/// The drift of the model on the lanes of one vector.
#[inline(always)]
fn drift<V: Vector>(p: &VecParams<V>, omega: V, y: &[V; DIM]) -> [V; DIM] {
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
    dy
}

/// The drift of one trajectory: [`drift`] on `f64`, the model's one
/// right-hand side (behind [`Params::drift`](crate::model::Params::drift)).
#[inline(always)]
pub(crate) fn drift_one(p: &crate::model::Params, omega: f64, y: &[f64; DIM]) -> [f64; DIM] {
    let vp = VecParams::<f64> {
        g: p.g,
        gamma: p.gamma,
        k: p.k,
        n: p.n,
        noise: 0.0,
    };
    drift::<f64>(&vp, omega, y)
}

/// `y + h·k`.
#[inline(always)]
fn axpy<V: Vector>(y: &[V; DIM], h: f64, k: &[V; DIM]) -> [V; DIM] {
    let mut out = *y;
    for j in 0..DIM {
        out[j] = V::splat(h).mul_add(k[j], y[j]);
    }
    out
}

/// Method codes for the const parameter of [`step`].
const EULER: u8 = 0;
const HEUN: u8 = 1;
const RK4: u8 = 2;

/// Which lanes need attention after a step.
struct Flags {
    /// Per leg, the lanes (bit `l` for lane `l`) that reached their threshold
    /// (a half-cycle level or 2π), went below 0 or are not finite: each has
    /// an event, a wrap or a failure due.
    due: [u64; LEGS],
    /// Some lane's body modes are not finite.
    bad: bool,
}

/// Where a step's noise comes from.
#[derive(Clone, Copy)]
enum Noise<'a, const L: usize> {
    /// σ = 0 in every lane.
    Off,
    /// Standard normals computed ahead, per leg and lane.
    Given(&'a [Lanes<L>; LEGS]),
}

/// Steps of a block's normals drawn at once by [`BlockNoise`].
const NOISE_AHEAD: usize = 8;

/// Standard normals of a block of trajectories, drawn [`NOISE_AHEAD`] steps
/// at a time in a loop of their own.
///
/// A draw is a long chain of dependent operations (ten Philox rounds, then
/// Box–Muller's logarithm with its division, and its square root) that does
/// not depend on the state. Drawn inside the step, it competed with the drift
/// for registers and for the out-of-order window; drawn apart, the noisy
/// block kernel ran 7–15 % faster (`benches/RESULTS.md`). The numbers are the
/// same.
struct BlockNoise<const L: usize> {
    /// Per step ahead, per leg, per lane.
    buf: [[Lanes<L>; LEGS]; NOISE_AHEAD],
    first: u64,
}

impl<const L: usize> BlockNoise<L> {
    fn new() -> Self {
        Self {
            buf: [[[0.0; L]; LEGS]; NOISE_AHEAD],
            first: u64::MAX,
        }
    }

    /// The normals of `step` for every lane, refilling every [`NOISE_AHEAD`] steps.
    #[inline(always)]
    fn at<V: Vector>(&mut self, seed: u64, ids: &[u64; L], step: u64) -> &[Lanes<L>; LEGS] {
        let ahead = NOISE_AHEAD as u64;
        if self.first == u64::MAX || step < self.first || step >= self.first + ahead {
            self.first = step;
            for (k, out) in self.buf.iter_mut().enumerate() {
                let s = step.wrapping_add(k as u64);
                for at in (0..L).step_by(V::W) {
                    let lanes = <V::Bits as crate::simd::Bits>::load(&ids[at..]);
                    let z = crate::noise::normals::<V>(seed, lanes, s);
                    for i in 0..LEGS {
                        z[i].store(&mut out[i][at..]);
                    }
                }
            }
        }
        &self.buf[(step - self.first) as usize]
    }
}

/// Standard normals of one trajectory for `N::W` steps at a time, computed
/// with the steps in the lanes of `N` (a single trajectory's step has too
/// little work to fill a vector on its own).
struct NoiseAhead<N: Vector> {
    buf: [[f64; 64]; LEGS],
    first: u64,
    _v: std::marker::PhantomData<N>,
}

impl<N: Vector> NoiseAhead<N> {
    fn new() -> Self {
        assert!(N::W <= 64);
        Self {
            buf: [[0.0; 64]; LEGS],
            first: u64::MAX,
            _v: std::marker::PhantomData,
        }
    }

    /// The normals of `step` for trajectory `id`, refilling every `N::W` steps.
    #[inline(always)]
    fn at(&mut self, seed: u64, id: u64, step: u64) -> [f64; LEGS] {
        let w = N::W as u64;
        if self.first == u64::MAX || step < self.first || step >= self.first + w {
            self.first = step;
            let (mut lo, mut hi) = ([0u64; 64], [0u64; 64]);
            for k in 0..N::W {
                let s = step.wrapping_add(k as u64);
                (lo[k], hi[k]) = (s & 0xffff_ffff, s >> 32);
            }
            let load = <N::Bits as crate::simd::Bits>::load;
            let z = crate::noise::normals_at::<N>(
                seed,
                <N::Bits as crate::simd::Bits>::splat(id),
                load(&lo),
                load(&hi),
            );
            for i in 0..LEGS {
                z[i].store(&mut self.buf[i]);
            }
        }
        let k = (step - self.first) as usize;
        [
            self.buf[0][k],
            self.buf[1][k],
            self.buf[2][k],
            self.buf[3][k],
        ]
    }
}

/// One step of every lane, one vector of `V::W` lanes at a time with its
/// state in registers: mode statistics (when `sample`), the noise, the
/// integrator `M`, the subnormal flush (when `flush`), and the tests that
/// send lanes to the rare path: non-finite state, or a phase at or above its
/// threshold `thr` or below 0. The phases before the step go to `old`; the
/// phases after it stay unwrapped in `y` (the rare path wraps them).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn step<V: Vector, const L: usize, const M: u8>(
    p: &LaneParams<L>,
    w: &[Lanes<L>; 3],
    dt: f64,
    noise: Noise<'_, L>,
    y: &mut State<L>,
    thr: &Bounds<L>,
    old: &mut [Lanes<L>; LEGS],
    modes: &mut ModeStats<L>,
    sample: bool,
    flush: bool,
) -> Flags {
    let mut due = [0u64; LEGS];
    let mut bad = false;
    let splat = V::splat;
    for at in (0..L).step_by(V::W) {
        let pv = p.vector::<V>(at);
        let mut s = [splat(0.0); DIM];
        for j in 0..DIM {
            s[j] = V::load(&y[j][at..]);
        }
        if sample {
            modes.add::<V>(at, &s[LEGS..LEGS + MODES]);
        }
        // σ = 0 skips the additions (x + 0 is not x for x = −0, so the
        // compiler could not drop them).
        let dw: Option<[V; LEGS]> = match noise {
            Noise::Off => None,
            Noise::Given(z) => Some([
                pv.noise * V::load(&z[0][at..]),
                pv.noise * V::load(&z[1][at..]),
                pv.noise * V::load(&z[2][at..]),
                pv.noise * V::load(&z[3][at..]),
            ]),
        };
        for i in 0..LEGS {
            s[i].store(&mut old[i][at..]);
        }
        let w0 = V::load(&w[0][at..]);
        match M {
            EULER => {
                let k1 = drift(&pv, w0, &s);
                s = axpy(&s, dt, &k1);
            }
            HEUN => {
                let k1 = drift(&pv, w0, &s);
                let mut pred = axpy(&s, dt, &k1);
                if let Some(dw) = dw {
                    for i in 0..LEGS {
                        pred[i] = pred[i] + dw[i];
                    }
                }
                let k2 = drift(&pv, V::load(&w[2][at..]), &pred);
                for j in 0..DIM {
                    s[j] = splat(0.5 * dt).mul_add(k1[j] + k2[j], s[j]);
                }
            }
            _ => {
                let w1 = V::load(&w[1][at..]);
                let k1 = drift(&pv, w0, &s);
                let k2 = drift(&pv, w1, &axpy(&s, 0.5 * dt, &k1));
                let k3 = drift(&pv, w1, &axpy(&s, 0.5 * dt, &k2));
                let k4 = drift(&pv, V::load(&w[2][at..]), &axpy(&s, dt, &k3));
                for j in 0..DIM {
                    let sum = k2[j].mul_add(splat(2.0), k1[j]) + k3[j].mul_add(splat(2.0), k4[j]);
                    s[j] = splat(dt / 6.0).mul_add(sum, s[j]);
                }
            }
        }
        if let Some(dw) = dw {
            for i in 0..LEGS {
                s[i] = s[i] + dw[i];
            }
        }
        if flush {
            for v in &mut s[LEGS..] {
                *v = V::select(v.abs().lt(splat(FLUSH_BELOW)), splat(0.0), *v);
            }
        }
        // A phase that is not finite is due (±∞ by the threshold tests, NaN
        // by `!(θ ≥ low)`), so only the body modes need this test (6 values,
        // not 10: 4 operations a vector fewer); the rare path catches the rest.
        let mut acc = s[LEGS];
        for v in &s[LEGS + 1..] {
            acc = acc + *v;
        }
        bad |= !V::all(acc.abs().lt(splat(f64::INFINITY)));
        for i in 0..LEGS {
            let (lo, hi) = (V::load(&thr.low[i][at..]), V::load(&thr.high[i][at..]));
            due[i] |= V::lanes(s[i].ge(hi) | s[i].nge(lo)) << at;
        }
        for j in 0..DIM {
            s[j].store(&mut y[j][at..]);
        }
    }
    Flags { due, bad }
}

/// Whether a whole number (a half-cycle count) is odd: the phase is past π
/// in its cycle, i.e. in stance.
#[inline(always)]
fn odd(h: f64) -> bool {
    (h * 0.5).floor() * 2.0 != h
}

/// The half-cycle a wrapped phase (in [0, 2π)) is in, as the bounds whose
/// crossing sends its lane down the rare path: `[0, π)` in swing, `[π, 2π)`
/// in stance. Forward past the upper bound is a touchdown or a lift-off when
/// the phase passes its highest half-cycle yet; any other crossing (a leg
/// that slides back, or comes forward again after it did) only changes
/// whether the leg is in stance.
#[inline(always)]
fn bounds(y: f64) -> (f64, f64) {
    if y >= PI {
        (PI, TAU)
    } else {
        (0.0, PI)
    }
}

/// Per leg and lane, the bounds of [`bounds`].
struct Bounds<const L: usize> {
    low: [Lanes<L>; LEGS],
    high: [Lanes<L>; LEGS],
}

impl<const L: usize> Bounds<L> {
    fn set(&mut self, i: usize, l: usize, y: f64) {
        (self.low[i][l], self.high[i][l]) = bounds(y);
    }
}

/// ω of every lane at `t`: once for a shared schedule, lane by lane otherwise.
struct Omega<'a, const L: usize> {
    scheds: [&'a Schedule; L],
    cursors: [Cursor; L],
    shared: bool,
}

impl<'a, const L: usize> Omega<'a, L> {
    fn new(scheds: [&'a Schedule; L]) -> Self {
        let shared = scheds
            .iter()
            .all(|s| std::ptr::eq(*s, scheds[0]) || **s == *scheds[0]);
        Self {
            scheds,
            cursors: [Cursor::default(); L],
            shared,
        }
    }

    #[inline(always)]
    fn at(&mut self, t: f64) -> Lanes<L> {
        if self.shared {
            [self.cursors[0].at(self.scheds[0], t); L]
        } else {
            let mut w = [0.0; L];
            for l in 0..L {
                w[l] = self.cursors[l].at(self.scheds[l], t);
            }
            w
        }
    }
}

/// Minimum, maximum and sum of squares of each body mode over the window.
struct ModeStats<const L: usize> {
    min: [Lanes<L>; MODES],
    max: [Lanes<L>; MODES],
    sq: [Lanes<L>; MODES],
    samples: u64,
}

impl<const L: usize> ModeStats<L> {
    fn new() -> Self {
        Self {
            min: [[f64::INFINITY; L]; MODES],
            max: [[f64::NEG_INFINITY; L]; MODES],
            sq: [[0.0; L]; MODES],
            samples: 0,
        }
    }

    /// Add the modes `mu` of lanes `at..at + V::W` (the caller counts samples).
    #[inline(always)]
    fn add<V: Vector>(&mut self, at: usize, mu: &[V]) {
        for x in 0..MODES {
            let m = mu[x];
            V::load(&self.min[x][at..])
                .min(m)
                .store(&mut self.min[x][at..]);
            V::load(&self.max[x][at..])
                .max(m)
                .store(&mut self.max[x][at..]);
            m.mul_add(m, V::load(&self.sq[x][at..]))
                .store(&mut self.sq[x][at..]);
        }
    }
}

/// Inputs of one block.
pub(crate) struct BlockIn<'a, const L: usize> {
    pub params: [&'a Params; L],
    pub schedules: [&'a Schedule; L],
    /// Each lane's state at the first step ([`Carry::fresh`] for a new run).
    pub start: [Carry; L],
    pub ids: [u32; L],
}

/// The first step of a block's run and its clock.
#[derive(Clone, Copy)]
pub(crate) struct From {
    pub step: u64,
    pub origin: Origin,
}

/// Integrate one block; `rec` is `(L, R, DIM)`, `td`/`lo` are `(L, LEGS, K)`.
#[inline(always)]
pub(crate) fn run_block<V: Vector, N: Vector, const L: usize>(
    input: &BlockIn<'_, L>,
    cfg: &RunConfig,
    from: From,
    mut rec: ArrayViewMut3<f64>,
    mut td: ArrayViewMut3<f64>,
    mut lo: ArrayViewMut3<f64>,
) -> [Summary; L] {
    const { assert!(L <= 64, "the rare path keeps a block's due lanes in a u64") };
    let dt = cfg.dt;
    let p = LaneParams::<L>::gather(&input.params, dt);
    let noisy = p.noise.iter().any(|&v| v != 0.0);
    let mut omega = Omega::new(input.schedules);

    // State in SoA form; phases wrapped to [0, 2π) with whole cycles apart.
    let mut y: State<L> = [[0.0; L]; DIM];
    let mut cycles = [[0.0; L]; LEGS];
    let mut h_max = [[0.0; L]; LEGS];
    let w0 = cfg.stats.map(|s| s.start).unwrap_or(u64::MAX);
    // Statistics gathered before this run's first step go on (the engine
    // checked that they belong to this window); otherwise they begin at w0.
    let carried = w0 < from.step;
    let cap = td.shape()[2] as u64;
    let mut n_td = [[0u64; L]; LEGS];
    let mut n_lo = [[0u64; L]; LEGS];
    let mut in_stance = [[false; L]; LEGS];
    let mut stance_since = [[0.0; L]; LEGS];
    let mut stance_time = [[0.0; L]; LEGS];
    let mut modes = ModeStats::<L>::new();
    let mut failed = [false; L];
    let mut fail_time = [f64::NAN; L];
    for (l, c) in input.start.iter().enumerate() {
        for j in 0..DIM {
            y[j][l] = c.y[j];
        }
        for i in 0..LEGS {
            cycles[i][l] = c.cycles[i];
            h_max[i][l] = c.h_max[i];
        }
        failed[l] = c.failed;
        fail_time[l] = c.fail_time;
        if carried {
            for i in 0..LEGS {
                n_td[i][l] = c.n_touchdown[i];
                n_lo[i][l] = c.n_liftoff[i];
                in_stance[i][l] = c.in_stance[i];
                stance_since[i][l] = c.stance_since[i];
                stance_time[i][l] = c.stance_time[i];
            }
            for x in 0..MODES {
                modes.min[x][l] = c.mode_min[x];
                modes.max[x][l] = c.mode_max[x];
                modes.sq[x][l] = c.mode_sq[x];
            }
        }
    }
    if carried {
        modes.samples = input.start[0].samples;
    }
    let (rec_start, rec_every) = cfg
        .record
        .map(|r| (r.start, r.every))
        .unwrap_or((u64::MAX, 1));
    let n_rec = rec.shape()[1] as u64;

    let record = |rec: &mut ArrayViewMut3<f64>, n: u64, y: &State<L>, cycles: &[Lanes<L>; LEGS]| {
        if n >= rec_start && (n - rec_start).is_multiple_of(rec_every) {
            let j = ((n - rec_start) / rec_every) as usize;
            if (j as u64) < n_rec {
                for l in 0..L {
                    for c in 0..DIM {
                        let extra = if c < LEGS { cycles[c][l] * TAU } else { 0.0 };
                        rec[[l, j, c]] = y[c][l] + extra;
                    }
                }
            }
        }
    };

    let ids: [u64; L] = input.ids.map(u64::from);
    // A single trajectory takes its noise from `ahead`, `N::W` steps at a time.
    let mut ahead = NoiseAhead::<N>::new();
    let mut given = [[0.0; L]; LEGS];
    let mut block_noise = BlockNoise::<L>::new();
    let mut old = [[0.0; L]; LEGS];
    let mut thr = Bounds {
        low: [[0.0; L]; LEGS],
        high: [[0.0; L]; LEGS],
    };
    for i in 0..LEGS {
        for l in 0..L {
            thr.set(i, l, y[i][l]);
        }
    }
    let time = |n: u64| from.origin.at(n, dt);
    for n in from.step..cfg.n_steps {
        let t = time(n);
        record(&mut rec, n, &y, &cycles);
        let sample = n >= w0;
        if n == w0 {
            for i in 0..LEGS {
                for l in 0..L {
                    // Where the leg is, not where it last went forward to.
                    in_stance[i][l] = y[i][l] >= PI;
                    stance_since[i][l] = t;
                }
            }
        }
        if sample {
            modes.samples += 1;
        }
        let nz = if !noisy {
            Noise::Off
        } else if L == 1 {
            let z = ahead.at(cfg.seed, ids[0], n);
            for i in 0..LEGS {
                given[i][0] = z[i];
            }
            Noise::Given(&given)
        } else {
            Noise::Given(block_noise.at::<V>(cfg.seed, &ids, n))
        };
        // Subnormals only appear after hundreds of steps of decay, so a flush
        // every few steps keeps them out.
        let flush = n.is_multiple_of(FLUSH_EVERY);
        if (n - from.step).is_multiple_of(INTERRUPT_EVERY) && n > from.step {
            crate::run::count_steps(INTERRUPT_EVERY * L as u64);
            if crate::run::interrupted() {
                break; // the engine discards this block's results
            }
        }
        let (y_ref, o_ref, m_ref) = (&mut y, &mut old, &mut modes);
        let flags = match cfg.method {
            Method::Euler => {
                let w = [omega.at(t), [0.0; L], [0.0; L]];
                step::<V, L, EULER>(&p, &w, dt, nz, y_ref, &thr, o_ref, m_ref, sample, flush)
            }
            Method::Heun => {
                let w0 = omega.at(t);
                let w = [w0, [0.0; L], omega.at(t + dt)];
                step::<V, L, HEUN>(&p, &w, dt, nz, y_ref, &thr, o_ref, m_ref, sample, flush)
            }
            Method::Rk4 => {
                let w0 = omega.at(t);
                let w1 = omega.at(t + 0.5 * dt);
                let w = [w0, w1, omega.at(t + dt)];
                step::<V, L, RK4>(&p, &w, dt, nz, y_ref, &thr, o_ref, m_ref, sample, flush)
            }
        };
        if flags.bad {
            for l in 0..L {
                if !failed[l] && !(0..DIM).all(|j| y[j][l].is_finite()) {
                    failed[l] = true;
                    fail_time[l] = t + dt;
                }
            }
        }
        for i in 0..LEGS {
            // Only the due lanes, lowest first (the same order as a scan).
            let mut due = flags.due[i];
            while due != 0 {
                let l = due.trailing_zeros() as usize;
                due &= due - 1;
                if failed[l] {
                    continue;
                }
                let raw = y[i][l];
                if !raw.is_finite() {
                    failed[l] = true;
                    fail_time[l] = t + dt;
                    continue;
                }
                let (prev, frame) = (old[i][l], cycles[i][l]);
                let h_new = 2.0 * frame + (raw / PI).floor();
                if h_new - h_max[i][l] > MAX_HALF_CYCLES_PER_STEP {
                    // A phase that jumps hundreds of cycles in one step is not a
                    // solution of anything; stop counting it like a non-finite one.
                    failed[l] = true;
                    fail_time[l] = t + dt;
                    continue;
                }
                while h_new > h_max[i][l] {
                    h_max[i][l] += 1.0;
                    if n < w0 {
                        continue;
                    }
                    let level = (h_max[i][l] - 2.0 * frame) * PI;
                    let frac = ((level - prev) / (raw - prev)).clamp(0.0, 1.0);
                    let te = t + frac * dt;
                    if odd(h_max[i][l]) {
                        push(&mut td, l, i, cap, &mut n_td[i][l], te);
                        in_stance[i][l] = true;
                        stance_since[i][l] = te;
                    } else {
                        push(&mut lo, l, i, cap, &mut n_lo[i][l], te);
                        if in_stance[i][l] {
                            stance_time[i][l] += te - stance_since[i][l];
                        }
                        in_stance[i][l] = false;
                    }
                }
                // A step moves a phase by far less than 2π, so the wrap is by at
                // most one cycle; a phase beyond [−2π, 4π) is still exact
                // (y + 2π·cycles) and is brought back one cycle per step.
                let m = if raw >= TAU {
                    1.0
                } else if raw < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                y[i][l] = raw - m * TAU;
                cycles[i][l] = frame + m;
                thr.set(i, l, y[i][l]);
                // Stance is where the leg is (sin θ ≤ 0): a leg that slid back
                // across a bound, or came forward again below its highest
                // half-cycle, changes stance here without an event.
                let now = y[i][l] >= PI;
                if n >= w0 && now != in_stance[i][l] {
                    let level = if raw > prev {
                        (raw / PI).floor() * PI
                    } else {
                        (raw / PI).ceil() * PI
                    };
                    let te = t + ((level - prev) / (raw - prev)).clamp(0.0, 1.0) * dt;
                    if now {
                        stance_since[i][l] = te;
                    } else {
                        stance_time[i][l] += te - stance_since[i][l];
                    }
                    in_stance[i][l] = now;
                }
            }
        }
    }
    record(&mut rec, cfg.n_steps, &y, &cycles);
    // What a continued run starts from: the loop's state, before the end of
    // the run adds its last sample and closes the open stances.
    let carry: [Carry; L] = std::array::from_fn(|l| Carry {
        y: std::array::from_fn(|c| y[c][l]),
        cycles: std::array::from_fn(|i| cycles[i][l]),
        h_max: std::array::from_fn(|i| h_max[i][l]),
        failed: failed[l],
        fail_time: fail_time[l],
        window_start: (w0 < cfg.n_steps).then_some(w0),
        in_stance: std::array::from_fn(|i| in_stance[i][l]),
        stance_since: std::array::from_fn(|i| stance_since[i][l]),
        stance_time: std::array::from_fn(|i| stance_time[i][l]),
        n_touchdown: std::array::from_fn(|i| n_td[i][l]),
        n_liftoff: std::array::from_fn(|i| n_lo[i][l]),
        mode_min: std::array::from_fn(|x| modes.min[x][l]),
        mode_max: std::array::from_fn(|x| modes.max[x][l]),
        mode_sq: std::array::from_fn(|x| modes.sq[x][l]),
        samples: modes.samples,
    });
    let t_end = time(cfg.n_steps);
    if cfg.n_steps >= w0 {
        for l in 0..L {
            modes.add::<f64>(l, &std::array::from_fn::<_, MODES, _>(|x| y[LEGS + x][l]));
        }
        modes.samples += 1;
        for i in 0..LEGS {
            for l in 0..L {
                if in_stance[i][l] {
                    stance_time[i][l] += t_end - stance_since[i][l];
                }
            }
        }
    }
    std::array::from_fn(|l| {
        for i in 0..LEGS {
            rotate(&mut td, l, i, n_td[i][l]);
            rotate(&mut lo, l, i, n_lo[i][l]);
        }
        let mut s = Summary {
            status: if failed[l] {
                status::NON_FINITE
            } else {
                status::OK
            },
            fail_time: fail_time[l],
            state: carry[l].state(),
            n_touchdown: std::array::from_fn(|i| n_td[i][l]),
            n_liftoff: std::array::from_fn(|i| n_lo[i][l]),
            stance_time: std::array::from_fn(|i| stance_time[i][l]),
            mode_min: [f64::NAN; MODES],
            mode_max: [f64::NAN; MODES],
            mode_rms: [f64::NAN; MODES],
            carry: carry[l],
        };
        if modes.samples > 0 {
            for x in 0..MODES {
                s.mode_min[x] = modes.min[x][l];
                s.mode_max[x] = modes.max[x][l];
                s.mode_rms[x] = (modes.sq[x][l] / modes.samples as f64).sqrt();
            }
        }
        s
    })
}

#[inline]
fn push(buf: &mut ArrayViewMut3<f64>, l: usize, i: usize, cap: u64, count: &mut u64, t: f64) {
    if cap > 0 {
        buf[[l, i, (*count % cap) as usize]] = t;
    }
    *count += 1;
}

/// Rotate a ring buffer so that the oldest kept event comes first.
fn rotate(buf: &mut ArrayViewMut3<f64>, l: usize, i: usize, count: u64) {
    let cap = buf.shape()[2] as u64;
    if cap > 0 && count > cap {
        // Once per leg and kind at the end of a run: a copy costs nothing,
        // and works for any layout of the view.
        let mut row = buf.slice_mut(ndarray::s![l, i, ..]);
        let v: Vec<f64> = row.iter().copied().collect();
        let start = (count % cap) as usize;
        for (j, x) in row.iter_mut().enumerate() {
            *x = v[(start + j) % v.len()];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::normals4;
    use crate::run::wrap_phase;

    /// Steps in an order the engine never asks for (backwards, skipping,
    /// repeating) and beyond 2³² (the counter's high word): the buffers
    /// must still give every step's own normals.
    const STEPS: [u64; 12] = [
        0,
        1,
        9,
        3,
        3,
        20,
        27,
        28,
        (1 << 32) + 5,
        (1 << 32) + 6,
        (1 << 32) - 1,
        u64::MAX - 3,
    ];

    #[test]
    fn noise_ahead_gives_each_steps_normals() {
        let (seed, id) = (0x1234_5678_9abc_def0, 7);
        let mut ahead = NoiseAhead::<f64>::new();
        for step in STEPS {
            assert_eq!(
                ahead.at(seed, id, step),
                normals4(seed, id as u32, step),
                "{step}"
            );
        }
        let mut wide = NoiseAhead::<crate::simd::Pair<f64>>::new();
        for step in STEPS {
            assert_eq!(
                wide.at(seed, id, step),
                normals4(seed, id as u32, step),
                "{step}"
            );
        }
    }

    #[test]
    fn block_noise_gives_each_lanes_normals() {
        let seed = 99;
        let ids: [u64; 4] = [0, 5, 17, u32::MAX as u64];
        let mut block = BlockNoise::<4>::new();
        for step in STEPS {
            let z = *block.at::<crate::simd::Pair<f64>>(seed, &ids, step);
            for (l, &id) in ids.iter().enumerate() {
                let want = normals4(seed, id as u32, step);
                for i in 0..LEGS {
                    assert_eq!(z[i][l], want[i], "step {step} lane {l} leg {i}");
                }
            }
        }
    }

    #[test]
    fn rings_rotate_oldest_first() {
        // Five events into rings of 3 (and of 0: counts only).
        let mut buf = ndarray::Array3::from_elem((1, 2, 3), f64::NAN);
        let mut count = 0;
        for t in [1.0, 2.0, 3.0, 4.0, 5.0] {
            push(&mut buf.view_mut(), 0, 1, 3, &mut count, t);
        }
        assert_eq!(count, 5);
        rotate(&mut buf.view_mut(), 0, 1, count);
        assert_eq!(
            buf.slice(ndarray::s![0, 1, ..]).to_vec(),
            vec![3.0, 4.0, 5.0]
        );
        assert!(buf.slice(ndarray::s![0, 0, ..]).iter().all(|v| v.is_nan()));
        // Exactly full: already in order.
        let mut full = ndarray::Array3::from_elem((1, 1, 3), f64::NAN);
        let mut n = 0;
        for t in [1.0, 2.0, 3.0] {
            push(&mut full.view_mut(), 0, 0, 3, &mut n, t);
        }
        rotate(&mut full.view_mut(), 0, 0, n);
        assert_eq!(full.into_raw_vec_and_offset().0, vec![1.0, 2.0, 3.0]);
        let mut none = ndarray::Array3::<f64>::zeros((1, 1, 0));
        let mut n = 0;
        for t in [1.0, 2.0] {
            push(&mut none.view_mut(), 0, 0, 0, &mut n, t);
        }
        rotate(&mut none.view_mut(), 0, 0, n);
        assert_eq!(n, 2);
    }

    #[test]
    fn initial_phases_wrap_exactly() {
        assert_eq!(wrap_phase(1.0), (1.0, 0.0));
        assert_eq!(wrap_phase(7.0), (7.0 - TAU, 1.0));
        assert_eq!(wrap_phase(-1.0), (TAU - 1.0, -1.0));
        assert_eq!(wrap_phase(TAU), (0.0, 1.0));
        assert_eq!(wrap_phase(-1e-300), (0.0, 0.0));
        let (r, m) = wrap_phase(1e15);
        assert_eq!(r, 1e15 % TAU);
        assert!(((m * TAU + r) / 1e15 - 1.0).abs() < 1e-15, "{m}");
        for phase in [1e17, -1e17, 1e19, 1e300, -3.7e250] {
            let (r, m) = wrap_phase(phase);
            assert!((0.0..TAU).contains(&r), "{phase}: {r}");
            assert_eq!(m, 0.0);
        }
    }

    #[test]
    fn bounds_and_half_cycles() {
        // The half-cycle a wrapped phase is in: swing [0, π), stance [π, 2π).
        assert_eq!(bounds(0.0), (0.0, PI));
        assert_eq!(bounds(3.0), (0.0, PI));
        assert_eq!(bounds(PI), (PI, TAU));
        assert_eq!(bounds(6.0), (PI, TAU));
        assert!(odd(1.0) && odd(-1.0) && odd(7.0) && !odd(0.0) && !odd(-2.0) && !odd(8.0));
    }
}

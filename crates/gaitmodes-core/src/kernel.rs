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

use crate::engine::{status, RunConfig, Summary, FLUSH_BELOW};
use crate::integrate::Method;
use crate::model::{Params, DIM, LEGS, MODES};
use crate::noise::normals_lanes;
use crate::schedule::{Cursor, Schedule};

type Lanes<const L: usize> = [f64; L];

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

/// The drift of the model for all lanes.
#[inline(always)]
fn drift<const L: usize>(p: &LaneParams<L>, omega: &Lanes<L>, y: &State<L>, dy: &mut State<L>) {
    let mut sin = [[0.0; L]; LEGS];
    let mut cos = [[0.0; L]; LEGS];
    for i in 0..LEGS {
        for l in 0..L {
            let (s, c) = crate::vmath::sin_cos(y[i][l]);
            sin[i][l] = s;
            cos[i][l] = c;
        }
    }
    for i in 0..LEGS {
        let n = &p.n[i];
        for l in 0..L {
            let normal = -p.g[l] + n[0][l] * y[4][l] + n[1][l] * y[5][l] + n[2][l] * y[6][l];
            dy[i][l] = omega[l] + normal * cos[i][l];
        }
    }
    for x in 0..MODES {
        for l in 0..L {
            let force = p.n[0][x][l] * sin[0][l]
                + p.n[1][x][l] * sin[1][l]
                + p.n[2][x][l] * sin[2][l]
                + p.n[3][x][l] * sin[3][l];
            let v = y[LEGS + MODES + x][l];
            dy[LEGS + x][l] = v;
            dy[LEGS + MODES + x][l] = -p.gamma[x][l] * v - p.k[x][l] * y[LEGS + x][l] + force;
        }
    }
}

#[inline(always)]
fn axpy<const L: usize>(y: &State<L>, h: f64, k: &State<L>) -> State<L> {
    let mut out = [[0.0; L]; DIM];
    for j in 0..DIM {
        for l in 0..L {
            out[j][l] = y[j][l] + h * k[j][l];
        }
    }
    out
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

    #[inline(always)]
    fn sample(&mut self, y: &State<L>) {
        for x in 0..MODES {
            for l in 0..L {
                let m = y[LEGS + x][l];
                self.min[x][l] = self.min[x][l].min(m);
                self.max[x][l] = self.max[x][l].max(m);
                self.sq[x][l] += m * m;
            }
        }
        self.samples += 1;
    }
}

/// Inputs of one block.
pub(crate) struct BlockIn<'a, const L: usize> {
    pub params: [&'a Params; L],
    pub schedules: [&'a Schedule; L],
    pub init: [[f64; DIM]; L],
    pub ids: [u32; L],
}

/// Integrate one block; `rec` is `(L, R, DIM)`, `td`/`lo` are `(L, LEGS, K)`.
#[inline(always)]
pub(crate) fn run_block<const L: usize>(
    input: &BlockIn<'_, L>,
    cfg: &RunConfig,
    mut rec: ArrayViewMut3<f64>,
    mut td: ArrayViewMut3<f64>,
    mut lo: ArrayViewMut3<f64>,
) -> [Summary; L] {
    let dt = cfg.dt;
    let p = LaneParams::<L>::gather(&input.params, dt);
    let noisy = p.noise.iter().any(|&v| v != 0.0);
    let mut omega = Omega::new(input.schedules);

    // State in SoA form; phases wrapped to [0, 2π) with whole cycles apart.
    let mut y: State<L> = [[0.0; L]; DIM];
    let mut cycles = [[0.0; L]; LEGS];
    let mut h_max = [[0.0; L]; LEGS];
    for l in 0..L {
        for j in 0..DIM {
            y[j][l] = input.init[l][j];
        }
        for i in 0..LEGS {
            let m = (y[i][l] / TAU).floor();
            y[i][l] -= m * TAU;
            cycles[i][l] = m;
            h_max[i][l] = 2.0 * m + (y[i][l] / PI).floor();
        }
    }

    let w0 = cfg.stats.map(|s| s.start).unwrap_or(u64::MAX);
    let cap = td.shape()[2] as u64;
    let mut n_td = [[0u64; L]; LEGS];
    let mut n_lo = [[0u64; L]; LEGS];
    let mut in_stance = [[false; L]; LEGS];
    let mut stance_since = [[0.0; L]; LEGS];
    let mut stance_time = [[0.0; L]; LEGS];
    let mut modes = ModeStats::<L>::new();
    let mut failed = [false; L];
    let mut fail_time = [f64::NAN; L];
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

    let mut k1: State<L> = [[0.0; L]; DIM];
    let mut dw = [[0.0; L]; LEGS];
    for n in 0..cfg.n_steps {
        let t = n as f64 * dt;
        record(&mut rec, n, &y, &cycles);
        if n >= w0 {
            if n == w0 {
                for i in 0..LEGS {
                    for l in 0..L {
                        in_stance[i][l] = h_max[i][l].rem_euclid(2.0) != 0.0;
                        stance_since[i][l] = t;
                    }
                }
            }
            modes.sample(&y);
        }
        if noisy {
            let z = normals_lanes::<L>(cfg.seed, &input.ids, n);
            for i in 0..LEGS {
                for l in 0..L {
                    dw[i][l] = p.noise[l] * z[i][l];
                }
            }
        }
        // Phases before the step, for locating crossings inside it.
        let old: [Lanes<L>; LEGS] = [y[0], y[1], y[2], y[3]];
        match cfg.method {
            Method::Euler => {
                drift(&p, &omega.at(t), &y, &mut k1);
                for j in 0..DIM {
                    for l in 0..L {
                        y[j][l] += dt * k1[j][l];
                    }
                }
            }
            Method::Heun => {
                let mut k2: State<L> = [[0.0; L]; DIM];
                drift(&p, &omega.at(t), &y, &mut k1);
                let mut pred = axpy(&y, dt, &k1);
                for i in 0..LEGS {
                    for l in 0..L {
                        pred[i][l] += dw[i][l];
                    }
                }
                drift(&p, &omega.at(t + dt), &pred, &mut k2);
                for j in 0..DIM {
                    for l in 0..L {
                        y[j][l] += 0.5 * dt * (k1[j][l] + k2[j][l]);
                    }
                }
            }
            Method::Rk4 => {
                let mut k2: State<L> = [[0.0; L]; DIM];
                let mut k3: State<L> = [[0.0; L]; DIM];
                let mut k4: State<L> = [[0.0; L]; DIM];
                drift(&p, &omega.at(t), &y, &mut k1);
                let w_half = omega.at(t + 0.5 * dt);
                drift(&p, &w_half, &axpy(&y, 0.5 * dt, &k1), &mut k2);
                drift(&p, &w_half, &axpy(&y, 0.5 * dt, &k2), &mut k3);
                drift(&p, &omega.at(t + dt), &axpy(&y, dt, &k3), &mut k4);
                for j in 0..DIM {
                    for l in 0..L {
                        y[j][l] +=
                            dt / 6.0 * (k1[j][l] + 2.0 * k2[j][l] + 2.0 * k3[j][l] + k4[j][l]);
                    }
                }
            }
        }
        if noisy {
            for i in 0..LEGS {
                for l in 0..L {
                    y[i][l] += dw[i][l];
                }
            }
        }
        // Decaying modes would otherwise sink into slow subnormal arithmetic.
        for j in LEGS..DIM {
            for l in 0..L {
                y[j][l] = if y[j][l].abs() < FLUSH_BELOW {
                    0.0
                } else {
                    y[j][l]
                };
            }
        }
        let mut bad = false;
        for l in 0..L {
            let mut acc = 0.0;
            for j in 0..DIM {
                acc += y[j][l];
            }
            bad |= !acc.is_finite();
        }
        if bad {
            for l in 0..L {
                if !failed[l] && !(0..DIM).all(|j| y[j][l].is_finite()) {
                    failed[l] = true;
                    fail_time[l] = t + dt;
                }
            }
        }
        for i in 0..LEGS {
            let mut crossed = false;
            for l in 0..L {
                let next = (h_max[i][l] + 1.0 - 2.0 * cycles[i][l]) * PI;
                crossed |= y[i][l] >= next;
            }
            if crossed {
                for l in 0..L {
                    if failed[l] {
                        continue;
                    }
                    let h_new = 2.0 * cycles[i][l] + (y[i][l] / PI).floor();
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
                        let level = (h_max[i][l] - 2.0 * cycles[i][l]) * PI;
                        let frac = ((level - old[i][l]) / (y[i][l] - old[i][l])).clamp(0.0, 1.0);
                        let te = t + frac * dt;
                        if h_max[i][l].rem_euclid(2.0) != 0.0 {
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
                }
            }
            // A step moves a phase by far less than 2π, so the wrap is by at most one
            // cycle: compares instead of floor(y / 2π), with the same result on
            // [-2π, 4π); a phase beyond that is still exact (y + 2π·cycles) and is
            // brought back one cycle per step.
            for l in 0..L {
                let up = if y[i][l] >= TAU { 1.0 } else { 0.0 };
                let down = if y[i][l] < 0.0 { 1.0 } else { 0.0 };
                let m = up - down;
                y[i][l] -= m * TAU;
                cycles[i][l] += m;
            }
        }
    }
    record(&mut rec, cfg.n_steps, &y, &cycles);
    let t_end = cfg.n_steps as f64 * dt;
    if cfg.n_steps >= w0 {
        modes.sample(&y);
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
            state: std::array::from_fn(|c| {
                y[c][l] + if c < LEGS { cycles[c][l] * TAU } else { 0.0 }
            }),
            n_touchdown: std::array::from_fn(|i| n_td[i][l]),
            n_liftoff: std::array::from_fn(|i| n_lo[i][l]),
            stance_time: std::array::from_fn(|i| stance_time[i][l]),
            mode_min: [f64::NAN; MODES],
            mode_max: [f64::NAN; MODES],
            mode_rms: [f64::NAN; MODES],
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
        let start = (count % cap) as usize;
        let mut row = buf.slice_mut(ndarray::s![l, i, ..]);
        let v: Vec<f64> = row.iter().copied().collect();
        for j in 0..cap as usize {
            row[j] = v[(start + j) % cap as usize];
        }
    }
}

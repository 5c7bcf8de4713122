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

mod draws;
mod events;
mod step;
use draws::*;
use events::*;
use step::*;

type Lanes<const L: usize> = [f64; L];

/// Steps between two flushes of subnormal-bound body-mode values.
const FLUSH_EVERY: u64 = 16;
/// Steps between two looks at the interrupt flag (a relaxed atomic load).
const INTERRUPT_EVERY: u64 = 4096;

/// More half-cycles than this in one step count as a failed (diverged) trajectory.
const MAX_HALF_CYCLES_PER_STEP: f64 = 1000.0;
type State<const L: usize> = [Lanes<L>; DIM];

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
    /// The body modes are held at their start values over each step (the
    /// controller's measured body: the phases see them, and their own
    /// equations are not integrated).
    pub held_body: bool,
}

/// Each lane's bookkeeping beside its state: whole cycles, the highest
/// half-cycle reached, the window's events, stance and mode statistics, and
/// failure.
struct Book<const L: usize> {
    cycles: [Lanes<L>; LEGS],
    h_max: [Lanes<L>; LEGS],
    n_td: [[u64; L]; LEGS],
    n_lo: [[u64; L]; LEGS],
    in_stance: [[bool; L]; LEGS],
    stance_since: [Lanes<L>; LEGS],
    stance_time: [Lanes<L>; LEGS],
    modes: ModeStats<L>,
    failed: [bool; L],
    fail_time: Lanes<L>,
}

impl<const L: usize> Book<L> {
    /// The lanes' start: their state into `y`, their bookkeeping from the
    /// carried state (the window's statistics too when they go on).
    fn start(input: &BlockIn<'_, L>, carried: bool, y: &mut State<L>) -> Self {
        let mut b = Self {
            cycles: [[0.0; L]; LEGS],
            h_max: [[0.0; L]; LEGS],
            n_td: [[0u64; L]; LEGS],
            n_lo: [[0u64; L]; LEGS],
            in_stance: [[false; L]; LEGS],
            stance_since: [[0.0; L]; LEGS],
            stance_time: [[0.0; L]; LEGS],
            modes: ModeStats::<L>::new(),
            failed: [false; L],
            fail_time: [f64::NAN; L],
        };
        for (l, c) in input.start.iter().enumerate() {
            for j in 0..DIM {
                y[j][l] = c.y[j];
            }
            for i in 0..LEGS {
                b.cycles[i][l] = c.cycles[i];
                b.h_max[i][l] = c.h_max[i];
            }
            b.failed[l] = c.failed;
            b.fail_time[l] = c.fail_time;
            if carried {
                for i in 0..LEGS {
                    b.n_td[i][l] = c.n_touchdown[i];
                    b.n_lo[i][l] = c.n_liftoff[i];
                    b.in_stance[i][l] = c.in_stance[i];
                    b.stance_since[i][l] = c.stance_since[i];
                    b.stance_time[i][l] = c.stance_time[i];
                }
                for x in 0..MODES {
                    b.modes.min[x][l] = c.mode_min[x];
                    b.modes.max[x][l] = c.mode_max[x];
                    b.modes.sq[x][l] = c.mode_sq[x];
                }
            }
        }
        if carried {
            b.modes.samples = input.start[0].samples;
        }
        b
    }

    /// The analysis window opens at `t`: each leg's stance is where it is,
    /// not where it last went forward to.
    fn open_window(&mut self, y: &State<L>, t: f64) {
        for i in 0..LEGS {
            for l in 0..L {
                self.in_stance[i][l] = y[i][l] >= PI;
                self.stance_since[i][l] = t;
            }
        }
    }

    /// Marks the lanes whose state is no longer finite as failed at `t_fail`.
    fn check_finite(&mut self, y: &State<L>, t_fail: f64) {
        for l in 0..L {
            if !self.failed[l] && !(0..DIM).all(|j| y[j][l].is_finite()) {
                self.failed[l] = true;
                self.fail_time[l] = t_fail;
            }
        }
    }

    /// The rare path of step `n` (from `t` to `t + dt`) for the due lanes of
    /// each leg, lowest first (the order of a scan): the half-cycles crossed
    /// (touchdowns and lift-offs in the window), the wrap of the phase by a
    /// cycle, and stance changes without an event.
    #[allow(clippy::too_many_arguments)]
    fn crossings(
        &mut self,
        due: [u64; LEGS],
        y: &mut State<L>,
        old: &[Lanes<L>; LEGS],
        thr: &mut Bounds<L>,
        (n, w0, t, dt): (u64, u64, f64, f64),
        td: &mut ArrayViewMut3<f64>,
        lo: &mut ArrayViewMut3<f64>,
        cap: u64,
    ) {
        for i in 0..LEGS {
            let mut due = due[i];
            while due != 0 {
                let l = due.trailing_zeros() as usize;
                due &= due - 1;
                if self.failed[l] {
                    continue;
                }
                let raw = y[i][l];
                if !raw.is_finite() {
                    self.failed[l] = true;
                    self.fail_time[l] = t + dt;
                    continue;
                }
                let (prev, frame) = (old[i][l], self.cycles[i][l]);
                let h_new = 2.0 * frame + (raw / PI).floor();
                if h_new - self.h_max[i][l] > MAX_HALF_CYCLES_PER_STEP {
                    // A phase that jumps hundreds of cycles in one step is not a
                    // solution of anything; stop counting it like a non-finite one.
                    self.failed[l] = true;
                    self.fail_time[l] = t + dt;
                    continue;
                }
                while h_new > self.h_max[i][l] {
                    self.h_max[i][l] += 1.0;
                    if n < w0 {
                        continue;
                    }
                    let level = (self.h_max[i][l] - 2.0 * frame) * PI;
                    let frac = ((level - prev) / (raw - prev)).clamp(0.0, 1.0);
                    let te = t + frac * dt;
                    if odd(self.h_max[i][l]) {
                        push(td, l, i, cap, &mut self.n_td[i][l], te);
                        self.in_stance[i][l] = true;
                        self.stance_since[i][l] = te;
                    } else {
                        push(lo, l, i, cap, &mut self.n_lo[i][l], te);
                        if self.in_stance[i][l] {
                            self.stance_time[i][l] += te - self.stance_since[i][l];
                        }
                        self.in_stance[i][l] = false;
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
                self.cycles[i][l] = frame + m;
                thr.set(i, l, y[i][l]);
                // Stance is where the leg is (sin θ ≤ 0): a leg that slid back
                // across a bound, or came forward again below its highest
                // half-cycle, changes stance here without an event.
                let now = y[i][l] >= PI;
                if n >= w0 && now != self.in_stance[i][l] {
                    let level = if raw > prev {
                        (raw / PI).floor() * PI
                    } else {
                        (raw / PI).ceil() * PI
                    };
                    let te = t + ((level - prev) / (raw - prev)).clamp(0.0, 1.0) * dt;
                    if now {
                        self.stance_since[i][l] = te;
                    } else {
                        self.stance_time[i][l] += te - self.stance_since[i][l];
                    }
                    self.in_stance[i][l] = now;
                }
            }
        }
    }

    /// What a continued run starts from: the loop's state, before the end of
    /// the run adds its last sample and closes the open stances.
    fn carry(&self, y: &State<L>, window_start: Option<u64>) -> [Carry; L] {
        std::array::from_fn(|l| Carry {
            y: std::array::from_fn(|c| y[c][l]),
            cycles: std::array::from_fn(|i| self.cycles[i][l]),
            h_max: std::array::from_fn(|i| self.h_max[i][l]),
            failed: self.failed[l],
            fail_time: self.fail_time[l],
            window_start,
            in_stance: std::array::from_fn(|i| self.in_stance[i][l]),
            stance_since: std::array::from_fn(|i| self.stance_since[i][l]),
            stance_time: std::array::from_fn(|i| self.stance_time[i][l]),
            n_touchdown: std::array::from_fn(|i| self.n_td[i][l]),
            n_liftoff: std::array::from_fn(|i| self.n_lo[i][l]),
            mode_min: std::array::from_fn(|x| self.modes.min[x][l]),
            mode_max: std::array::from_fn(|x| self.modes.max[x][l]),
            mode_sq: std::array::from_fn(|x| self.modes.sq[x][l]),
            samples: self.modes.samples,
        })
    }

    /// The window's end at `t_end`: the last sample of the modes, and the
    /// stances still open closed there.
    fn close_window(&mut self, y: &State<L>, t_end: f64) {
        for l in 0..L {
            self.modes
                .add::<f64>(l, &std::array::from_fn::<_, MODES, _>(|x| y[LEGS + x][l]));
        }
        self.modes.samples += 1;
        for i in 0..LEGS {
            for l in 0..L {
                if self.in_stance[i][l] {
                    self.stance_time[i][l] += t_end - self.stance_since[i][l];
                }
            }
        }
    }

    /// Each lane's summary, its event rings put oldest first.
    fn summaries(
        &self,
        carry: [Carry; L],
        td: &mut ArrayViewMut3<f64>,
        lo: &mut ArrayViewMut3<f64>,
    ) -> [Summary; L] {
        std::array::from_fn(|l| {
            for i in 0..LEGS {
                rotate(td, l, i, self.n_td[i][l]);
                rotate(lo, l, i, self.n_lo[i][l]);
            }
            let mut s = Summary {
                status: if self.failed[l] {
                    status::NON_FINITE
                } else {
                    status::OK
                },
                fail_time: self.fail_time[l],
                state: carry[l].state(),
                n_touchdown: std::array::from_fn(|i| self.n_td[i][l]),
                n_liftoff: std::array::from_fn(|i| self.n_lo[i][l]),
                stance_time: std::array::from_fn(|i| self.stance_time[i][l]),
                mode_min: [f64::NAN; MODES],
                mode_max: [f64::NAN; MODES],
                mode_rms: [f64::NAN; MODES],
                carry: carry[l],
            };
            if self.modes.samples > 0 {
                for x in 0..MODES {
                    s.mode_min[x] = self.modes.min[x][l];
                    s.mode_max[x] = self.modes.max[x][l];
                    s.mode_rms[x] = (self.modes.sq[x][l] / self.modes.samples as f64).sqrt();
                }
            }
            s
        })
    }
}

/// Integrate one block; `rec` is `(L, R, DIM)`, `td`/`lo` are `(L, LEGS, K)`.
///
/// Each step: record, open the window, draw the noise, look at the
/// interrupt flag, one vectorised step of the method ([`step`]), then the
/// rare path of the lanes it flagged ([`Book::crossings`]). Then the run's
/// end: the carried state, the window closed, the summaries.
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
    let w0 = cfg.stats.map(|s| s.start).unwrap_or(u64::MAX);
    // Statistics gathered before this run's first step go on (the engine
    // checked that they belong to this window); otherwise they begin at w0.
    let carried = w0 < from.step;
    let cap = td.shape()[2] as u64;
    let mut book = Book::start(input, carried, &mut y);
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
        record(&mut rec, n, &y, &book.cycles);
        let sample = n >= w0;
        if n == w0 {
            book.open_window(&y, t);
        }
        if sample {
            book.modes.samples += 1;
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
        let (y_ref, o_ref, m_ref) = (&mut y, &mut old, &mut book.modes);
        let w = match cfg.method {
            Method::Euler => [omega.at(t), [0.0; L], [0.0; L]],
            Method::Heun => {
                let w0 = omega.at(t);
                [w0, [0.0; L], omega.at(t + dt)]
            }
            Method::Rk4 => {
                let w0 = omega.at(t);
                let w1 = omega.at(t + 0.5 * dt);
                [w0, w1, omega.at(t + dt)]
            }
        };
        macro_rules! step_with {
            ($m:expr) => {
                step::<V, L, { $m }>(&p, &w, dt, nz, y_ref, &thr, o_ref, m_ref, sample, flush)
            };
        }
        // Held body modes only for a single trajectory (the controller's).
        let flags = match (cfg.method, L == 1 && from.held_body) {
            (Method::Euler, false) => step_with!(EULER),
            (Method::Heun, false) => step_with!(HEUN),
            (Method::Rk4, false) => step_with!(RK4),
            (Method::Euler, true) => step_with!(EULER | HELD),
            (Method::Heun, true) => step_with!(HEUN | HELD),
            (Method::Rk4, true) => step_with!(RK4 | HELD),
        };
        if flags.bad {
            book.check_finite(&y, t + dt);
        }
        book.crossings(
            flags.due,
            &mut y,
            &old,
            &mut thr,
            (n, w0, t, dt),
            &mut td,
            &mut lo,
            cap,
        );
    }
    record(&mut rec, cfg.n_steps, &y, &book.cycles);
    let carry = book.carry(&y, (w0 < cfg.n_steps).then_some(w0));
    if cfg.n_steps >= w0 {
        book.close_window(&y, time(cfg.n_steps));
    }
    book.summaries(carry, &mut td, &mut lo)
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

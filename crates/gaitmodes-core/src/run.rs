//! What a run is asked to do and what it reports per trajectory, and the
//! process-wide interrupt flag and step counter: shared by the engine and
//! the kernel, so that neither imports the other for them.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ndarray::{Array1, ArrayView2, ArrayView3};

use crate::integrate::Method;
use crate::model::{ModelError, DIM, LEGS, MODES};

/// Which states to keep: every `every`-th step from step `start` on, ending
/// with the last step if it falls on that grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Record {
    /// First recorded step.
    pub start: u64,
    /// Decimation: keep one state in `every` steps.
    pub every: u64,
}

/// Online statistics over the analysis window `[start · dt, n_steps · dt]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stats {
    /// First step of the analysis window.
    pub start: u64,
    /// Events kept per leg and kind (the most recent ones; counts are exact).
    pub capacity: usize,
}

/// What to integrate and what to keep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// Integration method.
    pub method: Method,
    /// Time step.
    pub dt: f64,
    /// Number of steps; the run ends at `n_steps · dt`.
    pub n_steps: u64,
    /// Seed of the counter-based noise.
    pub seed: u64,
    /// Recorded states, if any.
    pub record: Option<Record>,
    /// Online statistics, if any.
    pub stats: Option<Stats>,
}

impl RunConfig {
    /// Number of recorded states per trajectory.
    pub fn n_records(&self) -> usize {
        match self.record {
            Some(r) if r.start <= self.n_steps => ((self.n_steps - r.start) / r.every + 1) as usize,
            _ => 0,
        }
    }

    /// Times of the recorded states.
    pub fn record_times(&self, origin: Origin) -> Array1<f64> {
        let r = self.record.unwrap_or(Record { start: 0, every: 1 });
        Array1::from_iter(
            (0..self.n_records()).map(|j| origin.at(r.start + j as u64 * r.every, self.dt)),
        )
    }

    pub(crate) fn validate(&self) -> Result<(), ModelError> {
        if self.n_steps == 0 {
            return Err(ModelError::Param {
                name: "n_steps".into(),
                value: 0.0,
                allowed: ">= 1 (t_end must be at least one step)".into(),
            });
        }
        if let Some(r) = self.record {
            if r.every == 0 {
                return Err(ModelError::Param {
                    name: "record every".into(),
                    value: 0.0,
                    allowed: ">= 1".into(),
                });
            }
        }
        if let Some(s) = self.stats {
            if s.start > self.n_steps {
                return Err(ModelError::Param {
                    name: "window start step".into(),
                    value: s.start as f64,
                    allowed: format!("<= n_steps = {}", self.n_steps),
                });
            }
        }
        Ok(())
    }
}

/// Body-mode values below this magnitude are set to zero after each step
/// (far above the subnormal range, far below any meaningful amplitude).
pub const FLUSH_BELOW: f64 = 1e-250;

/// Status codes of a trajectory.
pub mod status {
    /// Integrated to the end.
    pub const OK: i32 = 0;
    /// The state became non-finite; integration stopped.
    pub const NON_FINITE: i32 = 1;
    /// Every code with its name as users read it (the one list: the Python
    /// package and the stored datasets take theirs from here).
    pub const NAMES: [(i32, &str); 2] = [(OK, "ok"), (NON_FINITE, "non-finite")];
}

/// Per-trajectory scalars of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// [`status`] code.
    pub status: i32,
    /// Time of the step at which the state went non-finite (NaN when OK).
    pub fail_time: f64,
    /// Final state, phases unwrapped.
    pub state: [f64; DIM],
    /// Touchdowns in the analysis window, per leg (exact, not capped).
    pub n_touchdown: [u64; LEGS],
    /// Lift-offs in the analysis window, per leg.
    pub n_liftoff: [u64; LEGS],
    /// Time spent in stance within the window, per leg (event-based).
    pub stance_time: [f64; LEGS],
    /// Minimum of μ_X over the window (sampled at every step).
    pub mode_min: [f64; MODES],
    /// Maximum of μ_X over the window.
    pub mode_max: [f64; MODES],
    /// Root mean square of μ_X over the window.
    pub mode_rms: [f64; MODES],
    /// The state to continue from (see [`Carry`]).
    pub carry: Carry,
}

/// Where a run's clock is set: the time of step `n` is
/// `time + (n − step)·dt`. A run from the beginning has `(0, 0.0)`, so its
/// step `n` is at `n·dt` exactly; a run continued with another dt takes the
/// origin at the step where it continues.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Origin {
    /// The step at which the clock reads `time`.
    pub step: u64,
    /// The time of `step`.
    pub time: f64,
}

impl Origin {
    /// The clock of a run from the beginning.
    pub const ZERO: Origin = Origin { step: 0, time: 0.0 };

    /// The time of step `n` (at or after the origin's step).
    #[inline(always)]
    pub fn at(&self, n: u64, dt: f64) -> f64 {
        self.time + (n - self.step) as f64 * dt
    }
}

/// Where a run starts: its first step, its clock, and, for a run continued
/// from an earlier one, each trajectory's carried state.
#[derive(Clone, Copy, Debug)]
pub struct Start<'a> {
    /// The first step of the run (the run integrates steps `step..n_steps`).
    pub step: u64,
    /// The run's clock.
    pub origin: Origin,
    /// The state each trajectory ended an earlier run in; `None` starts each
    /// from its initial state.
    pub carry: Option<Carried<'a>>,
}

impl Start<'_> {
    /// A run from step 0 and each trajectory's initial state.
    pub const BEGIN: Start<'static> = Start {
        step: 0,
        origin: Origin::ZERO,
        carry: None,
    };
}

/// The carried state of a batch: one packed [`Carry`] row per trajectory,
/// and the event rings the earlier run returned (oldest first, NaN-padded),
/// which the run goes on filling when its statistics window began before
/// its first step.
#[derive(Clone, Copy, Debug)]
pub struct Carried<'a> {
    /// `(B, Carry::COLS)`, rows as [`Carry::to_row`] packs them.
    pub rows: ArrayView2<'a, f64>,
    /// Touchdown rings `(B, LEGS, K)`.
    pub touchdown: ArrayView3<'a, f64>,
    /// Lift-off rings `(B, LEGS, K)`.
    pub liftoff: ArrayView3<'a, f64>,
}

/// Everything a trajectory's run depends on beyond its inputs, at the end of
/// a step: continuing from it gives the bits one longer run would have.
/// The statistics are those gathered in the loop, before the run's end adds
/// its last sample and closes the open stance intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Carry {
    /// The state, phases wrapped to [0, 2π).
    pub y: [f64; DIM],
    /// Whole cycles of each phase (the unwrapped phase is `y + 2π·cycles`).
    pub cycles: [f64; LEGS],
    /// The highest half-cycle each phase has reached (events fire past it).
    pub h_max: [f64; LEGS],
    /// Whether the state went non-finite.
    pub failed: bool,
    /// Time of that step (NaN when not failed).
    pub fail_time: f64,
    /// First step of the statistics window the counts below belong to
    /// (`None`: no statistics yet).
    pub window_start: Option<u64>,
    /// Whether each leg is in stance.
    pub in_stance: [bool; LEGS],
    /// When each leg's current stance began.
    pub stance_since: [f64; LEGS],
    /// Closed stance time in the window.
    pub stance_time: [f64; LEGS],
    /// Touchdowns in the window.
    pub n_touchdown: [u64; LEGS],
    /// Lift-offs in the window.
    pub n_liftoff: [u64; LEGS],
    /// Running minimum of each body mode.
    pub mode_min: [f64; MODES],
    /// Running maximum of each body mode.
    pub mode_max: [f64; MODES],
    /// Running sum of squares of each body mode.
    pub mode_sq: [f64; MODES],
    /// Samples in the mode statistics.
    pub samples: u64,
}

/// The fields of a packed [`Carry`] row, in order, with their widths: the
/// one list the binding and the Python package read the layout from.
pub const CARRY_FIELDS: [(&str, usize); 15] = [
    ("y", DIM),
    ("cycles", LEGS),
    ("h_max", LEGS),
    ("failed", 1),
    ("fail_time", 1),
    ("window_start", 1),
    ("in_stance", LEGS),
    ("stance_since", LEGS),
    ("stance_time", LEGS),
    ("n_touchdown", LEGS),
    ("n_liftoff", LEGS),
    ("mode_min", MODES),
    ("mode_max", MODES),
    ("mode_sq", MODES),
    ("samples", 1),
];

/// Counts above this cannot be held exactly in a packed row (a double).
const EXACT_BELOW: u64 = 1 << 53;

impl Carry {
    /// Length of a packed row.
    pub const COLS: usize = {
        let mut n = 0;
        let mut j = 0;
        while j < CARRY_FIELDS.len() {
            n += CARRY_FIELDS[j].1;
            j += 1;
        }
        n
    };

    /// The state a run starts from `y0`, with no history: each phase reduced
    /// to `[0, 2π)` and its whole cycles apart ([`wrap_phase`]).
    pub fn fresh(y0: &[f64; DIM]) -> Self {
        let mut c = Carry {
            y: *y0,
            cycles: [0.0; LEGS],
            h_max: [0.0; LEGS],
            failed: false,
            fail_time: f64::NAN,
            window_start: None,
            in_stance: [false; LEGS],
            stance_since: [0.0; LEGS],
            stance_time: [0.0; LEGS],
            n_touchdown: [0; LEGS],
            n_liftoff: [0; LEGS],
            mode_min: [f64::INFINITY; MODES],
            mode_max: [f64::NEG_INFINITY; MODES],
            mode_sq: [0.0; MODES],
            samples: 0,
        };
        for i in 0..LEGS {
            let (r, m) = wrap_phase(y0[i]);
            c.y[i] = r;
            c.cycles[i] = m;
            c.h_max[i] = 2.0 * m + (r / std::f64::consts::PI).floor();
        }
        c
    }

    /// The unwrapped state (phases `y + 2π·cycles`).
    pub fn state(&self) -> [f64; DIM] {
        std::array::from_fn(|c| {
            self.y[c]
                + if c < LEGS {
                    self.cycles[c] * std::f64::consts::TAU
                } else {
                    0.0
                }
        })
    }

    /// Pack into `row` (length [`Carry::COLS`]), fields as [`CARRY_FIELDS`] lists them.
    pub fn to_row(&self, row: &mut [f64]) {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let mut v: Vec<f64> = Vec::with_capacity(Self::COLS);
        v.extend(self.y);
        v.extend(self.cycles);
        v.extend(self.h_max);
        v.push(flag(self.failed));
        v.push(self.fail_time);
        v.push(self.window_start.map_or(-1.0, |s| s as f64));
        v.extend(self.in_stance.map(flag));
        v.extend(self.stance_since);
        v.extend(self.stance_time);
        v.extend(self.n_touchdown.map(|n| n as f64));
        v.extend(self.n_liftoff.map(|n| n as f64));
        v.extend(self.mode_min);
        v.extend(self.mode_max);
        v.extend(self.mode_sq);
        v.push(self.samples as f64);
        row.copy_from_slice(&v);
    }

    /// Unpack a row of [`Carry::to_row`], refusing one no run could have left.
    pub fn from_row(row: &[f64]) -> Result<Self, ModelError> {
        if row.len() != Self::COLS {
            return Err(ModelError::Shape(format!(
                "carried state: expected {} columns, got {}",
                Self::COLS,
                row.len()
            )));
        }
        let bad = |what: &str, v: f64| ModelError::Param {
            name: format!("carried state ({what})"),
            value: v,
            allowed: "a state a run returned".into(),
        };
        let mut at = 0;
        let mut take = |n: usize| {
            let s = &row[at..at + n];
            at += n;
            s
        };
        let arr = |s: &[f64]| -> [f64; LEGS] { std::array::from_fn(|i| s[i]) };
        let modes = |s: &[f64]| -> [f64; MODES] { std::array::from_fn(|i| s[i]) };
        let flag = |v: f64, what: &str| match v {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(bad(what, v)),
        };
        let whole = |v: f64, what: &str| {
            if v >= 0.0 && v < EXACT_BELOW as f64 && v.fract() == 0.0 {
                Ok(v as u64)
            } else {
                Err(bad(what, v))
            }
        };
        let y: [f64; DIM] = std::array::from_fn(|c| row[c]);
        take(DIM);
        let cycles = arr(take(LEGS));
        let h_max = arr(take(LEGS));
        let failed = flag(take(1)[0], "failed")?;
        let fail_time = take(1)[0];
        let ws = take(1)[0];
        let window_start = if ws == -1.0 {
            None
        } else {
            Some(whole(ws, "window_start")?)
        };
        let st = take(LEGS);
        let mut in_stance = [false; LEGS];
        for i in 0..LEGS {
            in_stance[i] = flag(st[i], "in_stance")?;
        }
        let stance_since = arr(take(LEGS));
        let stance_time = arr(take(LEGS));
        let (td, lo) = (arr(take(LEGS)), arr(take(LEGS)));
        let mut n_touchdown = [0; LEGS];
        let mut n_liftoff = [0; LEGS];
        for i in 0..LEGS {
            n_touchdown[i] = whole(td[i], "n_touchdown")?;
            n_liftoff[i] = whole(lo[i], "n_liftoff")?;
        }
        let mode_min = modes(take(MODES));
        let mode_max = modes(take(MODES));
        let mode_sq = modes(take(MODES));
        let samples = whole(take(1)[0], "samples")?;
        if !failed {
            for (j, v) in y.iter().enumerate() {
                if !v.is_finite() || (j < LEGS && !(0.0..std::f64::consts::TAU).contains(v)) {
                    return Err(bad("y", *v));
                }
            }
            for v in cycles.iter().chain(&h_max) {
                if !v.is_finite() || v.fract() != 0.0 || v.abs() >= EXACT_BELOW as f64 {
                    return Err(bad("cycles", *v));
                }
            }
        }
        Ok(Carry {
            y,
            cycles,
            h_max,
            failed,
            fail_time,
            window_start,
            in_stance,
            stance_since,
            stance_time,
            n_touchdown,
            n_liftoff,
            mode_min,
            mode_max,
            mode_sq,
            samples,
        })
    }
}

/// Whole cycles beyond which an initial phase's cycle count starts at 0:
/// the event thresholds count half-cycles (2m + 1) in doubles, exact below
/// 2^53.
const MAX_INIT_CYCLES: f64 = (1u64 << 50) as f64;

/// A finite phase as `(r, m)` with `r` in [0, 2π) and `m` whole cycles:
/// `r` is the remainder of the phase by 2π, exact for any finite double
/// (`%` is C's `fmod`), so that a phase of 1e17 starts at once and where it
/// should; `m` is the nearest whole number of cycles to the rest, and 0
/// beyond `MAX_INIT_CYCLES` (|phase| > 7e15), where the unwrapped phase
/// could not be held to one cycle anyway.
pub fn wrap_phase(phase: f64) -> (f64, f64) {
    use std::f64::consts::TAU;
    let mut r = phase % TAU;
    if r < 0.0 {
        r += TAU;
        if r >= TAU {
            // A remainder within rounding of −0 is the cycle's start.
            r = 0.0;
        }
    }
    let m = ((phase - r) / TAU).round();
    (r, if m.abs() <= MAX_INIT_CYCLES { m } else { 0.0 })
}

static INTERRUPT: AtomicBool = AtomicBool::new(false);
static STEPS: AtomicU64 = AtomicU64::new(0);

/// Trajectory-steps integrated in this process so far, counted by every
/// block every few thousand steps: a caller reads it before and during a
/// run to show the run's progress.
pub fn steps_done() -> u64 {
    STEPS.load(Ordering::Relaxed)
}

#[inline(always)]
pub(crate) fn count_steps(n: u64) {
    STEPS.fetch_add(n, Ordering::Relaxed);
}

/// Ask every run in progress in this process to stop: each block looks at
/// the flag every few thousand steps, and [`run_batch`] then returns
/// [`ModelError::Interrupted`]. The flag stays set until
/// [`clear_interrupt`]; runs started meanwhile stop at once.
pub fn interrupt() {
    INTERRUPT.store(true, Ordering::Relaxed);
}

/// Clear the flag of [`interrupt`] (the caller that set it, once its run returned).
pub fn clear_interrupt() {
    INTERRUPT.store(false, Ordering::Relaxed);
}

/// Whether [`interrupt`] was called and not cleared.
#[inline(always)]
pub fn interrupted() -> bool {
    INTERRUPT.load(Ordering::Relaxed)
}

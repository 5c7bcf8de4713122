//! What a run is asked to do and what it reports per trajectory, and the
//! process-wide interrupt flag and step counter: shared by the engine and
//! the kernel, so that neither imports the other for them.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ndarray::Array1;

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
    pub fn record_times(&self) -> Array1<f64> {
        let r = self.record.unwrap_or(Record { start: 0, every: 1 });
        Array1::from_iter(
            (0..self.n_records()).map(|j| (r.start + j as u64 * r.every) as f64 * self.dt),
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

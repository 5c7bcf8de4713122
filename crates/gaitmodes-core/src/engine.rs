//! The batch engine: many trajectories in parallel, recorded states and/or
//! online gait events with memory independent of the number of steps.

use std::collections::HashMap;
use std::mem::MaybeUninit;
use std::sync::{Arc, Mutex, OnceLock};

use ndarray::{Array1, Array2, Array3, ArrayView2, ArrayViewMut3, Axis};
use rayon::prelude::*;

use crate::integrate::check_step;
use crate::kernel::{run_block, BlockIn, From};
use crate::model::{ModelError, Params, DIM, LEGS};
pub use crate::run::{
    clear_interrupt, interrupt, interrupted, status, steps_done, Carried, Carry, Origin, Record,
    RunConfig, Start, Stats, Summary, CARRY_FIELDS, FLUSH_BELOW,
};
use crate::schedule::Schedule;
use crate::simd::Vector;
use crate::window::{measure_batch, BatchMeasures};

mod buffers;
mod dispatch;
mod start;
use buffers::*;
pub use dispatch::Simd;
use dispatch::*;
use start::*;

/// Everything a batch call returns; arrays have the trajectory on axis 0.
#[derive(Clone, Debug)]
pub struct BatchOutput {
    /// Status per trajectory.
    pub status: Array1<i32>,
    /// Failure time per trajectory (NaN when OK).
    pub fail_time: Array1<f64>,
    /// Final states `(B, DIM)`, phases unwrapped.
    pub state: Array2<f64>,
    /// Times of recorded states `(R,)`.
    pub record_time: Array1<f64>,
    /// Recorded states `(B, R, DIM)`, phases unwrapped.
    pub records: Array3<f64>,
    /// Touchdown times `(B, LEGS, K)`, oldest first, NaN-padded.
    pub touchdown: Array3<f64>,
    /// Lift-off times `(B, LEGS, K)`, oldest first, NaN-padded.
    pub liftoff: Array3<f64>,
    /// Touchdown counts in the window `(B, LEGS)`.
    pub n_touchdown: Array2<u64>,
    /// Lift-off counts in the window `(B, LEGS)`.
    pub n_liftoff: Array2<u64>,
    /// Stance time in the window `(B, LEGS)`.
    pub stance_time: Array2<f64>,
    /// `(B, MODES)` minimum, maximum and RMS of each body mode over the window.
    pub mode_min: Array2<f64>,
    /// See `mode_min`.
    pub mode_max: Array2<f64>,
    /// See `mode_min`.
    pub mode_rms: Array2<f64>,
    /// The analysed window of each trajectory `(B,)` start and end: the
    /// statistics window, ended at the failure of a failed run and started
    /// after the oldest event kept of any full ring ([`analysis_windows`]);
    /// empty without statistics.
    pub window_t0: Array1<f64>,
    /// See `window_t0`.
    pub window_t1: Array1<f64>,
    /// The gait measures of each trajectory's window, computed when the run
    /// ends (`None` without statistics).
    pub measures: Option<BatchMeasures>,
    /// Each trajectory's [`Carry`], packed `(B, Carry::COLS)`: a run
    /// continued from it (with these rings) gives the bits of one longer run.
    pub carry: Array2<f64>,
}

/// Trajectory inputs of a batch: one row of parameters, one schedule, one
/// initial state and one id per trajectory. `params` and `schedules` may also
/// hold a single entry shared by all.
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    /// Parameters, length B or 1.
    pub params: &'a [Params],
    /// ω schedules, length B or 1.
    pub schedules: &'a [Schedule],
    /// Initial states `(B, DIM)`.
    pub init: ArrayView2<'a, f64>,
    /// Global trajectory ids that key the noise (must fit in 32 bits).
    pub ids: &'a [u64],
}

impl Batch<'_> {
    /// Number of trajectories.
    pub fn len(&self) -> usize {
        self.init.nrows()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn validate(&self, cfg: &RunConfig, carried: bool) -> Result<(), ModelError> {
        let b = self.len();
        if self.init.ncols() != DIM {
            return Err(ModelError::Shape(format!(
                "initial state: expected {DIM} columns (4 phases, 3 modes, 3 mode velocities), got {}",
                self.init.ncols()
            )));
        }
        for (name, len) in [
            ("params", self.params.len()),
            ("schedules", self.schedules.len()),
        ] {
            if len != b && len != 1 {
                return Err(ModelError::Shape(format!(
                    "{name}: expected 1 or {b} entries (one per trajectory), got {len}"
                )));
            }
        }
        if self.ids.len() != b {
            return Err(ModelError::Shape(format!(
                "trajectory ids: expected {b}, got {}",
                self.ids.len()
            )));
        }
        let ctx = |j: usize, e: ModelError| match e {
            ModelError::Param {
                name,
                value,
                allowed,
            } => ModelError::Param {
                name: if b > 1 {
                    format!("{name} (trajectory {j})")
                } else {
                    name
                },
                value,
                allowed,
            },
            other => other,
        };
        // The step limit (a scan of each mode's stability polynomial, tens of
        // µs) depends only on the damping, the stiffness and whether there is
        // noise: a sweep's rows share a few of these, so each is checked once,
        // at its first row (the row an error names, as before).
        let mut checked = std::collections::HashSet::new();
        for (j, p) in self.params.iter().enumerate() {
            p.validate().map_err(|e| ctx(j, e))?;
            let key = (
                p.gamma.map(f64::to_bits),
                p.k.map(f64::to_bits),
                p.sigma != 0.0,
            );
            if checked.insert(key) {
                check_step(cfg.method, p, cfg.dt).map_err(|e| ctx(j, e))?;
            }
        }
        for (j, row) in self.init.outer_iter().enumerate() {
            if carried {
                break; // the carried rows are checked by Carry::from_row
            }
            if let Some(c) = row.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::Param {
                    name: format!("initial state[{j}, {c}]"),
                    value: row[c],
                    allowed: "a finite number".into(),
                });
            }
        }
        if let Some(&id) = self.ids.iter().find(|&&id| id > u32::MAX as u64) {
            return Err(ModelError::Param {
                name: "trajectory id".into(),
                value: id as f64,
                allowed: format!("<= {}", u32::MAX),
            });
        }
        Ok(())
    }
}

/// Integrate a batch in parallel over the current rayon pool.
///
/// Each trajectory's result depends only on its own inputs, its id and the
/// seed, never on the thread count or on which other trajectories share the
/// batch.
///
/// ```
/// use gaitmodes_core::{engine::*, integrate::Method, model::Params, schedule::Schedule};
/// use ndarray::Array2;
/// let mut init = Array2::zeros((2, 10));
/// init.row_mut(1)[0] = 1.0;
/// let cfg = RunConfig { method: Method::Euler, dt: 0.01, n_steps: 1000, seed: 1,
///                       record: None, stats: Some(Stats { start: 500, capacity: 16 }) };
/// let batch = Batch { params: &[Params::horse()], schedules: &[Schedule::constant(1.5)],
///                     init: init.view(), ids: &[0, 1] };
/// let out = run_batch(&batch, &cfg).unwrap();
/// assert_eq!(out.status.to_vec(), vec![0, 0]);
/// assert!(out.n_touchdown.iter().all(|&n| n >= 1));
/// ```
pub fn run_batch(batch: &Batch, cfg: &RunConfig) -> Result<BatchOutput, ModelError> {
    run_batch_on(batch, cfg, Simd::detect())
}

/// [`run_batch`] on the instruction set `simd`, which must be one this CPU
/// has ([`Simd::available`]); the results are the same bits on every level.
pub fn run_batch_on(batch: &Batch, cfg: &RunConfig, simd: Simd) -> Result<BatchOutput, ModelError> {
    run_batch_from(batch, cfg, &Start::BEGIN, simd)
}

/// [`run_batch_on`] from `start`: from a later first step, with its own
/// clock, and from the states an earlier run returned ([`BatchOutput::carry`]
/// and its rings). A run continued so gives, in every output, the bits of
/// one run over both spans.
///
/// ```
/// use gaitmodes_core::{engine::*, integrate::Method, model::Params, schedule::Schedule};
/// use ndarray::Array2;
/// let init = Array2::from_elem((1, 10), 0.5);
/// let cfg = |n_steps| RunConfig { method: Method::Rk4, dt: 0.01, n_steps, seed: 0, record: None,
///                                 stats: Some(Stats { start: 200, capacity: 16 }) };
/// let batch = Batch { params: &[Params::horse()], schedules: &[Schedule::constant(1.5)],
///                     init: init.view(), ids: &[0] };
/// let whole = run_batch(&batch, &cfg(1000)).unwrap();
/// let half = run_batch(&batch, &cfg(500)).unwrap();
/// let start = Start { step: 500, origin: Origin::ZERO, carry: Some(Carried {
///     rows: half.carry.view(), touchdown: half.touchdown.view(), liftoff: half.liftoff.view() }) };
/// let rest = run_batch_from(&batch, &cfg(1000), &start, Simd::detect()).unwrap();
/// assert_eq!(rest.state, whole.state);
/// assert_eq!(rest.touchdown.map(|t| t.to_bits()), whole.touchdown.map(|t| t.to_bits()));
/// assert_eq!(rest.mode_rms, whole.mode_rms);
/// ```
pub fn run_batch_from(
    batch: &Batch,
    cfg: &RunConfig,
    start: &Start,
    simd: Simd,
) -> Result<BatchOutput, ModelError> {
    if !Simd::available().contains(&simd) {
        return Err(ModelError::Shape(format!(
            "instruction set {}: not available on this CPU (available: {})",
            simd.name(),
            Simd::available()
                .iter()
                .map(|s| s.name())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    cfg.validate()?;
    batch.validate(cfg, start.carry.is_some())?;
    let carries = check_start(batch, cfg, start)?;
    let b = batch.len();
    let n_rec = cfg.n_records();
    let cap = cfg.stats.map(|s| s.capacity).unwrap_or(0);
    // Allocated untouched: each worker fills its own chunk with NaN, so the
    // first touch of these (possibly large) buffers is parallel and local.
    let mut records = output_array((b, n_rec, DIM));
    let mut touchdown = output_array((b, LEGS, cap));
    let mut liftoff = output_array((b, LEGS, cap));
    let pick = |v: usize, j: usize| if v == 1 { 0 } else { j };
    let lanes = simd.lanes();
    let chunk = |(c, ((rec, td), lo))| {
        let j0 = c * lanes;
        let traj = |j: usize| {
            let c = match &carries {
                Some(c) => c[j],
                None => {
                    let mut y0 = [0.0; DIM];
                    y0.iter_mut()
                        .zip(batch.init.row(j))
                        .for_each(|(a, &v)| *a = v);
                    Carry::fresh(&y0)
                }
            };
            (
                &batch.params[pick(batch.params.len(), j)],
                &batch.schedules[pick(batch.schedules.len(), j)],
                c,
                batch.ids[j] as u32,
            )
        };
        let (mut td, mut lo) = (nan_filled(td), nan_filled(lo));
        if let (Some(carried), Some(c), Some(stats)) = (&start.carry, &carries, cfg.stats) {
            if stats.start < start.step {
                for l in 0..td.shape()[0] {
                    let j = j0 + l;
                    refill(&mut td, l, carried.touchdown, j, c[j].n_touchdown);
                    refill(&mut lo, l, carried.liftoff, j, c[j].n_liftoff);
                }
            }
        }
        simd.run(
            Chunk {
                j0,
                traj: &traj,
                rec: nan_filled(rec),
                td,
                lo,
            },
            cfg,
            From {
                step: start.step,
                origin: start.origin,
                held_body: false,
            },
        )
    };
    // One chunk (a single trajectory, the explorer's) runs on this thread:
    // rayon's pool may be busy with other callers' batches, and a job
    // injected there waits for them.
    let per_chunk: Vec<Vec<Summary>> = if b <= lanes {
        records
            .axis_chunks_iter_mut(Axis(0), lanes)
            .zip(touchdown.axis_chunks_iter_mut(Axis(0), lanes))
            .zip(liftoff.axis_chunks_iter_mut(Axis(0), lanes))
            .enumerate()
            .map(chunk)
            .collect()
    } else {
        records
            .axis_chunks_iter_mut(Axis(0), lanes)
            .into_par_iter()
            .zip(touchdown.axis_chunks_iter_mut(Axis(0), lanes))
            .zip(liftoff.axis_chunks_iter_mut(Axis(0), lanes))
            .enumerate()
            .map(chunk)
            .collect()
    };
    let summaries: Vec<Summary> = per_chunk.into_iter().flatten().collect();
    // SAFETY: the chunks cover axis 0 and nan_filled initialised every element.
    let (records, touchdown, liftoff) = unsafe {
        (
            records.assume_init(),
            touchdown.assume_init(),
            liftoff.assume_init(),
        )
    };
    if interrupted() {
        return Err(ModelError::Interrupted);
    }
    let summaries = ndarray::Array1::from(summaries);
    let mut out = BatchOutput {
        status: summaries.mapv(|s| s.status),
        fail_time: summaries.mapv(|s| s.fail_time),
        state: stack(&summaries, |s| s.state),
        record_time: cfg.record_times(start.origin),
        records,
        touchdown,
        liftoff,
        n_touchdown: stack(&summaries, |s| s.n_touchdown),
        n_liftoff: stack(&summaries, |s| s.n_liftoff),
        stance_time: stack(&summaries, |s| s.stance_time),
        mode_min: stack(&summaries, |s| s.mode_min),
        mode_max: stack(&summaries, |s| s.mode_max),
        mode_rms: stack(&summaries, |s| s.mode_rms),
        window_t0: Array1::zeros(0),
        window_t1: Array1::zeros(0),
        measures: None,
        carry: carry_rows(&summaries),
    };
    if let Some(stats) = cfg.stats {
        let (t0, t1) = analysis_windows(&out, cfg, stats, start.origin);
        out.measures = Some(measure_batch(
            out.touchdown.view(),
            out.liftoff.view(),
            t0.view(),
            t1.view(),
        ));
        (out.window_t0, out.window_t1) = (t0, t1);
    }
    Ok(out)
}

/// One trajectory from `carry` at step `from_step` to `cfg.n_steps`, on the
/// same kernel and the same single-lane path as a batch of one
/// ([`run_batch_from`]), without the batch's checks, threads and allocations:
/// the controller's stepper calls it once a step, having checked its inputs.
/// `td`/`lo` are `(1, LEGS, K)` rings the run fills with the events of the
/// window `cfg.stats` (NaN where none); `held_body` holds the body modes at
/// their carried values over each step.
#[allow(clippy::too_many_arguments)]
pub fn run_one(
    params: &Params,
    schedule: &Schedule,
    carry: Carry,
    id: u32,
    cfg: &RunConfig,
    from_step: u64,
    origin: Origin,
    held_body: bool,
    simd: Simd,
    td: ArrayViewMut3<f64>,
    lo: ArrayViewMut3<f64>,
) -> Summary {
    let traj = move |_: usize| (params, schedule, carry, id);
    let mut rec = Array3::<f64>::zeros((1, 0, DIM));
    simd.run(
        Chunk {
            j0: 0,
            traj: &traj,
            rec: rec.view_mut(),
            td,
            lo,
        },
        cfg,
        From {
            step: from_step,
            origin,
            held_body,
        },
    )[0]
}

/// The window analysed for each trajectory: `[start · dt, n_steps · dt]`,
/// ended at the failure time of a failed run, and started no earlier than
/// the oldest event still kept of any ring that overflowed (older events of
/// that leg are lost, so the window cannot reach back before them).
pub fn analysis_windows(
    out: &BatchOutput,
    cfg: &RunConfig,
    stats: Stats,
    origin: Origin,
) -> (Array1<f64>, Array1<f64>) {
    let b = out.status.len();
    let (start, end) = (
        origin.at(stats.start, cfg.dt),
        origin.at(cfg.n_steps, cfg.dt),
    );
    let mut t0 = Array1::from_elem(b, start);
    let mut t1 = Array1::from_elem(b, end);
    let cap = stats.capacity as u64;
    for j in 0..b {
        if out.status[j] != status::OK {
            t1[j] = out.fail_time[j];
        }
        if cap == 0 {
            continue;
        }
        let mut late = f64::NEG_INFINITY;
        let mut over = false;
        for i in 0..LEGS {
            for (count, ring) in [
                (&out.n_touchdown, &out.touchdown),
                (&out.n_liftoff, &out.liftoff),
            ] {
                if count[[j, i]] > cap {
                    over = true;
                    late = late.max(ring[[j, i, 0]]);
                }
            }
        }
        if over {
            t0[j] = t0[j].max(late);
        }
    }
    (t0, t1)
}

/// `work` on a pool of `threads` threads (0: rayon's global pool, all cores
/// or `RAYON_NUM_THREADS`): the one place where the number of threads of
/// engine work is decided, for the integration and the gait measures alike.
///
/// A pool of each size is started once and kept: starting one costs about
/// half a millisecond, more than a short call's work (the explorer advances
/// one trajectory by a frame's 33 steps at a time).
pub fn on_threads<T: Send>(
    threads: usize,
    work: impl FnOnce() -> T + Send,
) -> Result<T, ModelError> {
    if threads == 0 {
        return Ok(work());
    }
    Ok(pool_of(threads)?.install(work))
}

/// The kept pool of `threads` threads, started on first use.
fn pool_of(threads: usize) -> Result<Arc<rayon::ThreadPool>, ModelError> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let pools = POOLS.get_or_init(|| Mutex::new(HashMap::new()));
    // A panic elsewhere while the lock was held leaves the map itself intact.
    let mut pools = pools.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(Arc::clone(p));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ModelError::Shape(format!("could not start {threads} threads: {e}")))?;
    let pool = Arc::new(pool);
    pools.insert(threads, Arc::clone(&pool));
    Ok(pool)
}

/// [`run_batch`] on `threads` threads ([`on_threads`]).
pub fn run_batch_threads(
    batch: &Batch,
    cfg: &RunConfig,
    threads: usize,
) -> Result<BatchOutput, ModelError> {
    run_batch_threads_from(batch, cfg, &Start::BEGIN, threads)
}

/// [`run_batch_from`] on `threads` threads ([`on_threads`]).
pub fn run_batch_threads_from(
    batch: &Batch,
    cfg: &RunConfig,
    start: &Start,
    threads: usize,
) -> Result<BatchOutput, ModelError> {
    on_threads(threads, || {
        run_batch_from(batch, cfg, start, Simd::detect())
    })?
}

//! The batch engine: many trajectories in parallel, recorded states and/or
//! online gait events with memory independent of the number of steps.

use std::mem::MaybeUninit;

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
    let summaries: Vec<Summary> = records
        .axis_chunks_iter_mut(Axis(0), lanes)
        .into_par_iter()
        .zip(touchdown.axis_chunks_iter_mut(Axis(0), lanes))
        .zip(liftoff.axis_chunks_iter_mut(Axis(0), lanes))
        .enumerate()
        .map(|(c, ((rec, td), lo))| {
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
                },
            )
        })
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect();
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

/// Check where a run starts against its configuration, and unpack the
/// carried states (`None` for a run from initial states).
fn check_start(
    batch: &Batch,
    cfg: &RunConfig,
    start: &Start,
) -> Result<Option<Vec<Carry>>, ModelError> {
    let step = |name: &str, value: u64, allowed: String| ModelError::Param {
        name: name.into(),
        value: value as f64,
        allowed,
    };
    if start.step >= cfg.n_steps {
        return Err(step(
            "n_steps",
            cfg.n_steps,
            format!("> the first step {} (at least one step)", start.step),
        ));
    }
    if start.origin.step > start.step || !start.origin.time.is_finite() {
        return Err(step(
            "clock origin step",
            start.origin.step,
            format!("<= the first step {} (with a finite time)", start.step),
        ));
    }
    if let Some(r) = cfg.record {
        if r.start < start.step {
            return Err(step(
                "record start step",
                r.start,
                format!(">= the first step {}", start.step),
            ));
        }
    }
    let goes_on = cfg.stats.filter(|s| s.start < start.step);
    if let Some(s) = goes_on.filter(|s| s.start < start.origin.step) {
        return Err(step(
            "window start step",
            s.start,
            format!(
                ">= the clock's origin {} (a window cannot span a change of dt)",
                start.origin.step
            ),
        ));
    }
    let Some(carried) = start.carry else {
        if let Some(s) = goes_on {
            return Err(step(
                "window start step",
                s.start,
                format!(
                    ">= the first step {} (a window that began earlier needs the carried state)",
                    start.step
                ),
            ));
        }
        return Ok(None);
    };
    let b = batch.len();
    if carried.rows.dim() != (b, Carry::COLS) {
        return Err(ModelError::Shape(format!(
            "carried state: expected ({b}, {}), got {:?}",
            Carry::COLS,
            carried.rows.dim()
        )));
    }
    let rows: Vec<Carry> = carried
        .rows
        .outer_iter()
        .map(|r| Carry::from_row(&r.to_vec()))
        .collect::<Result<_, _>>()?;
    if let Some(s) = goes_on {
        for rings in [carried.touchdown, carried.liftoff] {
            if rings.dim().0 != b || rings.dim().1 != LEGS {
                return Err(ModelError::Shape(format!(
                    "carried events: expected ({b}, {LEGS}, K), got {:?}",
                    rings.dim()
                )));
            }
        }
        let _ = s;
        for (j, c) in rows.iter().enumerate() {
            if c.window_start != Some(s.start) || c.samples != start.step - s.start {
                return Err(step(
                    "window start step",
                    s.start,
                    format!(
                        "the carried window's start {} (trajectory {j}), or >= the first step {}",
                        c.window_start
                            .map_or("(none)".to_string(), |w| w.to_string()),
                        start.step
                    ),
                ));
            }
        }
    }
    Ok(Some(rows))
}

/// Put trajectory `j`'s carried events (oldest first, `count` in all) back
/// into ring `l` of `buf`, where the run's pushes go on from. The rings may
/// have another capacity than the run's: the newest events that fit are
/// kept (with no event lost, the bits of a run with this capacity throughout).
fn refill(
    buf: &mut ArrayViewMut3<f64>,
    l: usize,
    from: ndarray::ArrayView3<f64>,
    j: usize,
    count: [u64; LEGS],
) {
    let cap = buf.shape()[2] as u64;
    let old_cap = from.shape()[2] as u64;
    for (i, &n) in count.iter().enumerate() {
        let had = n.min(old_cap);
        let kept = had.min(cap);
        for q in 0..kept {
            buf[[l, i, ((n - kept + q) % cap) as usize]] = from[[j, i, (had - kept + q) as usize]];
        }
    }
}

/// The summaries' carried states as packed rows.
fn carry_rows(summaries: &Array1<Summary>) -> Array2<f64> {
    let mut out = Array2::zeros((summaries.len(), Carry::COLS));
    for (row, s) in out.outer_iter_mut().zip(summaries.iter()) {
        s.carry
            .to_row(row.into_slice().expect("a row of a standard array"));
    }
    out
}

/// An uninitialised output array, its pages not yet touched. A large one is
/// offered to the kernel for transparent huge pages: first-touching 4 KiB
/// pages one fault at a time costs about 0.7 ms per MiB here (2.7 µs a
/// fault), a fifth of a 2000-step run of 4096 trajectories with their event
/// buffers; in 2 MiB pages it is the time to zero them. Where the kernel does
/// not honour the advice (or is not Linux), nothing changes.
fn output_array(shape: (usize, usize, usize)) -> Array3<MaybeUninit<f64>> {
    let len = shape.0 * shape.1 * shape.2;
    let mut v: Vec<MaybeUninit<f64>> = Vec::with_capacity(len);
    // SAFETY: MaybeUninit elements need no initialisation.
    unsafe { v.set_len(len) };
    advise_huge_pages(&mut v);
    Array3::from_shape_vec(shape, v).expect("the length is the shape's product")
}

/// Ask the kernel to back `buf` with transparent huge pages (advice only).
#[cfg(target_os = "linux")]
fn advise_huge_pages(buf: &mut [MaybeUninit<f64>]) {
    const HUGE: usize = 2 << 20;
    const PAGE: usize = 4096;
    let bytes = std::mem::size_of_val(buf);
    if bytes < 2 * HUGE {
        return;
    }
    // madvise wants a page-aligned start; the kernel uses huge pages for the
    // 2 MiB-aligned parts of the range.
    let start = buf.as_mut_ptr() as usize;
    let aligned = start.next_multiple_of(PAGE);
    let len = (bytes - (aligned - start)) / PAGE * PAGE;
    // SAFETY: the range lies inside `buf`, which this function borrows; the
    // advice changes how its pages are backed, never their contents.
    unsafe {
        libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_: &mut [MaybeUninit<f64>]) {}

/// Fill a chunk of an uninitialised standard-layout array with NaN and view
/// it as `f64`.
fn nan_filled(mut v: ArrayViewMut3<'_, MaybeUninit<f64>>) -> ArrayViewMut3<'_, f64> {
    v.fill(MaybeUninit::new(f64::NAN));
    let shape = v.raw_dim();
    assert!(v.is_standard_layout());
    // SAFETY: every element was just initialised; the view keeps the chunk's
    // shape, its standard (C) strides, its pointer and its borrow.
    unsafe { ArrayViewMut3::from_shape_ptr(shape, v.as_mut_ptr().cast::<f64>()) }
}

/// One row per trajectory of a fixed-size field of its summary.
fn stack<T: Copy + Default, const N: usize>(
    summaries: &Array1<Summary>,
    field: impl Fn(&Summary) -> [T; N],
) -> Array2<T> {
    let mut out = Array2::from_elem((summaries.len(), N), T::default());
    for (mut row, s) in out.outer_iter_mut().zip(summaries.iter()) {
        row.iter_mut().zip(field(s)).for_each(|(a, v)| *a = v);
    }
    out
}

/// `work` on a pool of `threads` threads (0: rayon's global pool, all cores
/// or `RAYON_NUM_THREADS`): the one place where the number of threads of
/// engine work is decided, for the integration and the gait measures alike.
pub fn on_threads<T: Send>(
    threads: usize,
    work: impl FnOnce() -> T + Send,
) -> Result<T, ModelError> {
    if threads == 0 {
        return Ok(work());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ModelError::Shape(format!("could not start {threads} threads: {e}")))?;
    Ok(pool.install(work))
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

/// The instruction set the kernel runs on; every choice gives the same bits.
/// Ordered from the lowest level to the highest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// Baseline x86-64 / any architecture, blocks of 4 lanes.
    Generic,
    /// AVX2, blocks of 8 lanes.
    Avx2,
    /// AVX-512 (F, DQ, VL), blocks of 16 lanes.
    Avx512,
}

type TrajFn<'f, 'a> = dyn Fn(usize) -> (&'a Params, &'a Schedule, Carry, u32) + Sync + 'f;

impl Simd {
    /// Every level, lowest first.
    pub const ALL: [Simd; 3] = [Simd::Generic, Simd::Avx2, Simd::Avx512];

    /// The best level this CPU has, unless `GAITMODES_SIMD` (`generic`, `avx2`,
    /// `avx512`) asks for a lower one. A request for a level the CPU lacks
    /// gives the best it has: [`Simd::detect`]'s result says which one runs.
    pub fn detect() -> Self {
        let best = Self::best();
        match std::env::var("GAITMODES_SIMD").as_deref() {
            Ok("generic") => Simd::Generic,
            Ok("avx2") if best != Simd::Generic => Simd::Avx2,
            _ => best,
        }
    }

    /// The levels this CPU can run, lowest first.
    pub fn available() -> Vec<Simd> {
        let best = Self::best();
        Self::ALL.into_iter().filter(|&s| s <= best).collect()
    }

    /// The level's name, as `GAITMODES_SIMD` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Generic => "generic",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512vl")
            {
                return Simd::Avx512;
            }
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                return Simd::Avx2;
            }
        }
        Simd::Generic
    }

    /// Trajectories per block.
    pub fn lanes(self) -> usize {
        match self {
            Simd::Avx512 => 16,
            Simd::Avx2 => 8,
            Simd::Generic => 4,
        }
    }

    fn run(self, chunk: Chunk<'_, '_, '_>, cfg: &RunConfig, from: From) -> Vec<Summary> {
        match self {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: detect() chose this level only if the CPU has the features.
            Simd::Avx512 => unsafe { chunk_avx512(chunk, cfg, from) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Simd::Avx2 => unsafe { chunk_avx2(chunk, cfg, from) },
            _ => run_chunk::<f64, 4>(chunk, cfg, from),
        }
    }
}

/// Consecutive trajectories from `j0` on, with their slices of the outputs
/// (`rec` is `(len, R, DIM)`, `td`/`lo` are `(len, LEGS, K)`).
struct Chunk<'v, 'f, 'a> {
    j0: usize,
    traj: &'f TrajFn<'f, 'a>,
    rec: ArrayViewMut3<'v, f64>,
    td: ArrayViewMut3<'v, f64>,
    lo: ArrayViewMut3<'v, f64>,
}

/// A chunk of trajectories: one full block of `L` lanes, or single lanes for a
/// short last chunk (a trajectory's bits do not depend on its block).
#[inline(always)]
fn run_chunk<V: Vector, const L: usize>(
    chunk: Chunk<'_, '_, '_>,
    cfg: &RunConfig,
    from: From,
) -> Vec<Summary> {
    let Chunk {
        j0,
        traj,
        mut rec,
        mut td,
        mut lo,
    } = chunk;
    let len = rec.shape()[0];
    if len == L {
        let lanes: [_; L] = std::array::from_fn(|l| traj(j0 + l));
        let input = BlockIn {
            params: std::array::from_fn(|l| lanes[l].0),
            schedules: std::array::from_fn(|l| lanes[l].1),
            start: std::array::from_fn(|l| lanes[l].2),
            ids: std::array::from_fn(|l| lanes[l].3),
        };
        return run_block::<V, V, L>(&input, cfg, from, rec, td, lo).to_vec();
    }
    // A plain loop, not a closure: the kernel must be inlined into the caller
    // that carries the target features.
    let mut out = Vec::with_capacity(len);
    for l in 0..len {
        let (p, s, c, id) = traj(j0 + l);
        let input = BlockIn {
            params: [p],
            schedules: [s],
            start: [c],
            ids: [id],
        };
        let r = ndarray::s![l..l + 1, .., ..];
        out.push(
            run_block::<f64, V, 1>(
                &input,
                cfg,
                from,
                rec.slice_mut(r),
                td.slice_mut(r),
                lo.slice_mut(r),
            )[0],
        );
    }
    out
}

/// [`run_chunk`] compiled for one instruction set and block width.
macro_rules! chunk_for {
    ($name:ident, $features:literal, $vector:ty, $lanes:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $name(chunk: Chunk<'_, '_, '_>, cfg: &RunConfig, from: From) -> Vec<Summary> {
            crate::simd::align_frame_for::<$vector>();
            run_chunk::<$vector, $lanes>(chunk, cfg, from)
        }
    };
}

chunk_for!(
    chunk_avx512,
    "avx512f,avx512dq,avx512vl,fma",
    crate::simd::Pair<crate::simd::F8>,
    16
);
chunk_for!(
    chunk_avx2,
    "avx2,fma",
    crate::simd::Pair<crate::simd::F4>,
    8
);

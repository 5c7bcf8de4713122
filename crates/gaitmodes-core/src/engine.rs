//! The batch engine: many trajectories in parallel, recorded states and/or
//! online gait events with memory independent of the number of steps.

use std::f64::consts::{PI, TAU};

use ndarray::{Array1, Array2, Array3, ArrayView2, ArrayViewMut2, Zip};

use crate::integrate::{check_step, step, Method};
use crate::model::{ModelError, Params, DIM, LEGS, MODES};
use crate::noise::normals4;
use crate::schedule::{Cursor, Schedule};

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

    fn validate(&self) -> Result<(), ModelError> {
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
}

/// Online events of one leg kept in a ring buffer.
struct Ring<'a> {
    buf: ndarray::ArrayViewMut1<'a, f64>,
    count: u64,
}

impl Ring<'_> {
    #[inline(always)]
    fn push(&mut self, t: f64) {
        let cap = self.buf.len() as u64;
        if cap > 0 {
            self.buf[(self.count % cap) as usize] = t;
        }
        self.count += 1;
    }

    /// Rotate so that the oldest kept event comes first.
    fn finish(&mut self) {
        let cap = self.buf.len() as u64;
        if cap > 0 && self.count > cap {
            let start = (self.count % cap) as usize;
            let v: Vec<f64> = self.buf.iter().copied().collect();
            for j in 0..cap as usize {
                self.buf[j] = v[(start + j) % cap as usize];
            }
        }
    }
}

/// Integrate one trajectory. `rec` is `(R, DIM)`, `td` and `lo` are `(LEGS, K)`.
///
/// The phases are kept wrapped in `[0, 2π)` with an integer cycle count, so
/// long runs lose no precision; events are the crossings of `θ = π` (touchdown)
/// and `θ = 2π` (lift-off) in the forward direction, located inside the step
/// by linear interpolation. A phase that slips backwards produces no event
/// until it passes its last crossed level again.
#[allow(clippy::too_many_arguments)]
pub fn run_trajectory(
    p: &Params,
    s: &Schedule,
    y0: &[f64; DIM],
    traj: u32,
    cfg: &RunConfig,
    mut rec: ArrayViewMut2<f64>,
    mut td: ArrayViewMut2<f64>,
    mut lo: ArrayViewMut2<f64>,
) -> Summary {
    let dt = cfg.dt;
    let noise = p.sigma * dt.sqrt();
    let mut y = *y0;
    let mut cycles = [0i64; LEGS];
    let mut h_max = [0i64; LEGS];
    for i in 0..LEGS {
        let m = (y[i] / TAU).floor();
        y[i] -= m * TAU;
        cycles[i] = m as i64;
        h_max[i] = 2 * cycles[i] + half_cycle(y[i]);
    }
    let (mut tds, mut los): (Vec<Ring>, Vec<Ring>) = (
        td.outer_iter_mut()
            .map(|buf| Ring { buf, count: 0 })
            .collect(),
        lo.outer_iter_mut()
            .map(|buf| Ring { buf, count: 0 })
            .collect(),
    );
    let w0 = cfg.stats.map(|st| st.start).unwrap_or(u64::MAX);
    let mut in_stance = [false; LEGS];
    let mut stance_since = [0.0; LEGS];
    let mut stance_time = [0.0; LEGS];
    let mut mode_min = [f64::INFINITY; MODES];
    let mut mode_max = [f64::NEG_INFINITY; MODES];
    let mut mode_sq = [0.0; MODES];
    let mut samples = 0u64;
    let mut status = status::OK;
    let mut fail_time = f64::NAN;
    let mut cursor = Cursor::default();
    let mut dw = [0.0; LEGS];

    let unwrapped = |y: &[f64; DIM], cycles: &[i64; LEGS]| {
        let mut u = *y;
        for i in 0..LEGS {
            u[i] += cycles[i] as f64 * TAU;
        }
        u
    };
    let mut sample_modes = |y: &[f64; DIM]| {
        for x in 0..MODES {
            let m = y[LEGS + x];
            mode_min[x] = mode_min[x].min(m);
            mode_max[x] = mode_max[x].max(m);
            mode_sq[x] += m * m;
        }
        samples += 1;
    };
    let (rec_start, rec_every) = cfg
        .record
        .map(|r| (r.start, r.every))
        .unwrap_or((u64::MAX, 1));
    let n_rec = rec.nrows() as u64;

    let mut n_done = cfg.n_steps;
    for n in 0..cfg.n_steps {
        let t = n as f64 * dt;
        if n >= rec_start && (n - rec_start).is_multiple_of(rec_every) {
            let j = (n - rec_start) / rec_every;
            if j < n_rec {
                let u = unwrapped(&y, &cycles);
                rec.row_mut(j as usize)
                    .iter_mut()
                    .zip(u)
                    .for_each(|(r, v)| *r = v);
            }
        }
        if n >= w0 {
            if n == w0 {
                for i in 0..LEGS {
                    in_stance[i] = h_max[i] % 2 != 0;
                    stance_since[i] = t;
                }
            }
            sample_modes(&y);
        }
        if noise != 0.0 {
            let z = normals4(cfg.seed, traj, n);
            for i in 0..LEGS {
                dw[i] = noise * z[i];
            }
        }
        let old = y;
        step(cfg.method, p, s, &mut cursor, t, dt, &mut y, &dw);
        // Decaying body modes would otherwise fall into subnormal numbers, which
        // are up to 100x slower on x86; values this small are zero for the model.
        for v in &mut y[LEGS..] {
            if v.abs() < FLUSH_BELOW {
                *v = 0.0;
            }
        }
        if !y.iter().all(|v| v.is_finite()) {
            status = status::NON_FINITE;
            fail_time = t + dt;
            n_done = n;
            break;
        }
        for i in 0..LEGS {
            let h_new = 2 * cycles[i] + (y[i] / PI).floor() as i64;
            while h_new > h_max[i] {
                h_max[i] += 1;
                if n >= w0 {
                    let level = (h_max[i] - 2 * cycles[i]) as f64 * PI;
                    let frac = ((level - old[i]) / (y[i] - old[i])).clamp(0.0, 1.0);
                    let te = t + frac * dt;
                    if h_max[i] % 2 != 0 {
                        tds[i].push(te);
                        in_stance[i] = true;
                        stance_since[i] = te;
                    } else {
                        los[i].push(te);
                        if in_stance[i] {
                            stance_time[i] += te - stance_since[i];
                        }
                        in_stance[i] = false;
                    }
                }
            }
            let m = (y[i] / TAU).floor();
            if m != 0.0 {
                y[i] -= m * TAU;
                cycles[i] += m as i64;
            }
        }
    }
    let t_final = n_done as f64 * dt;
    if status == status::OK {
        let n = cfg.n_steps;
        if n >= rec_start && (n - rec_start).is_multiple_of(rec_every) {
            let j = (n - rec_start) / rec_every;
            if j < n_rec {
                let u = unwrapped(&y, &cycles);
                rec.row_mut(j as usize)
                    .iter_mut()
                    .zip(u)
                    .for_each(|(r, v)| *r = v);
            }
        }
        if n >= w0 {
            sample_modes(&y);
        }
    }
    if w0 <= n_done {
        for i in 0..LEGS {
            if in_stance[i] {
                stance_time[i] += t_final - stance_since[i];
            }
        }
    }
    let mut summary = Summary {
        status,
        fail_time,
        state: unwrapped(&y, &cycles),
        n_touchdown: [0; LEGS],
        n_liftoff: [0; LEGS],
        stance_time,
        mode_min: [f64::NAN; MODES],
        mode_max: [f64::NAN; MODES],
        mode_rms: [f64::NAN; MODES],
    };
    for i in 0..LEGS {
        tds[i].finish();
        los[i].finish();
        summary.n_touchdown[i] = tds[i].count;
        summary.n_liftoff[i] = los[i].count;
    }
    if samples > 0 {
        for x in 0..MODES {
            summary.mode_min[x] = mode_min[x];
            summary.mode_max[x] = mode_max[x];
            summary.mode_rms[x] = (mode_sq[x] / samples as f64).sqrt();
        }
    }
    summary
}

/// `floor(θ/π)` for a wrapped phase in `[0, 2π)`: 0 in swing, 1 in stance.
#[inline(always)]
fn half_cycle(theta: f64) -> i64 {
    (theta / PI).floor() as i64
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

    fn validate(&self, cfg: &RunConfig) -> Result<(), ModelError> {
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
        for (j, p) in self.params.iter().enumerate() {
            p.validate().map_err(|e| ctx(j, e))?;
            check_step(cfg.method, p, cfg.dt).map_err(|e| ctx(j, e))?;
        }
        for (j, row) in self.init.outer_iter().enumerate() {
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
    cfg.validate()?;
    batch.validate(cfg)?;
    let b = batch.len();
    let n_rec = cfg.n_records();
    let cap = cfg.stats.map(|s| s.capacity).unwrap_or(0);
    let mut records = Array3::from_elem((b, n_rec, DIM), f64::NAN);
    let mut touchdown = Array3::from_elem((b, LEGS, cap), f64::NAN);
    let mut liftoff = Array3::from_elem((b, LEGS, cap), f64::NAN);
    let pick = |v: usize, j: usize| if v == 1 { 0 } else { j };
    let summaries = Zip::indexed(records.outer_iter_mut())
        .and(touchdown.outer_iter_mut())
        .and(liftoff.outer_iter_mut())
        .par_map_collect(|j, rec, td, lo| {
            let mut y0 = [0.0; DIM];
            y0.iter_mut()
                .zip(batch.init.row(j))
                .for_each(|(a, &v)| *a = v);
            run_trajectory(
                &batch.params[pick(batch.params.len(), j)],
                &batch.schedules[pick(batch.schedules.len(), j)],
                &y0,
                batch.ids[j] as u32,
                cfg,
                rec,
                td,
                lo,
            )
        });
    let mut out = BatchOutput {
        status: summaries.mapv(|s| s.status),
        fail_time: summaries.mapv(|s| s.fail_time),
        state: Array2::zeros((b, DIM)),
        record_time: cfg.record_times(),
        records,
        touchdown,
        liftoff,
        n_touchdown: Array2::zeros((b, LEGS)),
        n_liftoff: Array2::zeros((b, LEGS)),
        stance_time: Array2::zeros((b, LEGS)),
        mode_min: Array2::zeros((b, MODES)),
        mode_max: Array2::zeros((b, MODES)),
        mode_rms: Array2::zeros((b, MODES)),
    };
    for (j, s) in summaries.iter().enumerate() {
        out.state.row_mut(j).assign(&ndarray::aview1(&s.state));
        out.n_touchdown
            .row_mut(j)
            .assign(&ndarray::aview1(&s.n_touchdown));
        out.n_liftoff
            .row_mut(j)
            .assign(&ndarray::aview1(&s.n_liftoff));
        out.stance_time
            .row_mut(j)
            .assign(&ndarray::aview1(&s.stance_time));
        out.mode_min
            .row_mut(j)
            .assign(&ndarray::aview1(&s.mode_min));
        out.mode_max
            .row_mut(j)
            .assign(&ndarray::aview1(&s.mode_max));
        out.mode_rms
            .row_mut(j)
            .assign(&ndarray::aview1(&s.mode_rms));
    }
    Ok(out)
}

/// [`run_batch`] on a dedicated pool of `threads` threads (0: rayon's default).
pub fn run_batch_threads(
    batch: &Batch,
    cfg: &RunConfig,
    threads: usize,
) -> Result<BatchOutput, ModelError> {
    if threads == 0 {
        return run_batch(batch, cfg);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ModelError::Shape(format!("could not start {threads} threads: {e}")))?;
    pool.install(|| run_batch(batch, cfg))
}

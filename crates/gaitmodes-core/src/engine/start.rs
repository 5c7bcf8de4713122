//! Where a run starts: the checks of a continued run's carried state, and its
//! rings put back.

use super::*;

/// Check where a run starts against its configuration, and unpack the
/// carried states (`None` for a run from initial states).
pub(super) fn check_start(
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
        .map(|r| match r.as_slice() {
            Some(row) => Carry::from_row(row),
            None => Carry::from_row(&r.to_vec()),
        })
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
pub(super) fn refill(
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
pub(super) fn carry_rows(summaries: &Array1<Summary>) -> Array2<f64> {
    let mut out = Array2::zeros((summaries.len(), Carry::COLS));
    for (row, s) in out.outer_iter_mut().zip(summaries.iter()) {
        s.carry
            .to_row(row.into_slice().expect("a row of a standard array"));
    }
    out
}

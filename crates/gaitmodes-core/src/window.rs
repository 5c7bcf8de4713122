//! Gait measures of one analysis window from a trajectory's events.
//!
//! The batch counterpart of `gaitmodes.gait.analyse_events` (Python), which
//! stays the reference and the place where the definitions are documented;
//! the Python tests compare the two on ensembles of every gait. Per leg: the
//! stride period (touchdown to touchdown), the duty factor (stance of each
//! whole stride over the strides' span) and the touchdown lag behind the left
//! fore leg as the circular mean of each touchdown's fraction of the enclosing
//! LF stride, with its resultant length ("lock"). The gait label is then one
//! scalar decision on these numbers (`gaitmodes.gait.classify`).

use std::f64::consts::TAU;

use ndarray::{Array2, ArrayView1, ArrayView2, ArrayView3, Axis};
use rayon::prelude::*;

use crate::model::LEGS;

/// What [`measure`] finds in one window, per leg (LF, RF, LH, RH).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowMeasures {
    /// Mean touchdown-to-touchdown time; NaN with fewer than 2 touchdowns.
    pub stride_period: [f64; LEGS],
    /// Stance time of the whole strides over their span; NaN likewise.
    pub duty_factor: [f64; LEGS],
    /// Touchdown lag behind LF, fraction of a stride in [0, 1); NaN when
    /// LF has fewer than 2 touchdowns or no touchdown of the leg falls
    /// inside an LF stride.
    pub phase_lag: [f64; LEGS],
    /// Resultant length of the lag's fractions (1 = locked); 0 when undefined.
    pub lock: [f64; LEGS],
    /// Touchdowns in the window.
    pub n_touchdowns: [u64; LEGS],
    /// Per leg pair of [`PAIRS`] (fore, hind, left, right): the second leg's
    /// touchdown lag behind the first, as `phase_lag` is behind LF.
    pub pair_lag: [f64; 4],
    /// The resultant length of each pair's lag (1 = the pair is locked).
    pub pair_lock: [f64; 4],
}

/// The leg pairs, as (first, second) legs: fore (LF, RF), hind (LH, RH),
/// left (LF, LH), right (RF, RH).
pub const PAIRS: [(usize, usize); 4] = [(0, 1), (2, 3), (0, 2), (1, 3)];
/// Names of [`PAIRS`].
pub const PAIR_NAMES: [&str; 4] = ["fore", "hind", "left", "right"];

/// The circular mean lag of touchdowns `x` behind the strides of `reference`
/// (each touchdown's fraction of the enclosing stride) and its resultant
/// length; None where no touchdown falls inside a stride.
fn lag_behind(reference: &[f64], x: &[f64]) -> Option<(f64, f64)> {
    let (mut re, mut im, mut count) = (0.0, 0.0, 0usize);
    if reference.len() < 2 {
        return None;
    }
    for &t in x {
        let k = reference.partition_point(|&r| r <= t);
        if k == 0 || k >= reference.len() {
            continue;
        }
        let (a, b) = (reference[k - 1], reference[k]);
        let (s, c) = (TAU * ((t - a) / (b - a))).sin_cos();
        re += c;
        im += s;
        count += 1;
    }
    if count == 0 {
        return None;
    }
    let (re, im) = (re / count as f64, im / count as f64);
    Some(((im.atan2(re) / TAU).rem_euclid(1.0), re.hypot(im)))
}

/// The finite events of `x` inside `[t0, t1]`, sorted.
fn in_window(x: ArrayView1<'_, f64>, t0: f64, t1: f64) -> Vec<f64> {
    let mut v: Vec<f64> = x
        .iter()
        .copied()
        .filter(|&t| t.is_finite() && t >= t0 && t <= t1)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Gait measures of the window `[t0, t1]` from touchdown and lift-off times
/// per leg (`td`, `lo`: shape `(LEGS, K)`, any order, NaN where none).
pub fn measure(
    td: ArrayView2<'_, f64>,
    lo: ArrayView2<'_, f64>,
    t0: f64,
    t1: f64,
) -> WindowMeasures {
    let td: Vec<Vec<f64>> = td.outer_iter().map(|r| in_window(r, t0, t1)).collect();
    let lo: Vec<Vec<f64>> = lo.outer_iter().map(|r| in_window(r, t0, t1)).collect();
    let mut m = WindowMeasures {
        stride_period: [f64::NAN; LEGS],
        duty_factor: [f64::NAN; LEGS],
        phase_lag: [f64::NAN; LEGS],
        lock: [0.0; LEGS],
        n_touchdowns: [0; LEGS],
        pair_lag: [f64::NAN; 4],
        pair_lock: [0.0; 4],
    };
    for i in 0..LEGS {
        let (t, l) = (&td[i], &lo[i]);
        m.n_touchdowns[i] = t.len() as u64;
        if t.len() < 2 {
            continue;
        }
        let span = t[t.len() - 1] - t[0];
        m.stride_period[i] = span / (t.len() - 1) as f64;
        // Stance of each whole stride: touchdown to the next lift-off, or to
        // the next touchdown if the leg never lifted off in between.
        let mut stance = 0.0;
        for k in 0..t.len() - 1 {
            let next = l.partition_point(|&x| x <= t[k]);
            let lift = l.get(next).copied().unwrap_or(f64::INFINITY);
            stance += lift.min(t[k + 1]) - t[k];
        }
        m.duty_factor[i] = stance / span;
    }
    if td[0].len() >= 2 {
        m.phase_lag[0] = 0.0;
        m.lock[0] = 1.0;
        for i in 1..LEGS {
            if let Some(found) = lag_behind(&td[0], &td[i]) {
                (m.phase_lag[i], m.lock[i]) = found;
            }
        }
    }
    for (p, &(a, b)) in PAIRS.iter().enumerate() {
        if let Some(found) = lag_behind(&td[a], &td[b]) {
            (m.pair_lag[p], m.pair_lock[p]) = found;
        }
    }
    m
}

/// [`measure`] for every trajectory of a batch, in parallel: `td`, `lo` of
/// shape `(B, LEGS, K)`, windows `t0`, `t1` of length `B`.
#[derive(Clone, Debug)]
pub struct BatchMeasures {
    /// `(B, LEGS)` each.
    pub stride_period: Array2<f64>,
    /// See [`WindowMeasures::duty_factor`].
    pub duty_factor: Array2<f64>,
    /// See [`WindowMeasures::phase_lag`].
    pub phase_lag: Array2<f64>,
    /// See [`WindowMeasures::lock`].
    pub lock: Array2<f64>,
    /// See [`WindowMeasures::n_touchdowns`].
    pub n_touchdowns: Array2<u64>,
    /// `(B, 4)`: see [`WindowMeasures::pair_lag`].
    pub pair_lag: Array2<f64>,
    /// `(B, 4)`: see [`WindowMeasures::pair_lock`].
    pub pair_lock: Array2<f64>,
}

/// [`measure`] over a batch (rayon over trajectories).
pub fn measure_batch(
    td: ArrayView3<'_, f64>,
    lo: ArrayView3<'_, f64>,
    t0: ArrayView1<'_, f64>,
    t1: ArrayView1<'_, f64>,
) -> BatchMeasures {
    let b = td.shape()[0];
    let one = |j: usize| {
        measure(
            td.index_axis(Axis(0), j),
            lo.index_axis(Axis(0), j),
            t0[j],
            t1[j],
        )
    };
    // One trajectory on this thread (rayon's pool may be busy elsewhere).
    let rows: Vec<WindowMeasures> = if b == 1 {
        vec![one(0)]
    } else {
        (0..b).into_par_iter().map(one).collect()
    };
    let field = |f: &dyn Fn(&WindowMeasures) -> [f64; LEGS]| {
        Array2::from_shape_fn((b, LEGS), |(j, i)| f(&rows[j])[i])
    };
    BatchMeasures {
        stride_period: field(&|m| m.stride_period),
        duty_factor: field(&|m| m.duty_factor),
        phase_lag: field(&|m| m.phase_lag),
        lock: field(&|m| m.lock),
        n_touchdowns: Array2::from_shape_fn((b, LEGS), |(j, i)| rows[j].n_touchdowns[i]),
        pair_lag: field(&|m| m.pair_lag),
        pair_lock: field(&|m| m.pair_lock),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    fn legs(rows: [&[f64]; LEGS]) -> Array2<f64> {
        let k = rows.iter().map(|r| r.len()).max().unwrap_or(0);
        Array2::from_shape_fn((LEGS, k), |(i, j)| {
            rows[i].get(j).copied().unwrap_or(f64::NAN)
        })
    }

    #[test]
    fn a_regular_trot() {
        // Period 4, stance 2.4 of it (duty 0.6); RF and LH half a stride behind LF.
        let td0: Vec<f64> = (0..6).map(|k| 4.0 * k as f64).collect();
        let td1: Vec<f64> = td0.iter().map(|t| t + 2.0).collect();
        let lo0: Vec<f64> = td0.iter().map(|t| t + 2.4).collect();
        let lo1: Vec<f64> = td1.iter().map(|t| t + 2.4).collect();
        let td = legs([&td0, &td1, &td1, &td0]);
        let lo = legs([&lo0, &lo1, &lo1, &lo0]);
        let m = measure(td.view(), lo.view(), 0.0, 100.0);
        for i in 0..LEGS {
            assert!((m.stride_period[i] - 4.0).abs() < 1e-12);
            assert!(
                (m.duty_factor[i] - 0.6).abs() < 1e-12,
                "{:?}",
                m.duty_factor
            );
            assert!((m.lock[i] - 1.0).abs() < 1e-12);
        }
        assert_eq!(m.phase_lag[0], 0.0);
        assert!((m.phase_lag[1] - 0.5).abs() < 1e-12 && (m.phase_lag[2] - 0.5).abs() < 1e-12);
        assert!(m.phase_lag[3] < 1e-12 || m.phase_lag[3] > 1.0 - 1e-12);
        assert_eq!(m.n_touchdowns, [6; LEGS]);
    }

    #[test]
    fn a_walks_quarter_lags_and_a_jittered_lock() {
        // A lateral walk: RF a half, LH three quarters, RH a quarter of a
        // stride behind LF (lags that are neither 0 nor ½ need the sine part
        // of the circular mean).
        let lf: Vec<f64> = (0..9).map(|k| 2.0 * k as f64).collect();
        let shift = |x: f64| lf.iter().map(|t| t + 2.0 * x).collect::<Vec<f64>>();
        let (rf, lh, rh) = (shift(0.5), shift(0.75), shift(0.25));
        let lo: Vec<f64> = lf.iter().map(|t| t + 1.2).collect();
        let td = legs([&lf, &rf, &lh, &rh]);
        let los = legs([&lo, &lo, &lo, &lo]);
        let m = measure(td.view(), los.view(), 0.0, 30.0);
        for (i, want) in [0.0, 0.5, 0.75, 0.25].into_iter().enumerate() {
            assert!(
                (m.phase_lag[i] - want).abs() < 1e-12,
                "{i}: {:?}",
                m.phase_lag
            );
            assert!((m.lock[i] - 1.0).abs() < 1e-12);
        }
        // LH's touchdowns alternately 0.1 of a stride early and late: the
        // mean lag stays, the lock is cos(2π·0.1).
        // (eight of them, all inside LF strides: four early, four late)
        let jit: Vec<f64> = lh[..8]
            .iter()
            .enumerate()
            .map(|(k, t)| t + if k % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        let td = legs([&lf, &rf, &jit, &rh]);
        let m = measure(td.view(), los.view(), 0.0, 30.0);
        assert!((m.phase_lag[2] - 0.75).abs() < 1e-12, "{:?}", m.phase_lag);
        assert!(
            (m.lock[2] - (TAU * 0.1).cos()).abs() < 1e-12,
            "{:?}",
            m.lock
        );
    }

    #[test]
    fn window_and_missing_events() {
        let td = legs([&[1.0, 5.0, 9.0, f64::NAN], &[3.0], &[], &[2.0, 6.0]]);
        let lo = legs([&[3.0, 7.0], &[], &[], &[]]);
        let m = measure(td.view(), lo.view(), 0.0, 8.0);
        assert_eq!(m.n_touchdowns, [2, 1, 0, 2]);
        assert_eq!(m.stride_period[0], 4.0);
        assert!(m.stride_period[1].is_nan() && m.duty_factor[2].is_nan());
        // RH never lifts off: stance to the next touchdown, duty 1.
        assert_eq!(m.duty_factor[3], 1.0);
        // LH has no touchdown: no lag, no lock.
        assert!(m.phase_lag[2].is_nan() && m.lock[2] == 0.0);
        // RF at 3 in the LF stride 1..5: half a stride.
        assert!((m.phase_lag[1] - 0.5).abs() < 1e-12);
    }
}

//! The rare path's bookkeeping: half-cycles and stance bounds, the event rings,
//! and the window's mode statistics.

use super::*;

/// Whether a whole number (a half-cycle count) is odd: the phase is past π
/// in its cycle, i.e. in stance.
#[inline(always)]
pub(super) fn odd(h: f64) -> bool {
    (h * 0.5).floor() * 2.0 != h
}

/// The half-cycle a wrapped phase (in [0, 2π)) is in, as the bounds whose
/// crossing sends its lane down the rare path: `[0, π)` in swing, `[π, 2π)`
/// in stance. Forward past the upper bound is a touchdown or a lift-off when
/// the phase passes its highest half-cycle yet; any other crossing (a leg
/// that slides back, or comes forward again after it did) only changes
/// whether the leg is in stance.
#[inline(always)]
pub(super) fn bounds(y: f64) -> (f64, f64) {
    if y >= PI {
        (PI, TAU)
    } else {
        (0.0, PI)
    }
}

/// Per leg and lane, the bounds of [`bounds`].
pub(super) struct Bounds<const L: usize> {
    pub(super) low: [Lanes<L>; LEGS],
    pub(super) high: [Lanes<L>; LEGS],
}

impl<const L: usize> Bounds<L> {
    pub(super) fn set(&mut self, i: usize, l: usize, y: f64) {
        (self.low[i][l], self.high[i][l]) = bounds(y);
    }
}

/// Minimum, maximum and sum of squares of each body mode over the window.
pub(super) struct ModeStats<const L: usize> {
    pub(super) min: [Lanes<L>; MODES],
    pub(super) max: [Lanes<L>; MODES],
    pub(super) sq: [Lanes<L>; MODES],
    pub(super) samples: u64,
}

impl<const L: usize> ModeStats<L> {
    pub(super) fn new() -> Self {
        Self {
            min: [[f64::INFINITY; L]; MODES],
            max: [[f64::NEG_INFINITY; L]; MODES],
            sq: [[0.0; L]; MODES],
            samples: 0,
        }
    }

    /// Add the modes `mu` of lanes `at..at + V::W` (the caller counts samples).
    #[inline(always)]
    pub(super) fn add<V: Vector>(&mut self, at: usize, mu: &[V]) {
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

#[inline]
pub(super) fn push(
    buf: &mut ArrayViewMut3<f64>,
    l: usize,
    i: usize,
    cap: u64,
    count: &mut u64,
    t: f64,
) {
    if cap > 0 {
        buf[[l, i, (*count % cap) as usize]] = t;
    }
    *count += 1;
}

/// Rotate a ring buffer so that the oldest kept event comes first.
pub(super) fn rotate(buf: &mut ArrayViewMut3<f64>, l: usize, i: usize, count: u64) {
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

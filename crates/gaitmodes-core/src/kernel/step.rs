//! One step of a block: the lanes' parameters, the drift, the integrators, and
//! the tests that send lanes to the rare path.

use super::*;
use crate::integrate::{Node, StageDrift, Stages};
use crate::model::drift::{drift, VecParams};

/// Parameters of the lanes of a block.
pub(super) struct LaneParams<const L: usize> {
    pub(super) g: Lanes<L>,
    pub(super) gamma: [Lanes<L>; MODES],
    pub(super) k: [Lanes<L>; MODES],
    pub(super) n: [[Lanes<L>; MODES]; LEGS],
    pub(super) noise: Lanes<L>,
}

impl<const L: usize> LaneParams<L> {
    pub(super) fn gather(ps: &[&Params], dt: f64) -> Self {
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

impl<const L: usize> LaneParams<L> {
    /// The parameters of lanes `at..at + V::W`.
    #[inline(always)]
    pub(super) fn vector<V: Vector>(&self, at: usize) -> VecParams<V> {
        let zero = V::splat(0.0);
        let mut out = VecParams {
            g: V::load(&self.g[at..]),
            gamma: [zero; MODES],
            k: [zero; MODES],
            n: [[zero; MODES]; LEGS],
            noise: V::load(&self.noise[at..]),
        };
        for x in 0..MODES {
            out.gamma[x] = V::load(&self.gamma[x][at..]);
            out.k[x] = V::load(&self.k[x][at..]);
            for i in 0..LEGS {
                out.n[i][x] = V::load(&self.n[i][x][at..]);
            }
        }
        out
    }
}

/// The drift of one vector's lanes at a step's nodes (ω at the start, the
/// middle and the end), with the noise increment in Heun's predictor.
struct LaneDrift<'a, V> {
    p: &'a VecParams<V>,
    w: [V; 3],
    held: bool,
    dw: Option<[V; LEGS]>,
}

impl<V: Vector> StageDrift<[V; DIM]> for LaneDrift<'_, V> {
    #[inline(always)]
    fn at(&mut self, node: Node, s: &[V; DIM]) -> [V; DIM] {
        let w = match node {
            Node::Start => self.w[0],
            Node::Half => self.w[1],
            Node::End => self.w[2],
        };
        drift(self.p, w, s, self.held)
    }

    #[inline(always)]
    fn predict(&self, mut s: [V; DIM]) -> [V; DIM] {
        if let Some(dw) = self.dw {
            for i in 0..LEGS {
                s[i] = s[i] + dw[i];
            }
        }
        s
    }
}

/// The kernel's state of one vector's lanes steps through
/// [`crate::integrate::step`].
impl<V: Vector> Stages for [V; DIM] {
    #[inline(always)]
    fn axpy(&self, h: f64, k: &Self) -> Self {
        let mut out = *self;
        for j in 0..DIM {
            out[j] = V::splat(h).mul_add(k[j], self[j]);
        }
        out
    }

    #[inline(always)]
    fn twice_plus(&self, b: &Self) -> Self {
        let mut out = *self;
        for j in 0..DIM {
            out[j] = self[j].mul_add(V::splat(2.0), b[j]);
        }
        out
    }

    #[inline(always)]
    fn plus(&self, b: &Self) -> Self {
        let mut out = *self;
        for j in 0..DIM {
            out[j] = self[j] + b[j];
        }
        out
    }
}

/// Method codes for the const parameter of [`step`].
pub(super) const EULER: u8 = 0;
pub(super) const HEUN: u8 = 1;
pub(super) const RK4: u8 = 2;
/// Added to a method code: the body modes are held over the step.
pub(super) const HELD: u8 = 4;

/// Which lanes need attention after a step.
pub(super) struct Flags {
    /// Per leg, the lanes (bit `l` for lane `l`) that reached their threshold
    /// (a half-cycle level or 2π), went below 0 or are not finite: each has
    /// an event, a wrap or a failure due.
    pub(super) due: [u64; LEGS],
    /// Some lane's body modes are not finite.
    pub(super) bad: bool,
}

/// Where a step's noise comes from.
#[derive(Clone, Copy)]
pub(super) enum Noise<'a, const L: usize> {
    /// σ = 0 in every lane.
    Off,
    /// Standard normals computed ahead, per leg and lane.
    Given(&'a [Lanes<L>; LEGS]),
}

/// One step of every lane, one vector of `V::W` lanes at a time with its
/// state in registers: mode statistics (when `sample`), the noise, the
/// integrator `M`, the subnormal flush (when `flush`), and the tests that
/// send lanes to the rare path: non-finite state, or a phase at or above its
/// threshold `thr` or below 0. The phases before the step go to `old`; the
/// phases after it stay unwrapped in `y` (the rare path wraps them).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn step<V: Vector, const L: usize, const M: u8>(
    p: &LaneParams<L>,
    w: &[Lanes<L>; 3],
    dt: f64,
    noise: Noise<'_, L>,
    y: &mut State<L>,
    thr: &Bounds<L>,
    old: &mut [Lanes<L>; LEGS],
    modes: &mut ModeStats<L>,
    sample: bool,
    flush: bool,
) -> Flags {
    let mut due = [0u64; LEGS];
    let mut bad = false;
    let splat = V::splat;
    let held = M & HELD != 0;
    for at in (0..L).step_by(V::W) {
        let pv = p.vector::<V>(at);
        let mut s = [splat(0.0); DIM];
        for j in 0..DIM {
            s[j] = V::load(&y[j][at..]);
        }
        if sample {
            modes.add::<V>(at, &s[LEGS..LEGS + MODES]);
        }
        // σ = 0 skips the additions (x + 0 is not x for x = −0, so the
        // compiler could not drop them).
        let dw: Option<[V; LEGS]> = match noise {
            Noise::Off => None,
            Noise::Given(z) => Some([
                pv.noise * V::load(&z[0][at..]),
                pv.noise * V::load(&z[1][at..]),
                pv.noise * V::load(&z[2][at..]),
                pv.noise * V::load(&z[3][at..]),
            ]),
        };
        for i in 0..LEGS {
            s[i].store(&mut old[i][at..]);
        }
        let method = match M & !HELD {
            EULER => Method::Euler,
            HEUN => Method::Heun,
            _ => Method::Rk4,
        };
        let mut lanes = LaneDrift {
            p: &pv,
            w: [
                V::load(&w[0][at..]),
                V::load(&w[1][at..]),
                V::load(&w[2][at..]),
            ],
            held,
            dw,
        };
        s = crate::integrate::step(method, &s, dt, &mut lanes);
        if let Some(dw) = dw {
            for i in 0..LEGS {
                s[i] = s[i] + dw[i];
            }
        }
        if flush {
            for v in &mut s[LEGS..] {
                *v = V::select(v.abs().lt(splat(FLUSH_BELOW)), splat(0.0), *v);
            }
        }
        // A phase that is not finite is due (±∞ by the threshold tests, NaN
        // by `!(θ ≥ low)`), so only the body modes need this test (6 values,
        // not 10: 4 operations a vector fewer); the rare path catches the rest.
        let mut acc = s[LEGS];
        for v in &s[LEGS + 1..] {
            acc = acc + *v;
        }
        bad |= !V::all(acc.abs().lt(splat(f64::INFINITY)));
        for i in 0..LEGS {
            let (lo, hi) = (V::load(&thr.low[i][at..]), V::load(&thr.high[i][at..]));
            due[i] |= V::lanes(s[i].ge(hi) | s[i].nge(lo)) << at;
        }
        for j in 0..DIM {
            s[j].store(&mut y[j][at..]);
        }
    }
    Flags { due, bad }
}

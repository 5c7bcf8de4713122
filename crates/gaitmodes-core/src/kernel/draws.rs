//! The noise of a block's steps, drawn ahead of the steps that use it.

use super::*;

/// Steps of a block's normals drawn at once by [`BlockNoise`].
pub(super) const NOISE_AHEAD: usize = 8;

/// Standard normals of a block of trajectories, drawn [`NOISE_AHEAD`] steps
/// at a time in a loop of their own.
///
/// A draw is a long chain of dependent operations (ten Philox rounds, then
/// Box–Muller's logarithm with its division, and its square root) that does
/// not depend on the state. Drawn inside the step, it competed with the drift
/// for registers and for the out-of-order window; drawn apart, the noisy
/// block kernel ran 7–15 % faster (`benches/RESULTS.md`). The numbers are the
/// same.
pub(super) struct BlockNoise<const L: usize> {
    /// Per step ahead, per leg, per lane.
    pub(super) buf: [[Lanes<L>; LEGS]; NOISE_AHEAD],
    pub(super) first: u64,
}

impl<const L: usize> BlockNoise<L> {
    pub(super) fn new() -> Self {
        Self {
            buf: [[[0.0; L]; LEGS]; NOISE_AHEAD],
            first: u64::MAX,
        }
    }

    /// The normals of `step` for every lane, refilling every [`NOISE_AHEAD`] steps.
    #[inline(always)]
    pub(super) fn at<V: Vector>(
        &mut self,
        seed: u64,
        ids: &[u64; L],
        step: u64,
    ) -> &[Lanes<L>; LEGS] {
        let ahead = NOISE_AHEAD as u64;
        if self.first == u64::MAX || step < self.first || step >= self.first + ahead {
            self.first = step;
            for (k, out) in self.buf.iter_mut().enumerate() {
                let s = step.wrapping_add(k as u64);
                for at in (0..L).step_by(V::W) {
                    let lanes = <V::Bits as crate::simd::Bits>::load(&ids[at..]);
                    let z = crate::noise::normals::<V>(seed, lanes, s);
                    for i in 0..LEGS {
                        z[i].store(&mut out[i][at..]);
                    }
                }
            }
        }
        &self.buf[(step - self.first) as usize]
    }
}

/// Standard normals of one trajectory for `N::W` steps at a time, computed
/// with the steps in the lanes of `N` (a single trajectory's step has too
/// little work to fill a vector on its own).
pub(super) struct NoiseAhead<N: Vector> {
    pub(super) buf: [[f64; 64]; LEGS],
    pub(super) first: u64,
    pub(super) _v: std::marker::PhantomData<N>,
}

impl<N: Vector> NoiseAhead<N> {
    pub(super) fn new() -> Self {
        assert!(N::W <= 64);
        Self {
            buf: [[0.0; 64]; LEGS],
            first: u64::MAX,
            _v: std::marker::PhantomData,
        }
    }

    /// The normals of `step` for trajectory `id`, refilling every `N::W` steps.
    #[inline(always)]
    pub(super) fn at(&mut self, seed: u64, id: u64, step: u64) -> [f64; LEGS] {
        let w = N::W as u64;
        if self.first == u64::MAX || step < self.first || step >= self.first + w {
            self.first = step;
            let (mut lo, mut hi) = ([0u64; 64], [0u64; 64]);
            for k in 0..N::W {
                let s = step.wrapping_add(k as u64);
                (lo[k], hi[k]) = (s & 0xffff_ffff, s >> 32);
            }
            let load = <N::Bits as crate::simd::Bits>::load;
            let z = crate::noise::normals_at::<N>(
                seed,
                <N::Bits as crate::simd::Bits>::splat(id),
                load(&lo),
                load(&hi),
            );
            for i in 0..LEGS {
                z[i].store(&mut self.buf[i]);
            }
        }
        let k = (step - self.first) as usize;
        [
            self.buf[0][k],
            self.buf[1][k],
            self.buf[2][k],
            self.buf[3][k],
        ]
    }
}

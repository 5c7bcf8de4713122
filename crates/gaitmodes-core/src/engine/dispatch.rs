//! The instruction set a run is compiled for, and the chunks of trajectories
//! each block of lanes runs.

use super::*;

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

pub(super) type TrajFn<'f, 'a> =
    dyn Fn(usize) -> (&'a Params, &'a Schedule, Carry, u32) + Sync + 'f;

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

    pub(super) fn best() -> Self {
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

    pub(super) fn run(self, chunk: Chunk<'_, '_, '_>, cfg: &RunConfig, from: From) -> Vec<Summary> {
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
pub(super) struct Chunk<'v, 'f, 'a> {
    pub(super) j0: usize,
    pub(super) traj: &'f TrajFn<'f, 'a>,
    pub(super) rec: ArrayViewMut3<'v, f64>,
    pub(super) td: ArrayViewMut3<'v, f64>,
    pub(super) lo: ArrayViewMut3<'v, f64>,
}

/// A chunk of trajectories: one full block of `L` lanes, or single lanes for a
/// short last chunk (a trajectory's bits do not depend on its block).
#[inline(always)]
pub(super) fn run_chunk<V: Vector, const L: usize>(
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

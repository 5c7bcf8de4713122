//! Counter-based random numbers: Philox4x32-10 (Salmon et al., SC'11).
//!
//! Every random number of a run is a pure function of
//! `(seed, trajectory id, step)`. No generator state is carried between steps
//! or shared between threads, so a trajectory's numbers are bit-identical
//! whatever the thread count, the batch split or the machine.
//!
//! Counter layout (four 32-bit words): `[step_lo, step_hi, trajectory, sub]`;
//! key: `[seed_lo, seed_hi]`. The noise of a step uses `sub = 0`; the step
//! `u64::MAX` is reserved for drawing initial phases (`sub` 0 and 1).

use std::f64::consts::TAU;

use crate::simd::{Bits, Vector};

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;
const LOW: u64 = 0xffff_ffff;

/// Step index reserved for the initial-phase draw.
pub const INIT_STEP: u64 = u64::MAX;

/// One Philox4x32 block with 10 rounds.
///
/// ```
/// use gaitmodes_core::noise::philox4x32_10;
/// // Random123 known-answer vector (all zeros).
/// assert_eq!(philox4x32_10([0; 4], [0; 2]), [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]);
/// ```
#[inline]
pub fn philox4x32_10(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    philox::<u64>(ctr.map(u64::from), key).map(|w| w as u32)
}

/// Philox4x32-10 on `W` counters at once (one per lane, same key), each
/// 32-bit word held in a 64-bit lane with its high half zero, so that the
/// multiplies are 32×32→64-bit lane multiplies on every instruction set.
///
/// Between rounds the high halves of the lanes carry junk: the multiplies
/// read only the low 32 bits and xor never moves bits down, so the words are
/// masked once, at the end.
#[inline(always)]
pub fn philox<B: Bits>(ctr: [B; 4], key: [u32; 2]) -> [B; 4] {
    let (m0, m1) = (B::splat(M0 as u64), B::splat(M1 as u64));
    let mut c = ctr;
    let (mut k0, mut k1) = (key[0], key[1]);
    for round in 0..10 {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let p0 = c[0].mul32(m0);
        let p1 = c[2].mul32(m1);
        c = [
            p1.shr::<32>() ^ c[1] ^ B::splat(k0 as u64),
            p1,
            p0.shr::<32>() ^ c[3] ^ B::splat(k1 as u64),
            p0,
        ];
    }
    let low = B::splat(LOW);
    [c[0] & low, c[1] & low, c[2] & low, c[3] & low]
}

/// A uniform in `[0, 1)` with 52 random bits from two 32-bit words, built from
/// the bits of a double in [1, 2) (no integer-to-float conversion).
#[inline(always)]
pub fn unit_f64(hi: u32, lo: u32) -> f64 {
    let bits = (((hi as u64) << 32) | lo as u64) >> 12;
    f64::from_bits(0x3ff0_0000_0000_0000 | bits) - 1.0
}

/// `1 + j / 2³²` for the 32-bit word `j` of each lane: a double in [1, 2).
#[inline(always)]
fn one_plus<V: Vector>(w: V::Bits) -> V {
    V::from_bits(w.shl::<20>() | <V::Bits as Bits>::splat(0x3ff0_0000_0000_0000))
}

/// A uniform in `[0, 1)` on the grid `j / 2³²` from one 32-bit word per lane.
#[inline(always)]
fn unit32<V: Vector>(w: V::Bits) -> V {
    one_plus::<V>(w) - V::splat(1.0)
}

/// `1 − unit32(w)`, a uniform in `(0, 1]`: `2 − (1 + j/2³²)` is exact, as is
/// `1 − j/2³²`, so this is the same number in one operation fewer.
#[inline(always)]
fn one_minus_unit32<V: Vector>(w: V::Bits) -> V {
    V::splat(2.0) - one_plus::<V>(w)
}

/// Four standard normals per lane for `(seed, trajectory, step)`, one per leg.
///
/// One Philox block (sub-counter 0) gives four 32-bit uniforms `U_0..U_3`;
/// Box–Muller turns `(1 − U_0, U_1)` into the normals of legs 0 and 1 and
/// `(1 − U_2, U_3)` into those of legs 2 and 3:
/// `√(−2 ln u)·(cos 2πv, sin 2πv)`. With 32-bit uniforms `|z| ≤ 6.66`
/// (the tail beyond has probability 3·10⁻¹¹).
#[inline(always)]
pub fn normals<V: Vector>(seed: u64, traj: V::Bits, step: u64) -> [V; 4] {
    let splat = <V::Bits as Bits>::splat;
    normals_at::<V>(seed, traj, splat(step & LOW), splat(step >> 32))
}

/// [`normals`] with a step counter per lane (low and high 32-bit words), so
/// that one vector can hold the noise of several steps of one trajectory.
#[inline(always)]
pub fn normals_at<V: Vector>(seed: u64, traj: V::Bits, lo: V::Bits, hi: V::Bits) -> [V; 4] {
    let key = [seed as u32, (seed >> 32) as u32];
    let w = philox::<V::Bits>([lo, hi, traj, <V::Bits as Bits>::splat(0)], key);
    let (z0, z1) = box_muller::<V>(w[0], w[1]);
    let (z2, z3) = box_muller::<V>(w[2], w[3]);
    [z0, z1, z2, z3]
}

/// Two standard normals from two 32-bit words per lane.
#[inline(always)]
fn box_muller<V: Vector>(a: V::Bits, b: V::Bits) -> (V, V) {
    let u = one_minus_unit32::<V>(a);
    let v = unit32::<V>(b);
    let r = (crate::vmath::ln(u) * V::splat(-2.0)).sqrt();
    let (s, c) = crate::vmath::sin_cos_turns(v);
    (r * c, r * s)
}

/// Four independent standard normals for `(seed, trajectory, step)`, one per leg.
#[inline]
pub fn normals4(seed: u64, traj: u32, step: u64) -> [f64; 4] {
    normals::<f64>(seed, traj as u64, step)
}

/// Four initial phases, uniform in `[0, 2π)`, for `(seed, trajectory)`.
pub fn initial_phases(seed: u64, traj: u32) -> [f64; 4] {
    let key = [seed as u32, (seed >> 32) as u32];
    let ctr = |sub| [INIT_STEP as u32, (INIT_STEP >> 32) as u32, traj, sub];
    let w0 = philox4x32_10(ctr(0), key);
    let w1 = philox4x32_10(ctr(1), key);
    [
        TAU * unit_f64(w0[0], w0[1]),
        TAU * unit_f64(w0[2], w0[3]),
        TAU * unit_f64(w1[0], w1[1]),
        TAU * unit_f64(w1[2], w1[3]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_minus_unit_is_exact() {
        let mut w = 0x2545_f491u64;
        for j in 0..100_000u64 {
            w = w.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let x = if j < 64 {
                (1u64 << 32) - 1 - j
            } else {
                w >> 32
            };
            let want = 1.0 - unit32::<f64>(x);
            assert_eq!(one_minus_unit32::<f64>(x).to_bits(), want.to_bits(), "{x}");
            assert_eq!(want, 1.0 - x as f64 / 4_294_967_296.0);
        }
    }

    #[test]
    fn random123_known_answers() {
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn normals_have_unit_moments() {
        let n = 200_000u64;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for step in 0..n / 4 {
            for z in normals4(7, 3, step) {
                s1 += z;
                s2 += z * z;
                s4 += z * z * z * z;
            }
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf;
        let kurt = s4 / nf;
        // Standard errors: mean 1/sqrt(n) = 0.0022, var sqrt(2/n) = 0.0032, 4th moment sqrt(96/n) = 0.022.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "var {var}");
        assert!((kurt - 3.0).abs() < 0.1, "4th moment {kurt}");
    }

    #[test]
    fn streams_differ_by_trajectory_step_and_seed() {
        let a = normals4(1, 0, 0);
        assert_ne!(a, normals4(1, 1, 0));
        assert_ne!(a, normals4(1, 0, 1));
        assert_ne!(a, normals4(2, 0, 0));
        assert_eq!(a, normals4(1, 0, 0));
    }

    #[test]
    fn initial_phases_in_range() {
        for t in 0..1000 {
            for p in initial_phases(5, t) {
                assert!((0.0..TAU).contains(&p));
            }
        }
    }
}

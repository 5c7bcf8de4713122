//! Counter-based random numbers: Philox4x32-10 (Salmon et al., SC'11).
//!
//! Every random number of a run is a pure function of
//! `(seed, trajectory id, step, sub-block)`. No generator state is carried
//! between steps or shared between threads, so a trajectory's numbers are
//! bit-identical whatever the thread count, the batch split or the machine.
//!
//! Counter layout (four 32-bit words): `[step_lo, step_hi, trajectory, block]`;
//! key: `[seed_lo, seed_hi]`. The step `u64::MAX` is reserved for drawing
//! initial phases.

use std::f64::consts::TAU;

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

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
    let out = philox_lanes::<1>([[ctr[0]], [ctr[1]], [ctr[2]], [ctr[3]]], key);
    [out[0][0], out[1][0], out[2][0], out[3][0]]
}

/// Philox4x32-10 on `L` counters at once (one per lane, same key).
#[inline(always)]
pub fn philox_lanes<const L: usize>(ctr: [[u32; L]; 4], key: [u32; 2]) -> [[u32; L]; 4] {
    let mut c = [[0u64; L]; 4];
    for w in 0..4 {
        for l in 0..L {
            c[w][l] = ctr[w][l] as u64;
        }
    }
    let out = philox_words(c, key);
    std::array::from_fn(|w| std::array::from_fn(|l| out[w][l] as u32))
}

/// Philox4x32-10 with each 32-bit word held in a 64-bit lane (high half zero),
/// so that the multiplies and xors vectorise without narrowing and widening.
#[inline(always)]
fn philox_words<const L: usize>(ctr: [[u64; L]; 4], key: [u32; 2]) -> [[u64; L]; 4] {
    const LOW: u64 = 0xffff_ffff;
    let mut c = ctr;
    let (mut k0, mut k1) = (key[0], key[1]);
    for round in 0..10 {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let (kk0, kk1) = (k0 as u64, k1 as u64);
        for l in 0..L {
            let p0 = (M0 as u64) * c[0][l];
            let p1 = (M1 as u64) * c[2][l];
            let (c1, c3) = (c[1][l], c[3][l]);
            c[0][l] = (p1 >> 32) ^ c1 ^ kk0;
            c[1][l] = p1 & LOW;
            c[2][l] = (p0 >> 32) ^ c3 ^ kk1;
            c[3][l] = p0 & LOW;
        }
    }
    c
}

/// A uniform in `[0, 1)` from two 32-bit words held in 64-bit lanes.
#[inline(always)]
fn unit_words(hi: u64, lo: u64) -> f64 {
    f64::from_bits(0x3ff0_0000_0000_0000 | (((hi << 32) | lo) >> 12)) - 1.0
}

/// A uniform in `[0, 1)` with 52 random bits from two 32-bit words, built from
/// the bits of a double in [1, 2) (no integer-to-float conversion, so it
/// vectorises on every instruction set).
#[inline(always)]
pub fn unit_f64(hi: u32, lo: u32) -> f64 {
    let bits = (((hi as u64) << 32) | lo as u64) >> 12;
    f64::from_bits(0x3ff0_0000_0000_0000 | bits) - 1.0
}

/// Four standard normals per lane for `(seed, trajectory, step)`, one per leg.
///
/// Box–Muller on two Philox blocks (sub-counters 0 and 1): block words
/// `(w0, w1)` give `u1 = 1 - U`, `(w2, w3)` give `u2`, and the pair
/// `√(−2 ln u1)·(cos 2πu2, sin 2πu2)` feeds legs (0, 1) from block 0 and
/// legs (2, 3) from block 1.
#[inline(always)]
pub fn normals_lanes<const L: usize>(seed: u64, trajs: &[u32; L], step: u64) -> [[f64; L]; 4] {
    let key = [seed as u32, (seed >> 32) as u32];
    let mut out = [[0.0; L]; 4];
    let traj: [u64; L] = std::array::from_fn(|l| trajs[l] as u64);
    for sub in 0..2u64 {
        let w = philox_words::<L>(
            [[step & 0xffff_ffff; L], [step >> 32; L], traj, [sub; L]],
            key,
        );
        for l in 0..L {
            let u1 = 1.0 - unit_words(w[0][l], w[1][l]);
            let u2 = unit_words(w[2][l], w[3][l]);
            let r = (-2.0 * crate::vmath::ln(u1)).sqrt();
            let (s, c) = crate::vmath::sin_cos(TAU * u2);
            out[2 * sub as usize][l] = r * c;
            out[2 * sub as usize + 1][l] = r * s;
        }
    }
    out
}

/// Four independent standard normals for `(seed, trajectory, step)`, one per leg.
#[inline]
pub fn normals4(seed: u64, traj: u32, step: u64) -> [f64; 4] {
    let z = normals_lanes::<1>(seed, &[traj], step);
    [z[0][0], z[1][0], z[2][0], z[3][0]]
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

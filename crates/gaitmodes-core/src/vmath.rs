//! Branch-free `sin_cos` and `ln` on any [`Vector`] (plain `f64` included).
//!
//! Written with exact IEEE operations and fused multiply-adds only (no lookup
//! tables, no branches), so every lane of every implementation gives the
//! same bits. Accuracy is within a few ulp of libm over the ranges the kernel
//! uses (tested below).

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, LN_2};

use crate::simd::{Bits, Vector};

// π/2 in two parts for Cody–Waite reduction: the f64 π/2 and the part
// beyond it. Inside a fused multiply-add `x − k·FRAC_PI_2` is exact (it is a
// multiple of 2⁻⁵³ below 1 in magnitude, so representable), and the one
// rounding is in `− k·PI_2_LO`: the same bits as the classic three-part split
// with a 32-bit first part (checked in the tests), one operation fewer.
const PI_2_LO: f64 = 6.123_233_995_736_766e-17;

// Near-minimax coefficients of S and C (highest degree first), from
// `tools/fit_sincos.py`: sin r = r + r·z·S(z), cos r = 1 − z/2 + z²·C(z),
// z = r², |r| ≤ π/4.
// Worst absolute error of the fit: 4.03e-17
const SIN: [f64; 6] = [
    1.587996130715031e-10,
    -2.505043081313177e-08,
    2.755731128735824e-06,
    -0.00019841269821581174,
    0.008333333333309594,
    -0.16666666666666557,
];
// Worst absolute error of the fit: 7.13e-17
const COS: [f64; 6] = [
    -1.1363722066209877e-11,
    2.08758030663761e-09,
    -2.7557314940178067e-07,
    2.4801587291447565e-05,
    -0.0013888888888878015,
    0.0416666666666665,
];

/// 1.5·2⁵²: adding it rounds a double of magnitude below 2⁵¹ to an integer
/// and leaves that integer (mod 2⁵²) in the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// `a·b + c` for splatted constants `b`, `c`.
#[inline(always)]
fn fma<V: Vector>(a: V, b: f64, c: f64) -> V {
    a.mul_add(V::splat(b), V::splat(c))
}

/// Horner's scheme on splatted coefficients, highest degree first.
#[inline(always)]
fn horner<V: Vector, const N: usize>(z: V, coef: &[f64; N]) -> V {
    let mut p = V::splat(coef[0]);
    for &c in &coef[1..] {
        p = p.mul_add(z, V::splat(c));
    }
    p
}

/// `(sin x, cos x)`, accurate for |x| up to about 10⁵.
///
/// ```
/// let (s, c) = gaitmodes_core::vmath::sin_cos(1.0);
/// assert!((s - 1f64.sin()).abs() < 1e-15 && (c - 1f64.cos()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn sin_cos<V: Vector>(x: V) -> (V, V) {
    // q = x·2/π rounded to an integer, in the low bits of `t`.
    let t = fma(x, FRAC_2_PI, ROUND);
    let k = t - V::splat(ROUND);
    let r = (-k).mul_add(V::splat(FRAC_PI_2), x);
    let r = (-k).mul_add(V::splat(PI_2_LO), r);
    quadrant(r, t)
}

/// `(sin 2πv, cos 2πv)` for `v` in [0, 1) on a grid no finer than 2⁻⁵⁰
/// (uniform random numbers): the reduction to a quadrant is exact.
#[inline(always)]
pub fn sin_cos_turns<V: Vector>(v: V) -> (V, V) {
    let t = fma(v, 4.0, ROUND);
    let k = t - V::splat(ROUND);
    let f = v.mul_add(V::splat(4.0), -k);
    quadrant(f * V::splat(FRAC_PI_2), t)
}

/// `(sin, cos)` of `r + q·π/2` for |r| ≤ π/4, `q` in the low bits of `t`.
#[inline(always)]
fn quadrant<V: Vector>(r: V, t: V) -> (V, V) {
    let z = r * r;
    let sr = (r * z).mul_add(horner(z, &SIN), r);
    let cr = (z * z).mul_add(horner(z, &COS), fma(z, -0.5, 1.0));
    // Bit 0 of q swaps sin and cos; bit 1 flips the sign of sin; bit 0 xor
    // bit 1 flips the sign of cos.
    let q = t.to_bits();
    let bit0 = q.shl::<63>();
    let bits10 = q.shl::<62>();
    let sign = <V::Bits as Bits>::splat(1 << 63);
    let swap = V::sign_mask(V::from_bits(bit0));
    let s = V::select(swap, cr, sr);
    let c = V::select(swap, sr, cr);
    let s = V::from_bits(s.to_bits() ^ (bits10 & sign));
    let c = V::from_bits(c.to_bits() ^ ((bits10 ^ bit0) & sign));
    (s, c)
}

// ln 2 in two parts: LN2_HI keeps 32 significant bits, LN2_LO the rest,
// including the part of ln 2 beyond the f64 constant.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = (LN_2 - LN2_HI) + 2.319_046_813_846_299_6e-17;

/// `1/23, 1/21, …, 1/3`: the series of atanh(s)/s − 1 in s², highest first.
const ATANH: [f64; 11] = {
    let mut c = [0.0; 11];
    let mut j = 0;
    while j < 11 {
        c[j] = 1.0 / (23 - 2 * j) as f64;
        j += 1;
    }
    c
};

/// Natural logarithm of a positive, finite, normal `x`.
///
/// ```
/// assert!((gaitmodes_core::vmath::ln(0.3) - 0.3f64.ln()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn ln<V: Vector>(x: V) -> V {
    const MANTISSA: u64 = 0x000f_ffff_ffff_ffff;
    const ONE: u64 = 0x3ff0_0000_0000_0000;
    // 2^52 + the biased exponent, read as a double, minus 2^52 + 1023: the
    // exponent as an exact f64 without an integer conversion.
    const TWO52: u64 = 0x4330_0000_0000_0000;
    let bits = x.to_bits();
    let biased = V::from_bits(bits.shr::<52>() | <V::Bits as Bits>::splat(TWO52));
    let e = biased - V::splat((1u64 << 52) as f64 + 1023.0);
    let m =
        V::from_bits((bits & <V::Bits as Bits>::splat(MANTISSA)) | <V::Bits as Bits>::splat(ONE));
    // Centre the mantissa on 1: m in [√½, √2).
    let big = V::ge(m, V::splat(std::f64::consts::SQRT_2));
    let m = V::select(big, m * V::splat(0.5), m);
    let e = V::select(big, e + V::splat(1.0), e);
    // ln m = 2 atanh s, s = (m − 1)/(m + 1), |s| ≤ 0.1716: odd series to s^23.
    let s = (m - V::splat(1.0)) / (m + V::splat(1.0));
    let z = s * s;
    let p = horner(z, &ATANH);
    let s2 = s + s;
    let lnm = (s2 * z).mul_add(p, s2);
    e.mul_add(V::splat(LN2_HI), e.mul_add(V::splat(LN2_LO), lnm))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reduction of [`sin_cos`] against the classic three-part one.
    fn reduce3(x: f64) -> (f64, f64) {
        let p1 = f64::from_bits(FRAC_PI_2.to_bits() & !((1u64 << 21) - 1));
        let p2 = FRAC_PI_2 - p1;
        let t = x.mul_add(FRAC_2_PI, ROUND);
        let k = t - ROUND;
        let r = (-k).mul_add(p1, x);
        let r = (-k).mul_add(p2, r);
        ((-k).mul_add(PI_2_LO, r), t)
    }

    #[test]
    fn two_part_reduction_gives_the_three_part_bits() {
        let check = |x: f64| {
            let (r, t) = reduce3(x);
            let (s, c) = quadrant(r, t);
            let (s2, c2) = sin_cos(x);
            assert!(
                s.to_bits() == s2.to_bits() && c.to_bits() == c2.to_bits(),
                "x = {x:e}"
            );
        };
        let mut u = 0x1234_5678u64;
        for j in 0..400_000u64 {
            u = u
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let f = (u >> 11) as f64 / (1u64 << 53) as f64;
            check(match j % 4 {
                0 => f * std::f64::consts::TAU,
                1 => (f - 0.5) * 40.0,
                2 => (f - 0.5) * 2e5,
                // Any magnitude up to 10⁵, subnormals included.
                _ => f64::from_bits((u >> 2) & 0x7fff_ffff_ffff_ffff).min(1e5),
            });
        }
        // A few ulp either side of the multiples of π/4 (quadrant edges).
        for k in 1..=2000u64 {
            let x = (k as f64 * std::f64::consts::FRAC_PI_4).to_bits();
            for d in 0..4u64 {
                for y in [f64::from_bits(x + d), f64::from_bits(x - d)] {
                    check(y);
                    check(-y);
                }
            }
        }
    }

    #[test]
    fn split_constants() {
        assert!(LN2_HI.to_bits() & ((1 << 21) - 1) == 0);
        assert_eq!(LN2_HI + LN2_LO, LN_2);
    }

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f64;
        let n = 400_000;
        for j in 0..=n {
            let x = -20.0 + 40.0 * j as f64 / n as f64;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst error {worst:e}");
        // Exact multiples of π/2 land on the right quadrant.
        for k in -8..=8 {
            let x = k as f64 * FRAC_PI_2;
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() < 1e-15 && (c - x.cos()).abs() < 1e-15,
                "{k}"
            );
        }
    }

    #[test]
    fn sin_cos_turns_matches_libm() {
        // The uniforms of the noise: multiples of 2^-32 in [0, 1).
        let mut worst = 0.0f64;
        let mut u = 0x1234_5678u64;
        for j in 0..200_000u64 {
            u = u
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let w = if j < 64 { j << 26 } else { u >> 32 };
            let v = w as f64 / 4_294_967_296.0;
            let (s, c) = sin_cos_turns(v);
            // libm at the rounded argument x, corrected to first order by what
            // 2πv − x is: the product's rounding error and the part of 2π
            // beyond the f64 constant (2.449·10⁻¹⁶).
            let x = std::f64::consts::TAU * v;
            let delta = std::f64::consts::TAU.mul_add(v, -x) + 2.449_293_598_294_706_4e-16 * v;
            let (sx, cx) = x.sin_cos();
            let (s1, c1) = (delta.mul_add(cx, sx), (-delta).mul_add(sx, cx));
            worst = worst.max((s - s1).abs()).max((c - c1).abs());
        }
        assert!(worst < 4e-16, "worst error {worst:e}");
    }

    #[test]
    fn ln_matches_libm() {
        let mut worst = 0.0f64;
        let mut x = 1e-300f64;
        while x < 1e300 {
            let rel = (ln(x) - x.ln()).abs() / x.ln().abs().max(1.0);
            worst = worst.max(rel);
            x *= 1.000_37;
        }
        for j in 1..100_000 {
            let x = j as f64 / 100_000.0;
            worst = worst.max((ln(x) - x.ln()).abs() / x.ln().abs().max(1.0));
        }
        assert!(worst < 4e-16, "worst relative error {worst:e}");
    }
}

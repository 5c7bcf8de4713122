//! Branch-free `sin_cos` and `ln` on any [`Vector`] (plain `f64` included).
//!
//! Written with exact IEEE operations and fused multiply-adds only (no lookup
//! tables, no branches), so every lane of every implementation gives the
//! same bits. Accuracy is within a few ulp of libm over the ranges the kernel
//! uses (tested below).

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, LN_2};

use crate::simd::{Bits, Vector};

// π/2 in three parts for Cody–Waite reduction (the products k·P are exact
// inside the fused multiply-adds): P1 keeps 32 significant bits, P2 is the
// rest of the f64 π/2, P3 the part beyond it.
const P1: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1u64 << 21) - 1));
const P2: f64 = FRAC_PI_2 - P1;
const P3: f64 = 6.123_233_995_736_766e-17;

/// Taylor coefficients 1/n! (exact to f64 rounding), used by Horner in r².
const fn inv_fact(n: u32) -> f64 {
    let mut f = 1.0;
    let mut k = 2;
    while k <= n {
        f *= k as f64;
        k += 1;
    }
    1.0 / f
}

/// `a·b + c` for splatted constants `b`, `c`.
#[inline(always)]
fn fma<V: Vector>(a: V, b: f64, c: f64) -> V {
    a.mul_add(V::splat(b), V::splat(c))
}

/// `(sin x, cos x)`, accurate for |x| up to about 10⁵.
///
/// ```
/// let (s, c) = gaitmodes_core::vmath::sin_cos(1.0);
/// assert!((s - 1f64.sin()).abs() < 1e-15 && (c - 1f64.cos()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn sin_cos<V: Vector>(x: V) -> (V, V) {
    let k = fma(x, FRAC_2_PI, 0.5).floor();
    let r = (-k).mul_add(V::splat(P1), x);
    let r = (-k).mul_add(V::splat(P2), r);
    let r = (-k).mul_add(V::splat(P3), r);
    let z = r * r;
    // |r| ≤ π/4: terms to r^17 (sin) and r^18 (cos) leave < 1e-19.
    let ps = fma(z, inv_fact(17), -inv_fact(15));
    let ps = ps.mul_add(z, V::splat(inv_fact(13)));
    let ps = ps.mul_add(z, V::splat(-inv_fact(11)));
    let ps = ps.mul_add(z, V::splat(inv_fact(9)));
    let ps = ps.mul_add(z, V::splat(-inv_fact(7)));
    let ps = ps.mul_add(z, V::splat(inv_fact(5)));
    let ps = ps.mul_add(z, V::splat(-inv_fact(3)));
    let sr = (r * z).mul_add(ps, r);
    let pc = fma(z, -inv_fact(18), inv_fact(16));
    let pc = pc.mul_add(z, V::splat(-inv_fact(14)));
    let pc = pc.mul_add(z, V::splat(inv_fact(12)));
    let pc = pc.mul_add(z, V::splat(-inv_fact(10)));
    let pc = pc.mul_add(z, V::splat(inv_fact(8)));
    let pc = pc.mul_add(z, V::splat(-inv_fact(6)));
    let pc = pc.mul_add(z, V::splat(inv_fact(4)));
    let cr = (z * z).mul_add(pc, fma(z, -0.5, 1.0));
    // Quadrant q = k mod 4, kept in floating point so it vectorises everywhere.
    let q = (-(k * V::splat(0.25)).floor()).mul_add(V::splat(4.0), k);
    let (q1, q2, q3) = (
        q.eq(V::splat(1.0)),
        q.eq(V::splat(2.0)),
        q.eq(V::splat(3.0)),
    );
    let swap = q1 | q3;
    let s = V::select(swap, cr, sr);
    let c = V::select(swap, sr, cr);
    let s = V::select(q2 | q3, -s, s);
    let c = V::select(q1 | q2, -c, c);
    (s, c)
}

// ln 2 in two parts: LN2_HI keeps 32 significant bits, LN2_LO the rest,
// including the part of ln 2 beyond the f64 constant.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = (LN_2 - LN2_HI) + 2.319_046_813_846_299_6e-17;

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
    let mut p = fma(z, 1.0 / 23.0, 1.0 / 21.0);
    for c in [19.0, 17.0, 15.0, 13.0, 11.0, 9.0, 7.0, 5.0, 3.0] {
        p = p.mul_add(z, V::splat(1.0 / c));
    }
    let s2 = s + s;
    let lnm = (s2 * z).mul_add(p, s2);
    e.mul_add(V::splat(LN2_HI), e.mul_add(V::splat(LN2_LO), lnm))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_constants() {
        assert!((P1 + P2 - FRAC_PI_2).abs() == 0.0);
        assert!(P1.to_bits() & ((1 << 21) - 1) == 0);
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

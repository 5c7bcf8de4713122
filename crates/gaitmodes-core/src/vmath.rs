//! Branch-free `sin_cos` and `ln` for the lane loops of the kernel.
//!
//! Written with plain IEEE operations (no fused multiply-add, no lookup
//! tables, no branches), so that LLVM vectorises them across lanes and every
//! instruction set gives the same bits. Accuracy is within a few ulp of libm
//! over the ranges the kernel uses (tested below).

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, LN_2};

// π/2 split for Cody–Waite reduction: P1 keeps 32 significant bits, so k·P1 is
// exact for |k| < 2^21; P2 is the rest of the f64 π/2, P3 the part beyond it.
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

/// `(sin x, cos x)`, accurate for |x| up to about 10⁵.
///
/// ```
/// let (s, c) = gaitmodes_core::vmath::sin_cos(1.0);
/// assert!((s - 1f64.sin()).abs() < 1e-15 && (c - 1f64.cos()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = (x * FRAC_2_PI + 0.5).floor();
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    // |r| ≤ π/4: terms to r^17 (sin) and r^18 (cos) leave < 1e-19.
    let ps = inv_fact(17);
    let ps = ps * z - inv_fact(15);
    let ps = ps * z + inv_fact(13);
    let ps = ps * z - inv_fact(11);
    let ps = ps * z + inv_fact(9);
    let ps = ps * z - inv_fact(7);
    let ps = ps * z + inv_fact(5);
    let ps = ps * z - inv_fact(3);
    let sr = r + r * z * ps;
    let pc = -inv_fact(18);
    let pc = pc * z + inv_fact(16);
    let pc = pc * z - inv_fact(14);
    let pc = pc * z + inv_fact(12);
    let pc = pc * z - inv_fact(10);
    let pc = pc * z + inv_fact(8);
    let pc = pc * z - inv_fact(6);
    let pc = pc * z + inv_fact(4);
    let cr = 1.0 - 0.5 * z + z * z * pc;
    // Quadrant q = k mod 4, kept in floating point so it vectorises everywhere.
    let q = k - 4.0 * (k * 0.25).floor();
    let swap = q == 1.0 || q == 3.0;
    let (s, c) = if swap { (cr, sr) } else { (sr, cr) };
    let s = if q >= 2.0 { -s } else { s };
    let c = if q == 1.0 || q == 2.0 { -c } else { c };
    (s, c)
}

// ln 2 split: LN2_HI keeps 32 significant bits (e·LN2_HI is exact), LN2_LO the
// rest, including the part of ln 2 beyond the f64 constant.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = (LN_2 - LN2_HI) + 2.319_046_813_846_299_6e-17;

/// Natural logarithm of a positive, finite, normal `x`.
///
/// ```
/// assert!((gaitmodes_core::vmath::ln(0.3) - 0.3f64.ln()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let mut e = exp as f64;
    // Centre the mantissa on 1: m in [√½, √2).
    let big = m > std::f64::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e = if big { e + 1.0 } else { e };
    // ln m = 2 atanh s, s = (m − 1)/(m + 1), |s| ≤ 0.1716: odd series to s^23.
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let mut p = 1.0 / 23.0;
    p = p * z + 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z + 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z + 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z + 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z + 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    let lnm = 2.0 * s + 2.0 * s * z * p;
    e * LN2_HI + (lnm + e * LN2_LO)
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

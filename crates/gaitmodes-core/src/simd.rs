//! The few vector operations the kernel needs, over `W` lanes of `f64`.
//!
//! [`Vector`] is implemented for `f64` itself (one lane, any architecture),
//! for AVX2 + FMA (4 lanes) and for AVX-512 (8 lanes). The math of the model,
//! the noise and the elementary functions is written once, generically, on
//! top of it. Every operation is exact IEEE arithmetic (add, sub, mul, fused
//! multiply-add, div, sqrt, floor, compares, selects, integer bit operations),
//! so each lane gives the same bits whatever the implementation.
//!
//! The AVX implementations wrap `core::arch` intrinsics in `#[inline(always)]`
//! methods; they are only sound inside a function compiled with the matching
//! `#[target_feature]` on a CPU that has it (the engine's runtime dispatch).

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

/// Make the calling function's stack frame aligned for `V`.
///
/// LLVM does not realign a frame for its spill slots alone: it spills 256- and
/// 512-bit registers with unaligned moves at offsets that are aligned only
/// relative to a frame that is itself 16-byte aligned. The block kernel keeps
/// part of its state in spill slots, so, depending on where the caller's stack
/// pointer happened to be, most of those loads and stores straddled two cache
/// lines (split accesses). On AVX-512 that made the σ = 0 kernel 1.4× slower
/// (and run-to-run rates bimodal, as the stack's alignment moved). A local of
/// type `V` whose address escapes makes LLVM align the whole frame to
/// `align_of::<V>()`, and with it every spill slot. Call this (it is
/// `#[inline(always)]`) in the function the kernel is inlined into.
#[inline(always)]
pub fn align_frame_for<V>() {
    let mut slot = std::mem::MaybeUninit::<V>::uninit();
    std::hint::black_box(&mut slot);
}

/// `W` lanes of 64-bit unsigned integers (the bits of the lanes of a vector).
pub trait Bits:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + BitXor<Output = Self>
{
    /// Number of lanes.
    const W: usize;
    /// Every lane `v`.
    fn splat(v: u64) -> Self;
    /// Lanes from the first `W` elements of `s`.
    fn load(s: &[u64]) -> Self;
    /// Low 32 bits of each lane times low 32 bits of `o`, as 64-bit products.
    fn mul32(self, o: Self) -> Self;
    /// Logical shift right by `N`.
    fn shr<const N: u32>(self) -> Self;
    /// Shift left by `N`.
    fn shl<const N: u32>(self) -> Self;
}

/// `W` lanes of `f64`.
pub trait Vector:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Number of lanes.
    const W: usize;
    /// Lane-wise booleans.
    type Mask: Copy + BitOr<Output = Self::Mask>;
    /// The lanes' bits.
    type Bits: Bits;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lanes from the first `W` elements of `s`.
    fn load(s: &[f64]) -> Self;
    /// Write the lanes to the first `W` elements of `s`.
    fn store(self, s: &mut [f64]);
    /// `self · a + b`, rounded once.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Round towards −∞.
    fn floor(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `self < o ? self : o` lane by lane.
    fn min(self, o: Self) -> Self;
    /// `self > o ? self : o` lane by lane.
    fn max(self, o: Self) -> Self;
    /// `self < o` (false where either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self >= o` (false where either is NaN).
    fn ge(self, o: Self) -> Self::Mask;
    /// `!(self >= o)`: `self < o`, or either is NaN.
    fn nge(self, o: Self) -> Self::Mask;
    /// `self == o`.
    fn eq(self, o: Self) -> Self::Mask;
    /// `if m { a } else { b }` lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// The lanes whose sign bit is set (negative numbers, −0, NaNs with it).
    fn sign_mask(self) -> Self::Mask;
    /// Whether any lane of `m` is set.
    fn any(m: Self::Mask) -> bool;
    /// Whether every lane of `m` is set.
    fn all(m: Self::Mask) -> bool;
    /// The set lanes of `m` as bits: lane `l` is bit `l`.
    fn lanes(m: Self::Mask) -> u64;
    /// The lanes' bit patterns.
    fn to_bits(self) -> Self::Bits;
    /// Lanes from bit patterns.
    fn from_bits(b: Self::Bits) -> Self;
}

impl Bits for u64 {
    const W: usize = 1;
    #[inline(always)]
    fn splat(v: u64) -> Self {
        v
    }
    #[inline(always)]
    fn load(s: &[u64]) -> Self {
        s[0]
    }
    #[inline(always)]
    fn mul32(self, o: Self) -> Self {
        (self & 0xffff_ffff) * (o & 0xffff_ffff)
    }
    #[inline(always)]
    fn shr<const N: u32>(self) -> Self {
        self >> N
    }
    #[inline(always)]
    fn shl<const N: u32>(self) -> Self {
        self << N
    }
}

impl Vector for f64 {
    const W: usize = 1;
    type Mask = bool;
    type Bits = u64;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        s[0]
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[0] = self;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // the IEEE predicate itself: true for NaN
    fn nge(self, o: Self) -> bool {
        !(self >= o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn sign_mask(self) -> bool {
        self.is_sign_negative()
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn lanes(m: bool) -> u64 {
        u64::from(m)
    }
    #[inline(always)]
    fn to_bits(self) -> u64 {
        f64::to_bits(self)
    }
    #[inline(always)]
    fn from_bits(b: u64) -> Self {
        f64::from_bits(b)
    }
}

/// Implements the operator traits of a wrapper type with intrinsics.
#[cfg(target_arch = "x86_64")]
macro_rules! binops {
    ($ty:ident, $($tr:ident $method:ident $intr:ident),*) => {
        $(impl $tr for $ty {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                // SAFETY: only used inside functions compiled with the feature
                // (module docs).
                unsafe { $ty($intr(self.0, o.0)) }
            }
        })*
    };
}

#[cfg(target_arch = "x86_64")]
pub use x86::{F4, F8, M4, M8, U4, U8};

#[cfg(target_arch = "x86_64")]
mod x86;

mod pair;
pub use pair::Pair;

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    //! Every implementation gives the scalar bits, lane by lane, for the
    //! functions the kernel is built from.
    use super::*;
    use crate::noise::normals;
    use crate::vmath::{ln, sin_cos, sin_cos_turns};

    /// Inputs that cover quadrant edges, tiny and huge values, and random ones.
    fn inputs() -> Vec<f64> {
        let mut v = vec![0.0, -0.0, 1e-300, 0.5, 1.0, 2.0, 3.0, 1e5, -1e5];
        for k in -12..=12 {
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            v.extend([x, x.next_up(), x.next_down()]);
        }
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        while v.len() % 16 != 0 || v.len() < 4096 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            v.push(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 80.0);
        }
        v
    }

    /// Everything the kernel uses, applied to `x` (and `y`, another input).
    fn ops<V: Vector>(x: V, y: V) -> [V; 14] {
        let (s, c) = sin_cos(x);
        let (st, ct) = sin_cos_turns(x.abs() * V::splat(1.0 / 64.0));
        let m = x.lt(y) | x.ge(V::splat(3.0));
        [
            s,
            c,
            st,
            ct,
            ln(x.abs() + V::splat(1e-300)),
            x.min(y),
            x.max(y),
            V::select(m, x, -y),
            V::select(x.eq(y) | y.sign_mask(), x, y),
            x.floor(),
            x.abs().sqrt() / (y.abs() + V::splat(1.0)),
            x.mul_add(y, V::splat(0.1)) - x * y,
            V::from_bits(x.to_bits().shr::<7>() ^ y.to_bits().shl::<3>()),
            V::from_bits(x.to_bits().mul32(y.to_bits()) & y.to_bits()),
        ]
    }

    fn check<V: Vector>() {
        let xs = inputs();
        let mut ys: Vec<f64> = xs.iter().rev().copied().collect();
        // Equal operands (signed zeros, 3.0) tell min/max and ≥ from their
        // look-alikes.
        ys[..3].copy_from_slice(&[-0.0, 0.0, 1e-300]);
        ys[6] = 3.0;
        let mut buf = vec![0.0; V::W];
        for (cx, cy) in xs.chunks(V::W).zip(ys.chunks(V::W)) {
            let got = ops(V::load(cx), V::load(cy));
            for (k, v) in got.iter().enumerate() {
                v.store(&mut buf);
                for j in 0..V::W {
                    let want = ops(cx[j], cy[j])[k];
                    assert_eq!(
                        buf[j].to_bits(),
                        want.to_bits(),
                        "x = {}, output {k}",
                        cx[j]
                    );
                }
            }
            for j in 0..V::W {
                let (any, all) = (
                    V::any(V::load(cx).lt(V::load(cy))),
                    V::all(V::load(cx).lt(V::load(cy))),
                );
                assert_eq!(any, (0..V::W).any(|j| cx[j] < cy[j]), "any, lane {j}");
                assert_eq!(all, (0..V::W).all(|j| cx[j] < cy[j]), "all, lane {j}");
            }
            let set = V::lanes(V::load(cx).lt(V::load(cy)) | V::load(cy).sign_mask());
            let want: u64 = (0..V::W)
                .map(|j| u64::from(cx[j] < cy[j] || cy[j].is_sign_negative()) << j)
                .sum();
            assert_eq!(set, want, "lanes of a mask");
        }
        // Comparisons with NaN and infinities.
        let special = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1.0,
            -1.0,
            3.0,
        ];
        for shift in 0..special.len() {
            let (x, y): (Vec<f64>, Vec<f64>) = (0..16)
                .map(|j| (special[j % 8], special[(j + shift) % 8]))
                .unzip();
            for (cx, cy) in x.chunks(V::W).zip(y.chunks(V::W)) {
                let set = V::lanes(V::load(cx).nge(V::load(cy)) | V::load(cx).ge(V::load(cy)));
                assert_eq!(set, (1u64 << V::W) - 1, "nge is not ge");
                let set = V::lanes(V::load(cx).nge(V::load(cy)));
                let want: u64 = (0..V::W)
                    .map(|j| u64::from(cx[j].partial_cmp(&cy[j]).is_none_or(|c| c.is_lt())) << j)
                    .sum();
                assert_eq!(set, want, "lanes of not-greater-or-equal");
            }
        }
        let ids: Vec<u64> = (0..V::W as u64).map(|j| j * 7919 + 3).collect();
        for step in [0u64, 1, 1 << 33, u64::MAX - 1] {
            let z = normals::<V>(99, <V::Bits as Bits>::load(&ids), step);
            let mut buf = vec![0.0; V::W];
            for (i, zi) in z.iter().enumerate() {
                zi.store(&mut buf);
                for j in 0..V::W {
                    let want = normals::<f64>(99, ids[j], step)[i];
                    assert_eq!(buf[j].to_bits(), want.to_bits(), "normal {i}, lane {j}");
                }
            }
        }
    }

    #[target_feature(enable = "avx2,fma")]
    fn check_avx2() {
        check::<F4>();
        check::<Pair<F4>>();
    }

    #[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
    fn check_avx512() {
        check::<F8>();
        check::<Pair<F8>>();
    }

    #[test]
    fn vector_implementations_match_scalar_bits() {
        check::<f64>();
        check::<Pair<f64>>();
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the features were just detected.
            unsafe { check_avx2() };
        }
        if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq") {
            // SAFETY: as above.
            unsafe { check_avx512() };
        }
    }
}

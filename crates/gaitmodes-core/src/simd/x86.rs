//! The AVX2 and AVX-512 vectors: `core::arch` intrinsics behind the
//! [`Vector`] and [`Bits`] traits (sound only inside functions compiled with
//! the matching target features; the module docs of `simd`).

use super::{Bits, Vector};
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

/// Four `f64` lanes (AVX2 + FMA).
#[derive(Clone, Copy)]
pub struct F4(__m256d);
/// Four `u64` lanes (AVX2).
#[derive(Clone, Copy)]
pub struct U4(__m256i);
/// Lane mask of [`F4`]: a lane is set when its sign bit is (compares give
/// all-ones lanes).
#[derive(Clone, Copy)]
pub struct M4(__m256d);

binops!(F4, Add add _mm256_add_pd, Sub sub _mm256_sub_pd, Mul mul _mm256_mul_pd,
        Div div _mm256_div_pd);
binops!(U4, BitAnd bitand _mm256_and_si256, BitOr bitor _mm256_or_si256,
        BitXor bitxor _mm256_xor_si256);
binops!(M4, BitOr bitor _mm256_or_pd);

impl Neg for F4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
    }
}

impl Bits for U4 {
    const W: usize = 4;
    #[inline(always)]
    fn splat(v: u64) -> Self {
        // SAFETY: module docs.
        unsafe { U4(_mm256_set1_epi64x(v as i64)) }
    }
    #[inline(always)]
    fn load(s: &[u64]) -> Self {
        assert!(s.len() >= 4);
        // SAFETY: four elements checked above; unaligned load.
        unsafe { U4(_mm256_loadu_si256(s.as_ptr().cast())) }
    }
    #[inline(always)]
    fn mul32(self, o: Self) -> Self {
        // SAFETY: module docs.
        unsafe { U4(_mm256_mul_epu32(self.0, o.0)) }
    }
    #[inline(always)]
    fn shr<const N: u32>(self) -> Self {
        // SAFETY: module docs.
        unsafe { U4(_mm256_srl_epi64(self.0, _mm_cvtsi32_si128(N as i32))) }
    }
    #[inline(always)]
    fn shl<const N: u32>(self) -> Self {
        // SAFETY: module docs.
        unsafe { U4(_mm256_sll_epi64(self.0, _mm_cvtsi32_si128(N as i32))) }
    }
}

impl Vector for F4 {
    const W: usize = 4;
    type Mask = M4;
    type Bits = U4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_set1_pd(v)) }
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        assert!(s.len() >= 4);
        // SAFETY: four elements checked above; unaligned load.
        unsafe { F4(_mm256_loadu_pd(s.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 4);
        // SAFETY: four elements checked above; unaligned store.
        unsafe { _mm256_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_fmadd_pd(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_floor_pd(self.0)) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // SAFETY: module docs. MINPD returns the second operand unless the
        // first is less: exactly `self < o ? self : o`, NaNs included.
        unsafe { F4(_mm256_min_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // SAFETY: module docs. As `min`: `self > o ? self : o`.
        unsafe { F4(_mm256_max_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M4 {
        // SAFETY: module docs.
        unsafe { M4(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M4 {
        // SAFETY: module docs.
        unsafe { M4(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn nge(self, o: Self) -> M4 {
        // SAFETY: module docs.
        unsafe { M4(_mm256_cmp_pd::<_CMP_NGE_UQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M4 {
        // SAFETY: module docs.
        unsafe { M4(_mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn select(m: M4, a: Self, b: Self) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_blendv_pd(b.0, a.0, m.0)) }
    }
    #[inline(always)]
    fn sign_mask(self) -> M4 {
        // BLENDVPD and MOVMSKPD read only the sign bit of a mask lane.
        M4(self.0)
    }
    #[inline(always)]
    fn any(m: M4) -> bool {
        // SAFETY: module docs.
        unsafe { _mm256_movemask_pd(m.0) != 0 }
    }
    #[inline(always)]
    fn all(m: M4) -> bool {
        // SAFETY: module docs.
        unsafe { _mm256_movemask_pd(m.0) == 0xf }
    }
    #[inline(always)]
    fn lanes(m: M4) -> u64 {
        // SAFETY: module docs.
        unsafe { _mm256_movemask_pd(m.0) as u64 }
    }
    #[inline(always)]
    fn to_bits(self) -> U4 {
        // SAFETY: module docs.
        unsafe { U4(_mm256_castpd_si256(self.0)) }
    }
    #[inline(always)]
    fn from_bits(b: U4) -> Self {
        // SAFETY: module docs.
        unsafe { F4(_mm256_castsi256_pd(b.0)) }
    }
}

/// Eight `f64` lanes (AVX-512 F).
#[derive(Clone, Copy)]
pub struct F8(__m512d);
/// Eight `u64` lanes (AVX-512 F).
#[derive(Clone, Copy)]
pub struct U8(__m512i);
/// Lane mask of [`F8`].
#[derive(Clone, Copy)]
pub struct M8(__mmask8);

binops!(F8, Add add _mm512_add_pd, Sub sub _mm512_sub_pd, Mul mul _mm512_mul_pd,
        Div div _mm512_div_pd);
binops!(U8, BitAnd bitand _mm512_and_si512, BitOr bitor _mm512_or_si512,
        BitXor bitxor _mm512_xor_si512);

impl BitOr for M8 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M8(self.0 | o.0)
    }
}

impl Neg for F8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::from_bits(self.to_bits() ^ U8::splat(1 << 63))
    }
}

impl Bits for U8 {
    const W: usize = 8;
    #[inline(always)]
    fn splat(v: u64) -> Self {
        // SAFETY: module docs.
        unsafe { U8(_mm512_set1_epi64(v as i64)) }
    }
    #[inline(always)]
    fn load(s: &[u64]) -> Self {
        assert!(s.len() >= 8);
        // SAFETY: eight elements checked above; unaligned load.
        unsafe { U8(_mm512_loadu_si512(s.as_ptr().cast())) }
    }
    #[inline(always)]
    fn mul32(self, o: Self) -> Self {
        // SAFETY: module docs.
        unsafe { U8(_mm512_mul_epu32(self.0, o.0)) }
    }
    #[inline(always)]
    fn shr<const N: u32>(self) -> Self {
        // SAFETY: module docs.
        unsafe { U8(_mm512_srli_epi64::<N>(self.0)) }
    }
    #[inline(always)]
    fn shl<const N: u32>(self) -> Self {
        // SAFETY: module docs.
        unsafe { U8(_mm512_slli_epi64::<N>(self.0)) }
    }
}

impl Vector for F8 {
    const W: usize = 8;
    type Mask = M8;
    type Bits = U8;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_set1_pd(v)) }
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        assert!(s.len() >= 8);
        // SAFETY: eight elements checked above; unaligned load.
        unsafe { F8(_mm512_loadu_pd(s.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 8);
        // SAFETY: eight elements checked above; unaligned store.
        unsafe { _mm512_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_fmadd_pd(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self::from_bits(self.to_bits() & U8::splat(!(1 << 63)))
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: module docs. Round down (imm 0x01), exceptions suppressed (0x08).
        unsafe { F8(_mm512_roundscale_pd::<0x09>(self.0)) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // SAFETY: module docs. As for `F4::min`.
        unsafe { F8(_mm512_min_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_max_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M8 {
        // SAFETY: module docs.
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M8 {
        // SAFETY: module docs.
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn nge(self, o: Self) -> M8 {
        // SAFETY: module docs.
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M8 {
        // SAFETY: module docs.
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn select(m: M8, a: Self, b: Self) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_mask_blend_pd(m.0, b.0, a.0)) }
    }
    #[inline(always)]
    fn sign_mask(self) -> M8 {
        // SAFETY: module docs (AVX-512 DQ).
        unsafe { M8(_mm512_movepi64_mask(_mm512_castpd_si512(self.0))) }
    }
    #[inline(always)]
    fn any(m: M8) -> bool {
        m.0 != 0
    }
    #[inline(always)]
    fn all(m: M8) -> bool {
        m.0 == 0xff
    }
    #[inline(always)]
    fn lanes(m: M8) -> u64 {
        u64::from(m.0)
    }
    #[inline(always)]
    fn to_bits(self) -> U8 {
        // SAFETY: module docs.
        unsafe { U8(_mm512_castpd_si512(self.0)) }
    }
    #[inline(always)]
    fn from_bits(b: U8) -> Self {
        // SAFETY: module docs.
        unsafe { F8(_mm512_castsi512_pd(b.0)) }
    }
}

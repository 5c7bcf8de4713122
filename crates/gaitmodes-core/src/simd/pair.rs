//! [`Pair`]: two vectors side by side, as one of twice the width.

use super::{Bits, Vector};
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Sub};

/// Two vectors side by side: `2·W` lanes whose two halves are independent
/// instruction streams, so that the latency of one hides behind the other.
#[derive(Clone, Copy)]
pub struct Pair<T>(T, T);

/// Implements the operator traits of [`Pair`] half by half.
macro_rules! pair_ops {
    ($($tr:ident $method:ident),*) => {
        $(impl<T: $tr<Output = T>> $tr for Pair<T> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                Pair(self.0.$method(o.0), self.1.$method(o.1))
            }
        })*
    };
}

pair_ops!(Add add, Sub sub, Mul mul, Div div, BitAnd bitand, BitOr bitor, BitXor bitxor);

impl<T: Neg<Output = T>> Neg for Pair<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Pair(-self.0, -self.1)
    }
}

impl<B: Bits> Bits for Pair<B> {
    const W: usize = 2 * B::W;
    #[inline(always)]
    fn splat(v: u64) -> Self {
        Pair(B::splat(v), B::splat(v))
    }
    #[inline(always)]
    fn load(s: &[u64]) -> Self {
        Pair(B::load(s), B::load(&s[B::W..]))
    }
    #[inline(always)]
    fn mul32(self, o: Self) -> Self {
        Pair(self.0.mul32(o.0), self.1.mul32(o.1))
    }
    #[inline(always)]
    fn shr<const N: u32>(self) -> Self {
        Pair(self.0.shr::<N>(), self.1.shr::<N>())
    }
    #[inline(always)]
    fn shl<const N: u32>(self) -> Self {
        Pair(self.0.shl::<N>(), self.1.shl::<N>())
    }
}

impl<V: Vector> Vector for Pair<V> {
    const W: usize = 2 * V::W;
    type Mask = Pair<V::Mask>;
    type Bits = Pair<V::Bits>;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Pair(V::splat(v), V::splat(v))
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        Pair(V::load(s), V::load(&s[V::W..]))
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        self.0.store(s);
        self.1.store(&mut s[V::W..]);
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Pair(self.0.mul_add(a.0, b.0), self.1.mul_add(a.1, b.1))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Pair(self.0.abs(), self.1.abs())
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Pair(self.0.floor(), self.1.floor())
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Pair(self.0.sqrt(), self.1.sqrt())
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Pair(self.0.min(o.0), self.1.min(o.1))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Pair(self.0.max(o.0), self.1.max(o.1))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        Pair(self.0.lt(o.0), self.1.lt(o.1))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Self::Mask {
        Pair(self.0.ge(o.0), self.1.ge(o.1))
    }
    #[inline(always)]
    fn nge(self, o: Self) -> Self::Mask {
        Pair(self.0.nge(o.0), self.1.nge(o.1))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> Self::Mask {
        Pair(self.0.eq(o.0), self.1.eq(o.1))
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Pair(V::select(m.0, a.0, b.0), V::select(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn sign_mask(self) -> Self::Mask {
        Pair(self.0.sign_mask(), self.1.sign_mask())
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        V::any(m.0) | V::any(m.1)
    }
    #[inline(always)]
    fn all(m: Self::Mask) -> bool {
        V::all(m.0) & V::all(m.1)
    }
    #[inline(always)]
    fn lanes(m: Self::Mask) -> u64 {
        V::lanes(m.0) | V::lanes(m.1) << V::W
    }
    #[inline(always)]
    fn to_bits(self) -> Self::Bits {
        Pair(self.0.to_bits(), self.1.to_bits())
    }
    #[inline(always)]
    fn from_bits(b: Self::Bits) -> Self {
        Pair(V::from_bits(b.0), V::from_bits(b.1))
    }
}

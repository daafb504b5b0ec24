//! Runs side by side: [`F64xN`], a number whose every operation acts on `W` independent
//! lanes (four or eight), so that the batched step loop (`sim::lanes`) advances
//! several runs with one vector instruction where a single run takes one scalar instruction.
//!
//! Every operation is the scalar operation lane by lane, with the same rounding: addition,
//! multiplication, division and the fused multiply-add are exactly rounded in both the
//! scalar and the vector units, and the kernels ([`exp_with`](super::exp_with),
//! [`sin_cos_with`](super::sin_cos_with)) take the scalar kernels' polynomial in every lane
//! and libm in the lanes outside its range. A lane's value is therefore bitwise the one the
//! scalar code gives for that lane's inputs, whichever values the other lanes hold: no
//! operation mixes lanes, and a lane's value does not depend on the width either. The
//! arrays are plain `[f64; W]`, written as loops that LLVM turns into AVX2 instructions
//! inside the x86-64-v3 loop, AVX-512 ones in the x86-64-v4 loop (eight lanes in one
//! register) and pairs of SSE2 instructions in the baseline one.

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::{MulAdd, Scalar};

/// The widest batch: eight lanes, one AVX-512 register (`sim::cpu::v4`).
pub const MAX_LANES: usize = 8;

/// `W` f64 lanes: four (an AVX2 register) or eight (an AVX-512 one). Aligned to 32 bytes at
/// every width: 64 gained nothing at eight lanes and, padding four lanes to twice their
/// size, slowed four (docs/performance.md).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F64xN<const W: usize>(pub [f64; W]);

impl<const W: usize> Default for F64xN<W> {
    #[inline(always)]
    fn default() -> Self {
        F64xN([0.0; W])
    }
}

impl<const W: usize> F64xN<W> {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F64xN([x; W])
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] = f(self.0[i], o.0[i]);
        }
        F64xN(r)
    }

    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        F64xN(r)
    }

    /// a * b + c lane by lane, by `M`.
    #[inline(always)]
    pub fn mul_add<M: MulAdd>(a: Self, b: Self, c: Self) -> Self {
        let mut r = c.0;
        for i in 0..W {
            r[i] = M::mul_add(a.0[i], b.0[i], c.0[i]);
        }
        F64xN(r)
    }

    /// `a` where `take` holds, else `self`.
    #[inline(always)]
    pub fn select(self, take: Mask<W>, a: Self) -> Self {
        let mut r = self.0;
        for i in 0..W {
            let m = take.0[i];
            r[i] = f64::from_bits((a.0[i].to_bits() & m) | (self.0[i].to_bits() & !m));
        }
        F64xN(r)
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    /// `f64::signum` in every lane (NaN stays NaN).
    #[inline(always)]
    pub fn signum(self) -> Self {
        self.map(f64::signum)
    }

    /// `f64::min` in every lane.
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }

    /// `f64::max` in every lane.
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }

    /// Whether every lane satisfies `f`: all lanes tested, without a branch per lane (which
    /// would keep the lanes in memory around the caller: docs/performance.md).
    #[inline(always)]
    pub fn all(self, f: impl Fn(f64) -> bool) -> bool {
        self.0.iter().fold(true, |all, &x| all & f(x))
    }

    /// Which lanes satisfy `f`.
    #[inline(always)]
    pub fn test(self, f: impl Fn(f64) -> bool) -> Mask<W> {
        let mut m = [0; W];
        for i in 0..W {
            m[i] = lane_bits(f(self.0[i]));
        }
        Mask(m)
    }

    /// Which lanes of `self` and `o` satisfy `f`.
    #[inline(always)]
    pub fn test2(self, o: Self, f: impl Fn(f64, f64) -> bool) -> Mask<W> {
        let mut m = [0; W];
        for i in 0..W {
            m[i] = lane_bits(f(self.0[i], o.0[i]));
        }
        Mask(m)
    }
}

/// Which of the `W` lanes: all bits set in a lane that is in, none in one that is not (the
/// form of a vector comparison's result, so that tests, their combinations and
/// [`F64xN::select`] stay vector instructions).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Mask<const W: usize>(pub [u64; W]);

/// A lane of a [`Mask`]: all bits set where `b` holds.
#[inline(always)]
fn lane_bits(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl<const W: usize> Default for Mask<W> {
    #[inline(always)]
    fn default() -> Self {
        Mask([0; W])
    }
}

impl<const W: usize> Mask<W> {
    #[inline(always)]
    pub fn splat(b: bool) -> Self {
        Mask([lane_bits(b); W])
    }

    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> Self {
        Mask(std::array::from_fn(|i| lane_bits(f(i))))
    }

    #[inline(always)]
    pub fn lane(&self, i: usize) -> bool {
        self.0[i] != 0
    }

    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, b: bool) {
        self.0[i] = lane_bits(b);
    }

    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        Mask(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }

    #[inline(always)]
    pub fn or(self, o: Self) -> Self {
        Mask(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }

    /// Whether every lane is in (one test of them all).
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(u64::MAX, |a, &m| a & m) != 0
    }

    /// Whether some lane is in.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &m| a | m) != 0
    }
}

impl<const W: usize> std::ops::Not for Mask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Mask(std::array::from_fn(|i| !self.0[i]))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for F64xN<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const W: usize> Add<f64> for F64xN<W> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        self.map(|a| a + o)
    }
}
impl<const W: usize> Sub<f64> for F64xN<W> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        self.map(|a| a - o)
    }
}
impl<const W: usize> Mul<f64> for F64xN<W> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.map(|a| a * o)
    }
}
impl<const W: usize> Div<f64> for F64xN<W> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.map(|a| a / o)
    }
}
impl<const W: usize> Neg for F64xN<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const W: usize> Scalar for F64xN<W> {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        F64xN::splat(x)
    }
    /// Lane 0 (the trait's single value; the lanes are read through `.0`).
    fn value(&self) -> f64 {
        self.0[0]
    }
    /// The series in every lane; the lanes outside its range (rare) are redone by the
    /// scalar kernel behind one test of all lanes (`all`), so that the common path is
    /// straight-line vector code.
    #[inline(always)]
    fn exp_with<M: MulAdd>(self) -> Self {
        let r = super::kernels::exp_series_lanes::<M, W>(self);
        if self.all(super::kernels::exp_series_range) {
            return r;
        }
        exp_outside::<M, W>(self, r)
    }
    #[inline(always)]
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self) {
        let (s, c) = super::kernels::sin_cos_series_lanes::<M, W>(self);
        if self.all(super::kernels::sin_cos_series_range) {
            return (s, c);
        }
        sin_cos_outside::<M, W>(self, s, c)
    }
}

/// [`Scalar::exp_with`]'s lanes outside the series' range, by the scalar kernel.
#[inline(always)]
fn exp_outside<M: MulAdd, const W: usize>(x: F64xN<W>, mut r: F64xN<W>) -> F64xN<W> {
    for i in 0..W {
        if !super::kernels::exp_series_range(x.0[i]) {
            r.0[i] = super::kernels::exp_with::<M>(x.0[i]);
        }
    }
    r
}

/// [`Scalar::sin_cos_with`]'s lanes outside the series' range, by the scalar kernel.
#[inline(always)]
fn sin_cos_outside<M: MulAdd, const W: usize>(x: F64xN<W>, mut s: F64xN<W>, mut c: F64xN<W>) -> (F64xN<W>, F64xN<W>) {
    for i in 0..W {
        if !super::kernels::sin_cos_series_range(x.0[i]) {
            (s.0[i], c.0[i]) = super::kernels::sin_cos_with::<M>(x.0[i]);
        }
    }
    (s, c)
}

/// What the generic input-output linearization needs beyond [`Scalar`]: division by a
/// constant, the multiply-add of the kernels, and a per-lane escape for the parts written
/// for one f64 (`f64` has one lane, [`F64xN`] `W`).
pub trait Real: Scalar + Div<f64, Output = Self> {
    const LANES: usize;
    fn mul_add<M: MulAdd>(a: Self, b: Self, c: Self) -> Self;
    fn lane(&self, i: usize) -> f64;
    fn set_lane(&mut self, i: usize, v: f64);
}

impl Real for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn mul_add<M: MulAdd>(a: Self, b: Self, c: Self) -> Self {
        M::mul_add(a, b, c)
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> f64 {
        *self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
}

impl<const W: usize> Real for F64xN<W> {
    const LANES: usize = W;
    #[inline(always)]
    fn mul_add<M: MulAdd>(a: Self, b: Self, c: Self) -> Self {
        F64xN::mul_add::<M>(a, b, c)
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::{exp_with, sin_cos_with, Fused, Unfused};

    /// The lane kernels give, in every lane, the bits of the scalar kernels, inside and
    /// outside the series' ranges, whatever the other lanes hold.
    #[test]
    fn lane_kernels_match_the_scalar_ones_bitwise() {
        for check in [check::<Unfused, 4>, check::<Fused, 4>, check::<Unfused, 8>, check::<Fused, 8>] {
            check();
        }
    }

    fn check<M: MulAdd, const W: usize>() {
        let mut unif = crate::test_rng::uniform_pm1(0x9e37_79b9_7f4a_7c15);
        let special = [0.0, -0.0, 0.125, -0.125, 0.5, -0.5, 0.7, 3.0, f64::NAN, f64::INFINITY, -1e-300];
        for n in 0..20_000 {
            let mut x = [0.0; W];
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = match n % 3 {
                    0 => 0.6 * unif(),
                    1 => 0.14 * unif(),
                    _ => special[(n + i) % special.len()],
                };
            }
            let v = F64xN(x);
            let e = v.exp_with::<M>();
            let (s, c) = v.sin_cos_with::<M>();
            for i in 0..W {
                let (s0, c0) = sin_cos_with::<M>(x[i]);
                assert_eq!(e.0[i].to_bits(), exp_with::<M>(x[i]).to_bits(), "exp({})", x[i]);
                assert_eq!((s.0[i].to_bits(), c.0[i].to_bits()), (s0.to_bits(), c0.to_bits()), "sin_cos({})", x[i]);
            }
        }
    }

    /// Arithmetic and the multiply-add act lane by lane with the scalar rounding.
    #[test]
    fn lane_arithmetic_is_the_scalar_arithmetic() {
        arithmetic::<4>();
        arithmetic::<8>();
    }

    fn arithmetic<const W: usize>() {
        let mut unif = crate::test_rng::uniform_pm1(0x2545_f491_4f6c_dd1d);
        for _ in 0..1000 {
            let a: [f64; W] = std::array::from_fn(|_| 1e3 * unif());
            let b: [f64; W] = std::array::from_fn(|_| unif());
            let c: [f64; W] = std::array::from_fn(|_| unif());
            let (va, vb, vc) = (F64xN(a), F64xN(b), F64xN(c));
            let (q, f) = (va / vb, F64xN::mul_add::<Fused>(va, vb, vc));
            for i in 0..W {
                assert_eq!(q.0[i].to_bits(), (a[i] / b[i]).to_bits());
                assert_eq!(f.0[i].to_bits(), a[i].mul_add(b[i], c[i]).to_bits());
            }
        }
    }
}

//! The number trait the vehicle equations are written over, and its `f64` instance.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::{exp_with, sin_cos_with, MulAdd, Unfused};

/// The arithmetic the vehicle equations need.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    fn cst(x: f64) -> Self;
    fn value(&self) -> f64;
    /// exp and (sin, cos) with the polynomial kernels evaluated by `M`.
    fn exp_with<M: MulAdd>(self) -> Self;
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self);
    #[inline(always)]
    fn exp(self) -> Self {
        self.exp_with::<Unfused>()
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        self.sin_cos_with::<Unfused>()
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn value(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn exp_with<M: MulAdd>(self) -> Self {
        exp_with::<M>(self)
    }
    #[inline(always)]
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self) {
        sin_cos_with::<M>(self)
    }
}

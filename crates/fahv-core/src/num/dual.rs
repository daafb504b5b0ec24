//! Forward-mode dual numbers: exact Jacobians through the same equations as the values.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::{MulAdd, Scalar};

/// Forward-mode dual number with `N` directional derivatives, over `T`: `f64`, or one
/// number per lane for runs side by side (`num::lanes`), with the same operations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize, T = f64> {
    pub v: T,
    pub d: [T; N],
}

impl<const N: usize, T: Scalar> Dual<N, T> {
    /// The `i`-th independent variable with value `v`.
    pub fn var(v: T, i: usize) -> Self {
        let mut d = [T::cst(0.0); N];
        d[i] = T::cst(1.0);
        Dual { v, d }
    }
    #[inline(always)]
    fn map(self, v: T, slope: T) -> Self {
        let mut d = self.d;
        for x in d.iter_mut() {
            *x = *x * slope;
        }
        Dual { v, d }
    }
}

impl<const N: usize, T: Scalar> Add for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = *x + *y;
        }
        Dual { v: self.v + o.v, d }
    }
}
impl<const N: usize, T: Scalar> Sub for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = *x - *y;
        }
        Dual { v: self.v - o.v, d }
    }
}
impl<const N: usize, T: Scalar> Mul for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = *x * o.v + self.v * *y;
        }
        Dual { v: self.v * o.v, d }
    }
}
impl<const N: usize, T: Scalar> Div for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = (*x - q * *y) / o.v;
        }
        Dual { v: q, d }
    }
}
impl<const N: usize, T: Scalar> Neg for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(-self.v, T::cst(-1.0))
    }
}
impl<const N: usize, T: Scalar> Add<f64> for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual { v: self.v + o, d: self.d }
    }
}
impl<const N: usize, T: Scalar> Mul<f64> for Dual<N, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        let mut d = self.d;
        for x in d.iter_mut() {
            *x = *x * o;
        }
        Dual { v: self.v * o, d }
    }
}
impl<const N: usize, T: Scalar> Scalar for Dual<N, T> {
    fn cst(x: f64) -> Self {
        Dual { v: T::cst(x), d: [T::cst(0.0); N] }
    }
    fn value(&self) -> f64 {
        self.v.value()
    }
    fn exp_with<M: MulAdd>(self) -> Self {
        let e = self.v.exp_with::<M>();
        self.map(e, e)
    }
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos_with::<M>();
        (self.map(s, c), self.map(c, -s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_derivatives_match_hand_values() {
        let x = Dual::<2>::var(0.3, 0);
        let y = Dual::<2>::var(1.7, 1);
        // f = exp(x) * sin(y) / y
        let (s, _) = y.sin_cos();
        let f = x.exp() * s / y;
        let fx = 0.3f64.exp() * 1.7f64.sin() / 1.7;
        let fy = 0.3f64.exp() * (1.7f64.cos() / 1.7 - 1.7f64.sin() / (1.7 * 1.7));
        assert!((f.v - fx).abs() < 1e-15);
        assert!((f.d[0] - fx).abs() < 1e-15);
        assert!((f.d[1] - fy).abs() < 1e-15);
    }
}

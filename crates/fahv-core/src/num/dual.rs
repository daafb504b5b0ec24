//! Forward-mode dual numbers: exact Jacobians through the same equations as the values.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::{exp_with, sin_cos_with, MulAdd, Scalar};

/// Forward-mode dual number with `N` directional derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    pub v: f64,
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The `i`-th independent variable with value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Dual { v, d }
    }
    #[inline(always)]
    fn map(self, v: f64, slope: f64) -> Self {
        let mut d = self.d;
        for x in d.iter_mut() {
            *x *= slope;
        }
        Dual { v, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x += y;
        }
        Dual { v: self.v + o.v, d }
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x -= y;
        }
        Dual { v: self.v - o.v, d }
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = *x * o.v + self.v * y;
        }
        Dual { v: self.v * o.v, d }
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(&o.d) {
            *x = (*x - q * y) / o.v;
        }
        Dual { v: q, d }
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(-self.v, -1.0)
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual { v: self.v + o, d: self.d }
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.map(self.v * o, o)
    }
}
impl<const N: usize> Scalar for Dual<N> {
    fn cst(x: f64) -> Self {
        Dual { v: x, d: [0.0; N] }
    }
    fn value(&self) -> f64 {
        self.v
    }
    fn exp_with<M: MulAdd>(self) -> Self {
        let e = exp_with::<M>(self.v);
        self.map(e, e)
    }
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self) {
        let (s, c) = sin_cos_with::<M>(self.v);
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

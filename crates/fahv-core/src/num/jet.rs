//! Truncated Taylor series: exact Lie derivatives along a trajectory.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::{exp_with, sin_cos_with, MulAdd, Scalar};

/// Truncated Taylor series `sum_k c[k] t^k`, k < N: arithmetic on it propagates the
/// Taylor coefficients of a trajectory exactly (to rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<const N: usize> {
    pub c: [f64; N],
}

impl<const N: usize> Add for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut c = self.c;
        for (x, y) in c.iter_mut().zip(&o.c) {
            *x += y;
        }
        Jet { c }
    }
}
impl<const N: usize> Sub for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut c = self.c;
        for (x, y) in c.iter_mut().zip(&o.c) {
            *x -= y;
        }
        Jet { c }
    }
}
impl<const N: usize> Mul for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut c = [0.0; N];
        for (k, ck) in c.iter_mut().enumerate() {
            let mut s = 0.0;
            for i in 0..=k {
                s += self.c[i] * o.c[k - i];
            }
            *ck = s;
        }
        Jet { c }
    }
}
impl<const N: usize> Div for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let mut q = [0.0; N];
        let inv = 1.0 / o.c[0];
        for k in 0..N {
            let mut s = self.c[k];
            for i in 1..=k {
                s -= o.c[i] * q[k - i];
            }
            q[k] = s * inv;
        }
        Jet { c: q }
    }
}
impl<const N: usize> Neg for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut c = self.c;
        for x in c.iter_mut() {
            *x = -*x;
        }
        Jet { c }
    }
}
impl<const N: usize> Add<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        let mut c = self.c;
        c[0] += o;
        Jet { c }
    }
}
impl<const N: usize> Mul<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        let mut c = self.c;
        for x in c.iter_mut() {
            *x *= o;
        }
        Jet { c }
    }
}
impl<const N: usize> Scalar for Jet<N> {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        let mut c = [0.0; N];
        c[0] = x;
        Jet { c }
    }
    #[inline(always)]
    fn value(&self) -> f64 {
        self.c[0]
    }
    #[inline(always)]
    fn exp_with<M: MulAdd>(self) -> Self {
        // e' = a' e  =>  k e_k = sum_{j=1..k} j a_j e_{k-j}
        let mut e = [0.0; N];
        e[0] = exp_with::<M>(self.c[0]);
        for k in 1..N {
            let mut s = 0.0;
            for j in 1..=k {
                s += j as f64 * self.c[j] * e[k - j];
            }
            e[k] = s / k as f64;
        }
        Jet { c: e }
    }
    #[inline(always)]
    fn sin_cos_with<M: MulAdd>(self) -> (Self, Self) {
        // s' = a' c, c' = -a' s
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        (s[0], c[0]) = sin_cos_with::<M>(self.c[0]);
        for k in 1..N {
            let (mut ss, mut cc) = (0.0, 0.0);
            for j in 1..=k {
                let ja = j as f64 * self.c[j];
                ss += ja * c[k - j];
                cc -= ja * s[k - j];
            }
            s[k] = ss / k as f64;
            c[k] = cc / k as f64;
        }
        (Jet { c: s }, Jet { c })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t_series<const N: usize>(a0: f64, a1: f64) -> Jet<N> {
        let mut c = [0.0; N];
        c[0] = a0;
        if N > 1 {
            c[1] = a1;
        }
        Jet { c }
    }

    #[test]
    fn jet_exp_sin_match_known_series() {
        // exp(t) = sum t^k/k!, sin(t) = t - t^3/6, cos(t) = 1 - t^2/2 + t^4/24
        let t: Jet<5> = t_series(0.0, 1.0);
        let e = t.exp();
        let fact = [1.0, 1.0, 2.0, 6.0, 24.0];
        for (ek, f) in e.c.iter().zip(fact) {
            assert!((ek - 1.0 / f).abs() < 1e-15);
        }
        let (s, c) = t.sin_cos();
        assert_eq!(s.c, [0.0, 1.0, 0.0, -1.0 / 6.0, 0.0]);
        assert!((c.c[4] - 1.0 / 24.0).abs() < 1e-16 && (c.c[2] + 0.5).abs() < 1e-16);
    }

    #[test]
    fn jet_division_inverts_multiplication() {
        let a = Jet { c: [1.3, -0.2, 0.7, 0.1] };
        let b = Jet { c: [2.0, 0.5, -0.3, 0.9] };
        let q = (a * b) / b;
        for k in 0..4 {
            assert!((q.c[k] - a.c[k]).abs() < 1e-14);
        }
    }
}

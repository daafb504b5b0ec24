//! Number types the model is written over, so that one source of the equations gives
//! values (`f64`), exact Jacobians (`Dual`) and exact Lie derivatives (`Jet`).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// How the hot path's polynomial and dot-product kernels evaluate a * b + c: `Fused`, with
/// the processor's fused multiply-add (one rounding, one instruction), in the x86-64-v3 step
/// loop; `Unfused`, as a product and a sum (two roundings), everywhere else. Hardware FMA
/// is not in the x86-64 baseline, where `f64::mul_add` would be a slow library call, so the
/// choice is made once per loop, at compile time, by this type parameter.
pub trait MulAdd: Copy {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// a * b + c with one rounding.
#[derive(Clone, Copy, Debug)]
pub struct Fused;

/// a * b + c rounded after the product and after the sum.
#[derive(Clone, Copy, Debug)]
pub struct Unfused;

impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

impl MulAdd for Unfused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// (sin x, cos x). The flight-path angle and the angle of attack stay small, and there a
/// short Taylor series (within an ulp of libm: the first omitted terms are below 3e-21
/// relative for |x| <= 1/8) replaces the libm call, whose range reduction and dispatch cost
/// several times the arithmetic; larger angles take libm. Every number type uses this one
/// function for its value, so values, Jacobians and Lie derivatives stay consistent.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    sin_cos_with::<Unfused>(x)
}

/// [`sin_cos`] with its polynomials evaluated by `M`.
#[inline(always)]
pub fn sin_cos_with<M: MulAdd>(x: f64) -> (f64, f64) {
    let fma = M::mul_add;
    if x.abs() <= 0.125 {
        let x2 = x * x;
        // sin x = x + x^3 (-1/3! + x^2 (1/5! + ...)), cos x = 1 - x^2/2 + x^4 (1/4! - ...).
        const S: [f64; 5] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0, -1.0 / 39_916_800.0];
        const C: [f64; 5] = [1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0, 1.0 / 479_001_600.0];
        let ps = fma(x2, fma(x2, fma(x2, fma(x2, S[4], S[3]), S[2]), S[1]), S[0]);
        let pc = fma(x2, fma(x2, fma(x2, fma(x2, C[4], C[3]), C[2]), C[1]), C[0]);
        // x + (-0) would turn sin(-0) into +0.
        let sin = if x == 0.0 { x } else { fma(x * x2, ps, x) };
        (sin, fma(x2 * x2, pc, 1.0 - 0.5 * x2))
    } else {
        large_sin_cos(x)
    }
}

/// The libm call, kept out of line and marked cold: a call clobbers every float register,
/// and inlined into the plant's hot code it made the compiler spill the whole model there.
#[cold]
#[inline(never)]
fn large_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// exp(x). The density's exponent (h - h0) / H stays within +-1/2 over the envelope, and
/// there its Taylor series to x^17 (first omitted term below 7e-22) replaces the libm call:
/// a call clobbers every float register, which made the compiler spill the whole plant
/// around it. Larger arguments take libm.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    exp_with::<Unfused>(x)
}

/// [`exp`] with its polynomial evaluated by `M`.
#[inline(always)]
pub fn exp_with<M: MulAdd>(x: f64) -> f64 {
    let fma = M::mul_add;
    if x.abs() <= 0.5 {
        // sum_k x^k / k!, k = 0..17, by Estrin's scheme: the pairs, then x^2, x^4, x^8 and
        // x^16 combine them in five dependent levels instead of Horner's seventeen (the
        // exponent is on the critical path of every plant evaluation).
        const F: [f64; 18] = {
            let mut f = [1.0; 18];
            let mut k = 2;
            while k < 18 {
                f[k] = f[k - 1] / k as f64;
                k += 1;
            }
            f
        };
        // e^x = 1 + (x + x^2 P(x)), P = sum_(k>=2) x^(k-2) / k!: the rounding of P is
        // scaled down by x^2, so the result stays within an ulp.
        let (x2, p) = (x * x, |k: usize| fma(x, F[k + 1], F[k]));
        let x4 = x2 * x2;
        let x8 = x4 * x4;
        let q = |k: usize| fma(x2, p(k + 2), p(k)); // terms k..k+3
        let big_p = fma(x8, fma(x4, q(14), q(10)), fma(x4, q(6), q(2))); // terms 2..17
        1.0 + fma(x2, big_p, x)
    } else {
        large_exp(x)
    }
}

#[cold]
#[inline(never)]
fn large_exp(x: f64) -> f64 {
    x.exp()
}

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
        for i in 0..N {
            d[i] += o.d[i];
        }
        Dual { v: self.v + o.v, d }
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for i in 0..N {
            d[i] -= o.d[i];
        }
        Dual { v: self.v - o.v, d }
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut d = [0.0; N];
        for i in 0..N {
            d[i] = self.d[i] * o.v + self.v * o.d[i];
        }
        Dual { v: self.v * o.v, d }
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let mut d = [0.0; N];
        for i in 0..N {
            d[i] = (self.d[i] - q * o.d[i]) / o.v;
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
        for k in 0..N {
            c[k] += o.c[k];
        }
        Jet { c }
    }
}
impl<const N: usize> Sub for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut c = self.c;
        for k in 0..N {
            c[k] -= o.c[k];
        }
        Jet { c }
    }
}
impl<const N: usize> Mul for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut c = [0.0; N];
        for k in 0..N {
            let mut s = 0.0;
            for i in 0..=k {
                s += self.c[i] * o.c[k - i];
            }
            c[k] = s;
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
    fn cst(x: f64) -> Self {
        let mut c = [0.0; N];
        c[0] = x;
        Jet { c }
    }
    fn value(&self) -> f64 {
        self.c[0]
    }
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

/// Order-by-order Taylor arithmetic on plain coefficient arrays: each function returns
/// coefficient `k` of a result from coefficients `0..=k` of its operands (and `0..k` of the
/// result itself). An evaluation that needs orders 0..=K then costs one pass with
/// O(K^2 / 2) work per product, instead of K passes of [`Jet`] arithmetic. The sums run in
/// the same order as [`Jet`]'s, so with `Unfused` both give the same bits.
pub mod series {
    use super::MulAdd;

    /// Coefficient k of a * b.
    #[inline(always)]
    pub fn mul<M: MulAdd, const N: usize>(a: &[f64; N], b: &[f64; N], k: usize) -> f64 {
        let mut s = 0.0;
        for i in 0..=k {
            s = M::mul_add(a[i], b[k - i], s);
        }
        s
    }

    /// Coefficient k of q = a / b, given a_k, b and q_0..q_{k-1}; `inv` = 1 / b_0.
    #[inline(always)]
    pub fn div<M: MulAdd, const N: usize>(a_k: f64, b: &[f64; N], q: &[f64; N], inv: f64, k: usize) -> f64 {
        let mut s = a_k;
        for i in 1..=k {
            s = M::mul_add(-b[i], q[k - i], s);
        }
        s * inv
    }

    /// Coefficient k of e = exp(a), given e_0..e_{k-1}.
    #[inline(always)]
    pub fn exp<M: MulAdd, const N: usize>(a: &[f64; N], e: &[f64; N], k: usize) -> f64 {
        if k == 0 {
            return super::exp_with::<M>(a[0]);
        }
        let mut s = 0.0;
        for j in 1..=k {
            s = M::mul_add(j as f64 * a[j], e[k - j], s);
        }
        s / k as f64
    }

    /// Coefficient k of (sin a, cos a), given both up to k - 1.
    #[inline(always)]
    pub fn sin_cos<M: MulAdd, const N: usize>(a: &[f64; N], s: &[f64; N], c: &[f64; N], k: usize) -> (f64, f64) {
        if k == 0 {
            return super::sin_cos_with::<M>(a[0]);
        }
        let (mut ss, mut cc) = (0.0, 0.0);
        for j in 1..=k {
            let ja = j as f64 * a[j];
            ss = M::mul_add(ja, c[k - j], ss);
            cc = M::mul_add(-ja, s[k - j], cc);
        }
        (ss / k as f64, cc / k as f64)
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
        for k in 0..5 {
            assert!((e.c[k] - 1.0 / fact[k]).abs() < 1e-15);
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

    /// The small-angle series agrees with libm to an ulp inside its range and hands over
    /// to it outside, with and without fused multiply-adds.
    #[test]
    fn small_angle_sin_cos_matches_libm() {
        check_sin_cos::<Unfused>();
        check_sin_cos::<Fused>();
    }

    fn check_sin_cos<M: MulAdd>() {
        let sin_cos = sin_cos_with::<M>;
        let mut worst = [0.0f64; 2];
        for i in -20_000..=20_000 {
            let x = i as f64 * (0.13 / 20_000.0);
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let ulp = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
            worst[0] = worst[0].max((s - s0).abs() / ulp(s0));
            worst[1] = worst[1].max((c - c0).abs() / ulp(c0));
            if x.abs() > 0.125 {
                assert_eq!((s, c), (s0, c0));
            }
        }
        assert!(worst[0] <= 1.0 && worst[1] <= 1.0, "largest differences from libm in ulps: {worst:?}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    }

    /// The density's exp agrees with libm to an ulp on its range and hands over outside it,
    /// with and without fused multiply-adds.
    #[test]
    fn short_range_exp_matches_libm() {
        check_exp::<Unfused>();
        check_exp::<Fused>();
    }

    fn check_exp<M: MulAdd>() {
        let exp = exp_with::<M>;
        let mut worst = 0.0f64;
        for i in -50_000..=50_000 {
            let x = i as f64 * (0.52 / 50_000.0);
            let (e, e0) = (exp(x), x.exp());
            worst = worst.max((e - e0).abs() / (f64::EPSILON * e0));
            if x.abs() > 0.5 {
                assert_eq!(e, e0);
            }
        }
        assert!(worst <= 1.0, "largest difference from libm: {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
    }
}

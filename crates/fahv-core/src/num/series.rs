//! Order-by-order Taylor arithmetic on plain coefficient arrays: each function returns
//! coefficient `k` of a result from coefficients `0..=k` of its operands (and `0..k` of the
//! result itself). An evaluation that needs orders 0..=K then costs one pass with
//! O(K^2 / 2) work per product, instead of K passes of [`Jet`](super::Jet) arithmetic. The
//! sums run in the same order as `Jet`'s, so with `Unfused` both give the same bits.
//!
//! The `_by` forms take any [`Real`]: one f64, or four runs' coefficients side by side
//! (`num::lanes`), with the bits of the f64 form in every lane.

use super::lanes::Real;
use super::MulAdd;

/// Coefficient k of a * b.
#[inline(always)]
pub fn mul<M: MulAdd, const N: usize>(a: &[f64; N], b: &[f64; N], k: usize) -> f64 {
    mul_by::<M, f64, N>(a, b, k)
}

/// [`mul`] over any [`Real`].
#[inline(always)]
pub fn mul_by<M: MulAdd, T: Real, const N: usize>(a: &[T; N], b: &[T; N], k: usize) -> T {
    let mut s = T::cst(0.0);
    for i in 0..=k {
        s = T::mul_add::<M>(a[i], b[k - i], s);
    }
    s
}

/// Coefficient k of q = a / b, given a_k, b and q_0..q_{k-1}; `inv` = 1 / b_0.
#[inline(always)]
pub fn div<M: MulAdd, const N: usize>(a_k: f64, b: &[f64; N], q: &[f64; N], inv: f64, k: usize) -> f64 {
    div_by::<M, f64, N>(a_k, b, q, inv, k)
}

/// [`div`] over any [`Real`].
#[inline(always)]
pub fn div_by<M: MulAdd, T: Real, const N: usize>(a_k: T, b: &[T; N], q: &[T; N], inv: T, k: usize) -> T {
    let mut s = a_k;
    for i in 1..=k {
        s = T::mul_add::<M>(-b[i], q[k - i], s);
    }
    s * inv
}

/// Coefficient k of e = exp(a), given e_0..e_{k-1}.
#[inline(always)]
pub fn exp<M: MulAdd, const N: usize>(a: &[f64; N], e: &[f64; N], k: usize) -> f64 {
    exp_by::<M, f64, N>(a, e, k)
}

/// [`exp`] over any [`Real`].
#[inline(always)]
pub fn exp_by<M: MulAdd, T: Real, const N: usize>(a: &[T; N], e: &[T; N], k: usize) -> T {
    if k == 0 {
        return a[0].exp_with::<M>();
    }
    let mut s = T::cst(0.0);
    for j in 1..=k {
        s = T::mul_add::<M>(a[j] * j as f64, e[k - j], s);
    }
    s / k as f64
}

/// Coefficient k of (sin a, cos a), given both up to k - 1.
#[inline(always)]
pub fn sin_cos<M: MulAdd, const N: usize>(a: &[f64; N], s: &[f64; N], c: &[f64; N], k: usize) -> (f64, f64) {
    sin_cos_by::<M, f64, N>(a, s, c, k)
}

/// [`sin_cos`] over any [`Real`].
#[inline(always)]
pub fn sin_cos_by<M: MulAdd, T: Real, const N: usize>(a: &[T; N], s: &[T; N], c: &[T; N], k: usize) -> (T, T) {
    if k == 0 {
        return a[0].sin_cos_with::<M>();
    }
    let (mut ss, mut cc) = (T::cst(0.0), T::cst(0.0));
    for j in 1..=k {
        let ja = a[j] * j as f64;
        ss = T::mul_add::<M>(ja, c[k - j], ss);
        cc = T::mul_add::<M>(-ja, s[k - j], cc);
    }
    (ss / k as f64, cc / k as f64)
}

//! Order-by-order Taylor arithmetic on plain coefficient arrays: each function returns
//! coefficient `k` of a result from coefficients `0..=k` of its operands (and `0..k` of the
//! result itself). An evaluation that needs orders 0..=K then costs one pass with
//! O(K^2 / 2) work per product, instead of K passes of [`Jet`](super::Jet) arithmetic. The
//! sums run in the same order as `Jet`'s, so with `Unfused` both give the same bits.

use super::{exp_with, sin_cos_with, MulAdd};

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
        return exp_with::<M>(a[0]);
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
        return sin_cos_with::<M>(a[0]);
    }
    let (mut ss, mut cc) = (0.0, 0.0);
    for j in 1..=k {
        let ja = j as f64 * a[j];
        ss = M::mul_add(ja, c[k - j], ss);
        cc = M::mul_add(-ja, s[k - j], cc);
    }
    (ss / k as f64, cc / k as f64)
}

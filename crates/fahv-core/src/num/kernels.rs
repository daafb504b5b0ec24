//! Short-range polynomial kernels for sin, cos and exp that replace the libm calls on the
//! hot path, with libm outside their ranges.

use super::lanes::{F64xN, Real};
use super::{MulAdd, Unfused};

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
    if sin_cos_series_range(x) {
        let (sin, cos) = sin_cos_series::<M, f64>(x);
        // x + (-0) would turn sin(-0) into +0.
        (if x == 0.0 { x } else { sin }, cos)
    } else {
        large_sin_cos(x)
    }
}

/// Whether [`sin_cos_with`] takes its series at x.
#[inline(always)]
pub(super) fn sin_cos_series_range(x: f64) -> bool {
    x.abs() <= 0.125
}

/// The series of [`sin_cos_with`] (sin(+-0) aside), for one number or lane by lane.
#[inline(always)]
fn sin_cos_series<M: MulAdd, T: Real>(x: T) -> (T, T) {
    let fma = T::mul_add::<M>;
    let k = T::cst;
    let x2 = x * x;
    // sin x = x + x^3 (-1/3! + x^2 (1/5! + ...)), cos x = 1 - x^2/2 + x^4 (1/4! - ...).
    const S: [f64; 5] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0, -1.0 / 39_916_800.0];
    const C: [f64; 5] = [1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0, 1.0 / 479_001_600.0];
    let ps = fma(x2, fma(x2, fma(x2, fma(x2, k(S[4]), k(S[3])), k(S[2])), k(S[1])), k(S[0]));
    let pc = fma(x2, fma(x2, fma(x2, fma(x2, k(C[4]), k(C[3])), k(C[2])), k(C[1])), k(C[0]));
    (fma(x * x2, ps, x), fma(x2 * x2, pc, k(1.0) - x2 * 0.5))
}

/// [`sin_cos_series`] in every lane, with sin(+-0) = +-0 (the lanes outside the range are
/// the caller's).
#[inline(always)]
pub(super) fn sin_cos_series_lanes<M: MulAdd, const W: usize>(x: F64xN<W>) -> (F64xN<W>, F64xN<W>) {
    let (s, c) = sin_cos_series::<M, F64xN<W>>(x);
    (s.select(x.test(|v| v == 0.0), x), c)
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
    if exp_series_range(x) {
        exp_series::<M, f64>(x)
    } else {
        large_exp(x)
    }
}

/// Whether [`exp_with`] takes its series at x.
#[inline(always)]
pub(super) fn exp_series_range(x: f64) -> bool {
    x.abs() <= 0.5
}

/// The series of [`exp_with`] in every lane (the lanes outside the range are the caller's).
#[inline(always)]
pub(super) fn exp_series_lanes<M: MulAdd, const W: usize>(x: F64xN<W>) -> F64xN<W> {
    exp_series::<M, F64xN<W>>(x)
}

/// The series of [`exp_with`], for one number or lane by lane.
#[inline(always)]
fn exp_series<M: MulAdd, T: Real>(x: T) -> T {
    let fma = T::mul_add::<M>;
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
    let (x2, p) = (x * x, |k: usize| fma(x, T::cst(F[k + 1]), T::cst(F[k])));
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let q = |k: usize| fma(x2, p(k + 2), p(k)); // terms k..k+3
    let big_p = fma(x8, fma(x4, q(14), q(10)), fma(x4, q(6), q(2))); // terms 2..17
    fma(x2, big_p, x) + 1.0
}

#[cold]
#[inline(never)]
fn large_exp(x: f64) -> f64 {
    x.exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Fused;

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

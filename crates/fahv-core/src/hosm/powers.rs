//! Powers near a known one: where the argument of [x]^c has moved little since the last
//! point where the power was taken exactly, [x]^c follows from it by a short binomial series
//! instead of an exp and an ln. The implicit law (`implicit.rs`) takes its powers this way.

use crate::num::lanes::Real;
use crate::num::MulAdd;

/// Coefficients of the binomial series (terms t^1..t^12; the constant is not stored), used
/// while the argument is at most SERIES_T in size: for the exponents of Hong's law
/// (0.6 to 1.8) the first omitted term is below 1e-19 there.
pub(super) const SERIES: usize = 13;
pub(super) const SERIES_T: f64 = 0.05;

/// Whether t is within the series' range, |t| <= SERIES_T.
#[inline(always)]
pub(super) fn in_series(t: f64) -> bool {
    t.abs() <= SERIES_T
}

/// (1 - t)^p - 1 by its binomial series, for |t| <= SERIES_T; `valid` is false when the
/// truncation error could exceed 1e-19 there (large p), and exp/log must serve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Binomial {
    pub(super) coef: [f64; SERIES],
    pub(super) valid: bool,
}

impl Binomial {
    pub(super) fn new(p: f64) -> Self {
        let mut coef = [0.0; SERIES];
        let mut a = 1.0;
        for (k, c) in coef.iter_mut().enumerate().skip(1) {
            a *= -(p - (k - 1) as f64) / k as f64;
            *c = a;
        }
        // The first omitted term bounds the tail: past k = p the terms shrink by |t| or more.
        let next = (a * (p - (SERIES - 1) as f64) / SERIES as f64).abs() * SERIES_T.powi(SERIES as i32);
        Binomial { coef, valid: p.is_finite() && p < (SERIES - 2) as f64 && next < 1e-19 }
    }

    /// (1 - t)^p - 1 = t sum_(k>=1) coef_k t^(k-1) (see [`series_minus_one`]).
    #[inline(always)]
    pub(super) fn minus_one<M: MulAdd>(&self, t: f64) -> f64 {
        series_minus_one::<M, f64>(&self.coef, t)
    }
}

/// t sum_(k>=1) c_k t^(k-1), by Estrin's scheme (four dependent levels instead of twelve:
/// the series sits on the law's critical path); for one law, or for four lanes with their own
/// coefficients (`hosm::lanes`), with the same operations.
#[inline(always)]
pub(super) fn series_minus_one<M: MulAdd, T: Real>(c: &[T; SERIES], t: T) -> T {
    let fma = T::mul_add::<M>;
    let (t2, p) = (t * t, |k: usize| fma(t, if k + 1 < SERIES { c[k + 1] } else { T::cst(0.0) }, c[k]));
    let t4 = t2 * t2;
    let q = |k: usize| fma(t2, p(k + 2), p(k)); // coefficients k..k+3
    t * fma(t4 * t4, q(9), fma(t4, q(5), q(1)))
}

/// A power [x]^c known exactly at a base point; near it, [x]^c = [base]^c (1 - tau)^c with
/// tau = 1 - x / base, by the binomial series (within a few ulps: tested).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct PowerNear {
    /// 1 / base, or 0 while there is no base (tau is then 1 and the power is exact).
    pub(super) inv_base: f64,
    /// [base]^c.
    pub(super) pow: f64,
}

impl PowerNear {
    /// [x]^c: from the base while |tau| <= SERIES_T, else `exact(x)`, which becomes the base.
    #[inline(always)]
    pub(super) fn get<M: MulAdd>(&mut self, x: f64, series: &Binomial, exact: impl FnOnce(f64) -> f64) -> f64 {
        let tau = M::mul_add(-x, self.inv_base, 1.0);
        if in_series(tau) {
            self.at::<M>(tau, series)
        } else {
            self.retake(x, series, exact)
        }
    }

    /// [x]^c taken exactly, which becomes the base where the series can start from it.
    #[inline(always)]
    pub(super) fn retake(&mut self, x: f64, series: &Binomial, exact: impl FnOnce(f64) -> f64) -> f64 {
        let p = exact(x);
        if series.valid && x != 0.0 && x.is_finite() && p != 0.0 && p.is_finite() {
            *self = PowerNear { inv_base: 1.0 / x, pow: p };
        }
        p
    }

    /// The power at tau = 1 - x / base.
    #[inline(always)]
    pub(super) fn at<M: MulAdd>(&self, tau: f64, series: &Binomial) -> f64 {
        M::mul_add(self.pow, series.minus_one::<M>(tau), self.pow)
    }
}

/// [x]^p by exp and ln; [0]^p = 0.
#[inline(always)]
pub(super) fn spow_exact(x: f64, p: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        (p * x.abs().ln()).exp().copysign(x)
    }
}

/// ([x]^p, d[x]^p/dx) = (|x|^p sign x, p |x|^(p-1)) for p >= 1; squares without exp/log.
#[inline(always)]
pub(super) fn pow_slope(x: f64, p: f64) -> (f64, f64) {
    if p == 1.0 {
        (x, 1.0)
    } else if p == 2.0 {
        (x * x.abs(), 2.0 * x.abs())
    } else if x == 0.0 {
        (0.0, 0.0)
    } else {
        let v = spow_exact(x, p);
        (v, p * v.abs() / x.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::{Fused, Unfused};

    /// The binomial series of the implicit top level against powf on its range.
    #[test]
    fn binomial_series_matches_powf() {
        for p in [12.0 / 7.0, 11.0 / 8.0, 11.0 / 7.0, 2.0, 1.05, 5.3] {
            let b = Binomial::new(p);
            assert!(b.valid, "p = {p}");
            for i in -100..=100 {
                let t = i as f64 * (SERIES_T / 100.0);
                let want = (1.0 - t).powf(p) - 1.0;
                for got in [b.minus_one::<Unfused>(t), b.minus_one::<Fused>(t)] {
                    assert!(
                        (got - want).abs() <= 4.0 * f64::EPSILON * (1.0 + want.abs()),
                        "p={p} t={t}: {got} vs {want}"
                    );
                }
            }
        }
        assert!(!Binomial::new(40.0).valid);
    }

    /// A power from its base by the series agrees with powf to a few ulps over the whole
    /// radius, for the law's exponents.
    #[test]
    fn powers_near_a_base_match_powf() {
        for c in [0.9, 10.0 / 9.0, 11.0 / 8.0, 12.0 / 7.0, 7.0 / 11.0, 11.0 / 7.0, 1.1] {
            let series = Binomial::new(c);
            assert!(series.valid);
            for base in [3.7e-9, -0.42, 1.0, 2.5e4] {
                let mut near = PowerNear::default();
                let exact = |x: f64| spow_exact(x, c);
                assert_eq!(near.get::<Unfused>(base, &series, exact), spow_exact(base, c)); // the first is exact
                for i in -99..=99 {
                    let x = base * (1.0 + i as f64 * (SERIES_T / 100.0));
                    let (got, want) = (near.get::<Unfused>(x, &series, exact), x.abs().powf(c).copysign(x));
                    // The base itself is exp(c ln|x|), whose error grows with |c ln|x||.
                    let tol = (4.0 + (c * x.abs().ln()).abs()) * f64::EPSILON * want.abs();
                    assert!((got - want).abs() <= tol, "c={c} x={x}: {got} vs {want}");
                }
                // Past the radius the power is exact again and becomes the new base.
                let far = base * (1.0 + 2.0 * SERIES_T);
                assert_eq!(near.get::<Unfused>(far, &series, exact), spow_exact(far, c));
                assert_eq!(near.inv_base, 1.0 / far);
            }
        }
    }
}

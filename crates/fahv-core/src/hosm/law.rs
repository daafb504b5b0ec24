//! Hong's continuous homogeneous finite-time law for an integrator chain z_1' = z_2, ...,
//! z_r' = w, as the paper states it (Theorem 1, eqs 17-18, after Hong 2002 and Hong, Xu &
//! Huang 2002). With [x]^a = |x|^a sign x, q_k = 1 + (k - 1) p and w_0 = 0, level k = 1..r is
//!
//! ```text
//! w_k = -l_k [ [z_k]^beta_(k-1) - [w_(k-1)]^beta_(k-1) ]^((q_k + p) / (q_k beta_(k-1)))
//! ```
//!
//! and w_r is the control. p in (-1/r, 0) is the homogeneity degree (docs/paper-deviations.md
//! D10) and beta_k = (2 + p) / q_(k+1) - 1 the equal-degree exponents (D11). The implicit
//! evaluation of the top level that the sampled controller uses (D22) is `implicit.rs`.

use super::implicit::ImplicitSeries;
use crate::error::{invalid, Result};

/// |x|^k sign(x), continuous for k > 0 and exactly 0 at 0.
#[inline(always)]
pub fn spow(x: f64, k: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x.abs().powf(k).copysign(x)
    }
}

/// spow for the outer exponents of Hong's law: 1 (first level) and 1/2 (last level of the
/// r = 4 chain at p = -0.1) avoid the general `powf`, which dominates the law's cost.
#[inline(always)]
pub(super) fn spow_outer(x: f64, k: f64) -> f64 {
    if k == 1.0 {
        x // pow(x, 1) is x exactly
    } else if k == 0.5 {
        x.abs().sqrt().copysign(x)
    } else {
        spow(x, k)
    }
}

/// spow(spow(a, b) - spow(c, b), e). When |a|^b or |c|^b overflows for finite a, c (huge chain
/// errors with b > 1), the difference is evaluated on a / m, c / m with m = max(|a|, |c|) and
/// rescaled by m^(b e): in Hong's law b e = (q + p) / q < 1, so the result stays finite.
/// Inputs whose direct evaluation is finite take the direct path (bitwise unchanged).
#[inline(always)]
fn nested_spow(a: f64, c: f64, b: f64, e: f64) -> f64 {
    let d = spow(a, b) - spow(c, b);
    if d.is_finite() || !(a.is_finite() && c.is_finite()) {
        return spow_outer(d, e);
    }
    let m = a.abs().max(c.abs());
    spow_outer(spow(a / m, b) - spow(c / m, b), e) * m.powf(b * e)
}

/// The law for a chain of length `r` <= 4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HongLaw {
    pub r: usize,
    pub gains: [f64; 4],
    /// Homogeneity degree, in (-1/r, 0).
    pub p: f64,
    /// beta_k, k = 0..r-1 (beta_0 = q_2 never enters the law; kept to match the paper).
    pub beta: [f64; 4],
    /// Outer exponent of step k+1: (q_{k+1} + p) / (q_{k+1} beta_k).
    pub(super) outer: [f64; 4],
    /// ln of the gains.
    ln_gains: [f64; 4],
    /// The series the implicit evaluation takes the law's powers by (`implicit.rs`).
    pub(super) implicit: ImplicitSeries,
}

impl HongLaw {
    /// The law with the canonical equal-degree choice beta_k = (2 + p)/q_{k+1} - 1
    /// (docs/paper-deviations.md D11). Rejects a chain of length outside 1..=4 or gains that
    /// are not finite and positive (field "gains"), and p outside (-1/r, 0) (field "p").
    pub fn new(gains: &[f64], p: f64) -> Result<HongLaw> {
        let r = gains.len();
        if !(1..=4).contains(&r) {
            return Err(invalid("gains", format!("chain length must be 1..=4, got {r}")));
        }
        if !(p < 0.0 && 1.0 + r as f64 * p > 0.0) {
            return Err(invalid("p", format!("p must lie in (-1/{r}, 0) for finite-time stability, got {p}")));
        }
        if gains.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(invalid("gains", format!("gains must be finite and > 0, got {gains:?}")));
        }
        let q = |k: usize| 1.0 + (k as f64 - 1.0) * p; // q_k, 1-based
        let mut beta = [0.0; 4];
        let mut outer = [0.0; 4];
        let mut l = [0.0; 4];
        for k in 0..r {
            l[k] = gains[k];
            beta[k] = if k == 0 { q(2) } else { (2.0 + p) / q(k + 1) - 1.0 };
            outer[k] = (q(k + 1) + p) / (q(k + 1) * beta[k]);
        }
        let ln_gains = l.map(f64::ln);
        let implicit = ImplicitSeries::new(r, &l, &beta, &outer);
        Ok(HongLaw { r, gains: l, p, beta, outer, ln_gains, implicit })
    }

    /// Virtual controls w_1..w_r (w_r is the control) for chain state `z`.
    ///
    /// Powers are taken as exp(k ln|x|) so that the logarithm of each level's output serves
    /// the next level's |w_k|^beta: 2 ln and 3 exp per level instead of 3 general powf,
    /// which dominated the controller's cost. A level whose powers overflow (finite but huge
    /// chain states) falls back to the rescaled evaluation of `nested_spow`.
    #[inline]
    pub fn virtual_controls(&self, z: &[f64]) -> [f64; 4] {
        let mut w = [0.0; 4];
        let mut prev = (0.0f64, f64::NEG_INFINITY); // w_k and ln|w_k|
        for k in 0..self.r {
            let (wk, ln_wk, _, _) = self.level(k, z[k], prev);
            prev = (wk, ln_wk);
            w[k] = wk;
        }
        w
    }

    /// Level k: (w_(k+1), ln|w_(k+1)|, [z_(k+1)]^beta_k, [w_k]^beta_k) from z_(k+1) and
    /// (w_k, ln|w_k|).
    #[inline(always)]
    pub(super) fn level(&self, k: usize, z: f64, (prev, ln_prev): (f64, f64)) -> (f64, f64, f64, f64) {
        let (b, e) = (self.beta[k], self.outer[k]);
        let ln_z = z.abs().ln();
        let zb = (b * ln_z).exp().copysign(z);
        let wb = if prev == 0.0 { 0.0 } else { (b * ln_prev).exp().copysign(prev) };
        let d = zb - wb;
        let (out, ln_out) = if !d.is_finite() && z.is_finite() && prev.is_finite() {
            let o = nested_spow(z, prev, b, e);
            (o, o.abs().ln())
        } else {
            // At the first level (w_0 = 0) d = |z|^b sign z, whose log is b ln|z| itself.
            let ln_d = if prev == 0.0 { b * ln_z } else { d.abs().ln() };
            if e == 1.0 {
                (d, ln_d)
            } else if e == 0.5 {
                (d.abs().sqrt().copysign(d), 0.5 * ln_d)
            } else {
                ((e * ln_d).exp().copysign(d), e * ln_d)
            }
        };
        (-self.gains[k] * out, self.ln_gains[k] + ln_out, zb, wb)
    }

    #[inline]
    pub fn control(&self, z: &[f64]) -> f64 {
        self.virtual_controls(z)[self.r - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 2e-9 * b.abs().max(1e-9)
    }

    #[test]
    fn exponents_match_the_worked_numbers() {
        let h = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap();
        let want_beta = [0.9, 10.0 / 9.0, 11.0 / 8.0, 12.0 / 7.0];
        let want_outer = [1.0, 0.8, 7.0 / 11.0, 0.5];
        for k in 0..4 {
            assert!((h.beta[k] - want_beta[k]).abs() < 1e-14);
            assert!((h.outer[k] - want_outer[k]).abs() < 1e-14);
        }
    }

    /// Reference values of the law for the paper's gains at p = -0.1, to 10 digits (the test
    /// vectors docs/paper-deviations.md D11 was checked against).
    #[test]
    fn test_vectors() {
        let v = HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap();
        let h = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap();
        let cases_v: [([f64; 3], [f64; 3]); 3] = [
            ([0.1, -0.05, 0.2], [-0.06294627059, -0.0130097495, -1.240935112]),
            ([0.0, 0.0, -0.36], [0.0, 0.0, 2.04519486]),
            ([1.0, 2.0, -3.0], [-0.5, -1.081474204, 10.92589828]),
        ];
        for (z, want) in cases_v {
            let w = v.virtual_controls(&z);
            for k in 0..3 {
                assert!(close(w[k], want[k]), "V {z:?} w{}: {} vs {}", k + 1, w[k], want[k]);
            }
        }
        let cases_h: [([f64; 4], [f64; 4]); 3] = [
            ([1.0, -0.5, 0.2, 0.1], [-0.2, 0.1131845675, -0.08289733194, -1.277477774]),
            ([0.0, 0.0, -7.2, 0.82], [0.0, 0.0, 2.812781123, 15.92572389]),
            ([-20.0, 3.0, 1.0, -0.5], [2.964537796, -0.0248726213, -0.5019783453, -0.3184831765]),
        ];
        for (z, want) in cases_h {
            let w = h.virtual_controls(&z);
            for k in 0..4 {
                assert!(close(w[k], want[k]), "h {z:?} w{}: {} vs {}", k + 1, w[k], want[k]);
            }
        }
    }

    #[test]
    fn behaviour_at_and_near_zero() {
        let h = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap();
        assert_eq!(h.control(&[0.0; 4]), 0.0);
        // Odd symmetry, continuity through 0, finite values for subnormal inputs.
        for z in [[1e-300, 0.0, 0.0, 0.0], [0.0, -5e-324, 0.0, 0.0], [1e-12, -1e-12, 3e-12, 0.0]] {
            let w = h.control(&z);
            let neg: Vec<f64> = z.iter().map(|x| -x).collect();
            assert!(w.is_finite() && w.abs() < 1e-3, "{z:?} -> {w}");
            assert_eq!(h.control(&neg), -w);
        }
        assert!(HongLaw::new(&[1.0; 4], 0.1).is_err());
        assert!(HongLaw::new(&[1.0; 4], -0.3).is_err());
    }

    /// Bad parameters are invalid inputs that name their field: "gains" or "p".
    #[test]
    fn bad_parameters_name_their_field() {
        let field = |g: &[f64], p: f64| match HongLaw::new(g, p) {
            Err(crate::Error::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(&[], -0.1), "gains");
        assert_eq!(field(&[1.0; 5], -0.1), "gains");
        assert_eq!(field(&[1.0, f64::NAN], -0.1), "gains");
        assert_eq!(field(&[1.0, 0.0, 1.0], -0.1), "gains");
        assert_eq!(field(&[1.0; 4], 0.1), "p");
        assert_eq!(field(&[1.0; 4], -0.3), "p");
    }

    /// Homogeneity (Bhat & Bernstein 2005): the settling time of the dilated initial condition
    /// (eps^q_k z0_k) is eps^{-p} times the original.
    #[test]
    fn settling_time_scales_with_the_dilation() {
        let law = HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap();
        let q = [1.0, 0.9, 0.8];
        let settle = |z0: [f64; 3], scale: f64| {
            let (mut z, dt, mut last) = (z0, 1e-3, 0.0);
            let f = |z: &[f64; 3]| [z[1], z[2], law.control(z)];
            for k in 0..200_000 {
                let k1 = f(&z);
                let a = |s: f64, k: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|i| z[i] + s * k[i]) };
                let k2 = f(&a(dt / 2.0, &k1));
                let k3 = f(&a(dt / 2.0, &k2));
                let k4 = f(&a(dt, &k3));
                z = std::array::from_fn(|i| z[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
                if (0..3).any(|i| z[i].abs() > 1e-6 * scale.powf(q[i])) {
                    last = (k + 1) as f64 * dt;
                }
            }
            last
        };
        let z0 = [0.3, -0.2, 0.1];
        let eps: f64 = 100.0;
        let z1: [f64; 3] = std::array::from_fn(|i| eps.powf(q[i]) * z0[i]);
        // The settling box is dilated too: |z_i| <= 1e-6 eps^q_i.
        let (t0, t1) = (settle(z0, 1.0), settle(z1, eps));
        let ratio = t1 / t0;
        assert!((ratio - eps.powf(0.1)).abs() < 0.02 * eps.powf(0.1), "T ratio {ratio}, expected {}", eps.powf(0.1));
    }
}

//! Hong's continuous homogeneous finite-time controller for an integrator chain
//! z_1' = z_2, ..., z_r' = w (paper Theorem 1, eqs 17-18; controller.md §2).

use crate::num::{MulAdd, Unfused};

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
fn spow_outer(x: f64, k: f64) -> f64 {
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
    outer: [f64; 4],
    /// ln of the gains.
    ln_gains: [f64; 4],
    /// Binomial series of the implicit law's powers (see [`HongState`]): [z_k]^beta_k,
    /// [d_(k-1)]^(outer_(k-1) beta_k) with the gain factor gains_(k-1)^beta_k, and the top
    /// level's [d]^outer, (1 - t)^beta and [u]^(1/outer).
    z_series: [Binomial; 4],
    d_series: [Binomial; 4],
    d_gain: [f64; 4],
    top_outer: Binomial,
    top_beta: Binomial,
    top_inv_outer: Binomial,
}

/// Coefficients of the binomial series (terms t^1..t^12; the constant is not stored), used
/// while the argument is at most SERIES_T in size: for the exponents of Hong's law
/// (0.6 to 1.8) the first omitted term is below 1e-19 there.
const SERIES: usize = 13;
const SERIES_T: f64 = 0.05;

/// (1 - t)^p - 1 by its binomial series, for |t| <= SERIES_T; `valid` is false when the
/// truncation error could exceed 1e-19 there (large p), and exp/log must serve.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Binomial {
    coef: [f64; SERIES],
    valid: bool,
}

impl Binomial {
    fn new(p: f64) -> Self {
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

    /// (1 - t)^p - 1 = t sum_(k>=1) coef_k t^(k-1), by Estrin's scheme (four dependent
    /// levels instead of twelve: the series sits on the law's critical path).
    #[inline(always)]
    fn minus_one<M: MulAdd>(&self, t: f64) -> f64 {
        let (c, fma) = (&self.coef, M::mul_add);
        let (t2, p) = (t * t, |k: usize| fma(t, if k + 1 < SERIES { c[k + 1] } else { 0.0 }, c[k]));
        let t4 = t2 * t2;
        let q = |k: usize| fma(t2, p(k + 2), p(k)); // coefficients k..k+3
        t * fma(t4 * t4, q(9), fma(t4, q(5), q(1)))
    }
}

impl HongLaw {
    /// The canonical equal-degree choice beta_k = (2 + p)/q_{k+1} - 1 (controller.md §2.3).
    pub fn new(gains: &[f64], p: f64) -> Result<HongLaw, String> {
        let r = gains.len();
        if !(1..=4).contains(&r) {
            return Err(format!("chain length must be 1..=4, got {r}"));
        }
        if !(p < 0.0 && 1.0 + r as f64 * p > 0.0) {
            return Err(format!("p must lie in (-1/{r}, 0) for finite-time stability, got {p}"));
        }
        if gains.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(format!("gains must be finite and > 0, got {gains:?}"));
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
        let z_series = beta.map(Binomial::new);
        let d_series: [Binomial; 4] =
            std::array::from_fn(|k| Binomial::new(if k == 0 { 1.0 } else { outer[k - 1] * beta[k] }));
        let d_gain: [f64; 4] = std::array::from_fn(|k| if k == 0 { 0.0 } else { l[k - 1].powf(beta[k]) });
        let top_outer = Binomial::new(outer[r - 1]);
        let top_beta = Binomial::new(beta[r - 1]);
        let top_inv_outer = Binomial::new(1.0 / outer[r - 1]);
        Ok(HongLaw {
            r,
            gains: l,
            p,
            beta,
            outer,
            ln_gains,
            z_series,
            d_series,
            d_gain,
            top_outer,
            top_beta,
            top_inv_outer,
        })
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
    fn level(&self, k: usize, z: f64, (prev, ln_prev): (f64, f64)) -> (f64, f64, f64, f64) {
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

    /// The explicit control, [z_r]^beta and [w_r]^beta of the top level by the exact chain
    /// with its rescaled levels: for chain states whose powers overflow.
    #[cold]
    #[inline(never)]
    fn exact_top_inputs(&self, z: &[f64]) -> (f64, f64, f64) {
        let top = self.r - 1;
        let mut prev = (0.0f64, f64::NEG_INFINITY);
        for k in 0..top {
            let (wk, ln_wk, _, _) = self.level(k, z[k], prev);
            prev = (wk, ln_wk);
        }
        let (explicit, _, zb, c) = self.level(top, z[top], prev);
        (explicit, zb, c)
    }

    #[inline]
    pub fn control(&self, z: &[f64]) -> f64 {
        self.virtual_controls(z)[self.r - 1]
    }

    /// The control with the top level taken implicitly: w = w_r(z_1..z_(r-1), z_r + dt w),
    /// the top state where the sample of length `dt` leads it (z_r' = w once the drift and
    /// the disturbance estimate are cancelled). The explicit law's gain on z_r is unbounded
    /// where its inner difference vanishes (outer exponent < 1), which is where the
    /// compensated loop slides; at a fixed step that makes w alternate in sign every sample.
    /// The implicit equation has one root, between 0 and the explicit value (its left side
    /// is increasing in w), found by safeguarded Halley steps; as dt -> 0 it tends to the law.
    pub fn control_implicit(&self, z: &[f64], dt: f64) -> f64 {
        implicit_controls::<Unfused, 1>([self], [&mut HongState::default()], [z], dt)[0]
    }
}

/// A power [x]^c known exactly at a base point; near it, [x]^c = [base]^c (1 - tau)^c with
/// tau = 1 - x / base, by the binomial series (within a few ulps: tested).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PowerNear {
    /// 1 / base, or 0 while there is no base (tau is then 1 and the power is exact).
    inv_base: f64,
    /// [base]^c.
    pow: f64,
}

impl PowerNear {
    /// [x]^c: from the base while |tau| <= SERIES_T, else `exact(x)`, which becomes the base.
    #[inline(always)]
    fn get<M: MulAdd>(&mut self, x: f64, series: &Binomial, exact: impl FnOnce(f64) -> f64) -> f64 {
        let tau = M::mul_add(-x, self.inv_base, 1.0);
        if tau.abs() <= SERIES_T {
            self.at::<M>(tau, series)
        } else {
            let p = exact(x);
            if series.valid && x != 0.0 && x.is_finite() && p != 0.0 && p.is_finite() {
                *self = PowerNear { inv_base: 1.0 / x, pow: p };
            }
            p
        }
    }

    /// The power at tau = 1 - x / base.
    #[inline(always)]
    fn at<M: MulAdd>(&self, tau: f64, series: &Binomial) -> f64 {
        M::mul_add(self.pow, series.minus_one::<M>(tau), self.pow)
    }
}

/// [x]^p by exp and ln; [0]^p = 0.
#[inline(always)]
fn spow_exact(x: f64, p: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        (p * x.abs().ln()).exp().copysign(x)
    }
}

/// What the implicit law keeps between samples: for each of its powers, the last point
/// where it was taken exactly. The chain states, the level differences and the top-level
/// root move by about 1e-4 of their size per 1-ms sample, so most powers follow from the
/// last exact one by a short series instead of an exp and an ln (each chain's exp-ln pairs,
/// waiting one for the other, were most of the controller's time). A power is taken
/// exactly, and becomes the new base, when its argument has moved more than 5 % from the
/// base; the results do not drift, since every series starts from an exact power.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HongState {
    z: [PowerNear; 4],
    d: [PowerNear; 4],
    outer: PowerNear,
    top: PowerNear,
    /// The top level's roots u at the last two samples (0 where there is none).
    roots: [f64; 2],
}

/// [`HongLaw::control_implicit`] of several laws at once, each law with its own state, with
/// the series evaluated by `M`; each result has the bits the law gives alone.
///
/// The law is a chain of powers, each waiting for the one before. Here the powers of the
/// chain states, which do not depend on the lower levels, are taken first for every law,
/// and then the laws advance level by level and Halley step by Halley step together, so
/// that their independent chains overlap in the processor.
///
/// With d_k = [z_k]^beta_k - [w_k]^beta_k the level differences, the next level needs
/// [w_(k+1)]^beta_(k+1) = -gains_k^beta_(k+1) [d_k]^(outer_k beta_(k+1)), and the control is
/// the implicit solution of the top level (see [`TopSolve`]).
#[inline(always)]
pub fn implicit_controls<M: MulAdd, const N: usize>(
    laws: [&HongLaw; N],
    states: [&mut HongState; N],
    z: [&[f64]; N],
    dt: f64,
) -> [f64; N] {
    let mut zb = [[0.0f64; 4]; N];
    for j in 0..N {
        let law = laws[j];
        for k in 0..law.r {
            zb[j][k] = states[j].z[k].get::<M>(z[j][k], &law.z_series[k], |x| spow_exact(x, law.beta[k]));
        }
    }
    // wb[j]: [w_k]^beta_k of the level being formed (0 at the first).
    let mut wb = [0.0f64; N];
    let levels = laws.iter().map(|l| l.r).max().unwrap_or(1);
    for k in 0..levels - 1 {
        for j in 0..N {
            let law = laws[j];
            if k + 1 < law.r {
                let (d, c) = (zb[j][k] - wb[j], law.outer[k] * law.beta[k + 1]);
                wb[j] = -law.d_gain[k + 1] * states[j].d[k + 1].get::<M>(d, &law.d_series[k + 1], |x| spow_exact(x, c));
            }
        }
    }
    // (Arrays are filled by loops: `array::from_fn` was left out of line, in baseline code.)
    let mut top: [Option<TopSolve>; N] = [const { None }; N];
    for j in 0..N {
        let (law, z, top_k) = (laws[j], z[j], laws[j].r - 1);
        let (mut zbt, mut c) = (zb[j][top_k], wb[j]);
        let (d, e) = (zbt - c, law.outer[top_k]);
        let mut explicit = -law.gains[top_k]
            * if e == 1.0 || e == 0.5 {
                spow_outer(d, e)
            } else {
                states[j].outer.get::<M>(d, &law.top_outer, |x| spow_exact(x, e))
            };
        if !(explicit.is_finite() && c.is_finite() && zbt.is_finite()) && z[..=top_k].iter().all(|v| !v.is_nan()) {
            (explicit, zbt, c) = law.exact_top_inputs(z);
        }
        top[j] = Some(TopSolve::new(law, states[j].top, states[j].roots, z[top_k], explicit, zbt, c, dt));
    }
    for _ in 0..60 {
        let mut all_done = true;
        for t in top.iter_mut().flatten() {
            if !t.done {
                t.done = t.step::<M>();
                all_done &= t.done;
            }
        }
        if all_done {
            break;
        }
    }
    let mut w = [0.0; N];
    for (j, t) in top.iter().enumerate() {
        if let Some(t) = t {
            states[j].top = t.cache;
            states[j].roots = if t.trivial { [0.0; 2] } else { [t.u, states[j].roots[0]] };
            w[j] = t.value();
        }
    }
    w
}

/// The top level's implicit equation of one law and the state of its safeguarded Halley
/// iteration. In u = w / -g (the outer power's value) the equation reads
///   phi(u) = [u]^(1/e) + c - [z_r - dt g u]^b = 0,  phi increasing, C^1 for e <= 1, b >= 1,
/// with c = [w_(r-1)]^b; its root lies between 0 and the explicit value u_e.
struct TopSolve<'a> {
    law: &'a HongLaw,
    /// The explicit control, returned as it is when there is nothing to solve (`trivial`).
    explicit: f64,
    trivial: bool,
    zr: f64,
    zb: f64,
    c: f64,
    d_e: f64,
    /// t = k_t u is the relative change of z_r over the step.
    k_t: f64,
    dt: f64,
    series_ok: bool,
    /// [u]^(1/e) near u_e, where it is d_e (the Halley iterates start close to it when the
    /// step is mild), and near the last exact power of earlier iterations and samples.
    near_explicit: PowerNear,
    cache: PowerNear,
    u: f64,
    lo: f64,
    hi: f64,
    done: bool,
}

impl<'a> TopSolve<'a> {
    #[inline(always)]
    fn new(
        law: &'a HongLaw,
        cache: PowerNear,
        roots: [f64; 2],
        zr: f64,
        explicit: f64,
        zb: f64,
        c: f64,
        dt: f64,
    ) -> Self {
        let top = law.r - 1;
        let (b, e, g) = (law.beta[top], law.outer[top], law.gains[top]);
        let u_e = -explicit / g;
        let d_e = zb - c;
        let k_t = dt * g / zr;
        // For a small step (t small) [z_r - dt g u]^b = [z_r]^b (1 + S(t)), S the series of
        // (1 - t)^b - 1, and with d_e = [z_r]^b - c the equation becomes
        //   [u]^(1/e) - d_e - [z_r]^b S(t) = 0:
        // no exp or log for the top power, and no cancellation between c and [z_r]^b beyond
        // the one already in d_e. Otherwise the direct form serves, with its rounding floor.
        let series_ok = law.top_beta.valid && zr != 0.0 && d_e.is_finite();
        let (lo, hi) = if u_e > 0.0 { (0.0, u_e) } else { (u_e, 0.0) };
        // Start from the root of the equation linearized at the explicit value (the linearly
        // implicit Euler step): it lies in (0, u_e), within O(s^2) of the root.
        let lin = 1.0 + e * (u_e / d_e) * zb * b * k_t;
        let mut u = if lin.is_finite() && lin >= 1.0 { u_e / lin } else { u_e };
        // Where the root moves smoothly from sample to sample, its linear extrapolation from
        // the last two is often within 1e-6 of it, and then one Halley step is final.
        let predicted = 2.0 * roots[0] - roots[1];
        if roots[1] != 0.0 && predicted > lo && predicted < hi {
            u = predicted;
        }
        let trivial = u_e == 0.0 || !(u_e.is_finite() && c.is_finite() && zb.is_finite() && dt > 0.0);
        let near_explicit = if !trivial && d_e.is_finite() && law.top_inv_outer.valid {
            PowerNear { inv_base: 1.0 / u_e, pow: d_e }
        } else {
            PowerNear::default()
        };
        TopSolve {
            law,
            explicit,
            trivial,
            zr,
            zb,
            c,
            d_e,
            k_t,
            dt,
            series_ok,
            near_explicit,
            cache,
            u,
            lo,
            hi,
            done: trivial,
        }
    }

    /// phi, its first two derivatives, and its rounding floor at u.
    /// (The reciprocals are taken once and independently: divisions on the iteration's
    /// dependency chain dominate its latency.)
    #[inline(always)]
    fn phi<M: MulAdd>(&mut self, u: f64) -> (f64, f64, f64, f64) {
        let law = self.law;
        let top = law.r - 1;
        let (b, e, g) = (law.beta[top], law.outer[top], law.gains[top]);
        let (zb, k_t) = (self.zb, self.k_t);
        let inv_e = 1.0 / e;
        let t = k_t * u;
        let (inv_u, inv_omt) = (if u == 0.0 { 0.0 } else { 1.0 / u }, 1.0 / (1.0 - t));
        let (ue, due) = if inv_e == 1.0 || inv_e == 2.0 {
            pow_slope(u, inv_e)
        } else {
            let series = &law.top_inv_outer;
            let tau = M::mul_add(-u, self.near_explicit.inv_base, 1.0);
            let v = if tau.abs() <= SERIES_T {
                self.near_explicit.at::<M>(tau, series)
            } else {
                self.cache.get::<M>(u, series, |x| spow_exact(x, inv_e))
            };
            (v, inv_e * v * inv_u)
        };
        let d2u = due * (inv_e - 1.0) * inv_u; // d/du of due
        let (f, floor, xb_slope) = if self.series_ok && t.abs() <= SERIES_T {
            let s1 = law.top_beta.minus_one::<M>(t);
            // d/du [z_r - dt g u]^b = -[z_r]^b b k_t (1 - t)^(b - 1).
            let slope = zb * b * k_t * (1.0 + s1) * inv_omt;
            (
                M::mul_add(-zb, s1, ue - self.d_e),
                4.0 * f64::EPSILON * (ue.abs() + self.d_e.abs() + (zb * s1).abs()),
                slope,
            )
        } else {
            let (xb, dxb) = pow_slope(self.zr - self.dt * g * u, b);
            (ue + self.c - xb, 4.0 * f64::EPSILON * (ue.abs() + self.c.abs() + xb.abs()), self.dt * g * dxb)
        };
        // d/du of the top power's slope: -(b - 1) k_t / (1 - t) times it.
        let d2x = -xb_slope * (b - 1.0) * k_t * inv_omt;
        (f, due + xb_slope, d2u + d2x, floor)
    }

    /// One safeguarded Halley step; true when the iterate is final.
    #[inline(always)]
    fn step<M: MulAdd>(&mut self) -> bool {
        let u = self.u;
        let (f, df, d2f, floor) = self.phi::<M>(u);
        let fma = M::mul_add;
        if f.abs() <= floor {
            return true;
        }
        if f > 0.0 {
            self.hi = u;
        } else {
            self.lo = u;
        }
        // Halley's step (Newton's if the curvature term is not usable).
        let halley = 2.0 * f * df / fma(2.0 * df, df, -(f * d2f));
        let step = if halley.is_finite() && halley * f * df > 0.0 { halley } else { f / df };
        // Cubic convergence: after a step below 1e-6 |u| the next error is about
        // step^3 / u^2 < 1e-18 |u|, so the iterate is final.
        if step.abs() <= 1e-6 * u.abs() {
            self.u = u - step;
            return true;
        }
        let next = u - step;
        self.u = if next > self.lo && next < self.hi { next } else { 0.5 * (self.lo + self.hi) };
        self.lo == self.hi
    }

    fn value(&self) -> f64 {
        if self.trivial {
            self.explicit
        } else {
            -self.law.gains[self.law.r - 1] * self.u
        }
    }
}

/// ([x]^p, d[x]^p/dx) = (|x|^p sign x, p |x|^(p-1)) for p >= 1; squares without exp/log.
#[inline(always)]
fn pow_slope(x: f64, p: f64) -> (f64, f64) {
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

    /// controller.md §2.4 test vectors.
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

    /// Homogeneity (controller.md §2.5): the settling time of the dilated initial condition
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

    /// The implicit control solves its equation w = w_r(z_1.., z_r + dt w), lies between 0
    /// and the explicit value, is odd, and tends to the explicit law as dt -> 0.
    #[test]
    fn implicit_top_level_solves_its_equation() {
        let laws = [HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap(), HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap()];
        let zs: [[f64; 4]; 5] = [
            [0.1, -0.05, 0.2, 0.3],
            [1.0, 2.0, -3.0, 0.5],
            [0.0317, -0.0016, -0.00214, -0.0028],
            [0.0, 0.0, 1e-9, -1e-9],
            [-20.0, 3.0, 1.0, -0.5],
        ];
        for law in &laws {
            let top = law.r - 1;
            for z in zs {
                for dt in [1e-3, 1e-2, 0.1] {
                    let w = law.control_implicit(&z, dt);
                    let we = law.control(&z);
                    // Residual in the top level's own variable: [-w/g]^(1/e) = [z_r + dt w]^b - c,
                    // relative to the terms of the difference (which cancel where the law slides).
                    let (b, e, g) = (law.beta[top], law.outer[top], law.gains[top]);
                    let c = if top == 0 { 0.0 } else { spow(law.virtual_controls(&z)[top - 1], b) };
                    let xb = spow(z[top] + dt * w, b);
                    let res = spow(-w / g, 1.0 / e) - (xb - c);
                    assert!(
                        res.abs() <= 1e-14 * (xb.abs() + c.abs()).max(1e-300),
                        "r={} {z:?} dt={dt}: residual {res:e}",
                        law.r
                    );
                    assert!(w * we >= 0.0 && w.abs() <= we.abs() * (1.0 + 1e-15), "{z:?}: {w} outside (0, {we})");
                    let neg: Vec<f64> = z.iter().map(|x| -x).collect();
                    assert!((law.control_implicit(&neg, dt) + w).abs() <= 1e-15 * w.abs());
                }
                let we = law.control(&z);
                let w = law.control_implicit(&z, 1e-10);
                assert!((w - we).abs() <= 1e-6 * we.abs().max(1e-12), "dt -> 0: {w} vs {we}");
            }
        }
        assert_eq!(laws[1].control_implicit(&[0.0; 4], 1e-3), 0.0);
    }

    /// On the chain z^(r) = w sampled at a fixed step, the explicit law ends in a period-2
    /// oscillation of w about the origin (its gain on z_r is unbounded there): w changes
    /// sign every sample. With the top level implicit, the residual oscillation left by the
    /// (explicit) lower levels is millions of times smaller.
    #[test]
    fn implicit_top_level_shrinks_sampling_chattering() {
        let law = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap();
        let dt = 1e-2;
        let run = |implicit: bool| {
            let mut z = [0.3, -0.2, 0.1, 0.05];
            let (mut flips, mut amplitude) = (0, 0.0f64);
            let mut last = 0.0f64;
            for k in 0..20_000 {
                let w = if implicit { law.control_implicit(&z, dt) } else { law.control(&z) };
                if k >= 19_000 {
                    flips += (w * last < 0.0) as usize;
                    amplitude = amplitude.max(w.abs());
                }
                last = w;
                // Exact zero-order-hold solution of the chain over one step.
                let h = [dt, dt * dt / 2.0, dt * dt * dt / 6.0, dt.powi(4) / 24.0];
                z = [
                    z[0] + h[0] * z[1] + h[1] * z[2] + h[2] * z[3] + h[3] * w,
                    z[1] + h[0] * z[2] + h[1] * z[3] + h[2] * w,
                    z[2] + h[0] * z[3] + h[1] * w,
                    z[3] + h[0] * w,
                ];
            }
            (flips, amplitude)
        };
        let ((fe, ae), (_, ai)) = (run(false), run(true));
        assert!(fe >= 990, "explicit: {fe} sign changes of w in the last 1000 samples");
        assert!(ai < 1e-4 * ae, "residual |w|: implicit {ai:e}, explicit {ae:e}");
    }

    /// The binomial series of the implicit top level against powf on its range.
    #[test]
    fn binomial_series_matches_powf() {
        for p in [12.0 / 7.0, 11.0 / 8.0, 11.0 / 7.0, 2.0, 1.05, 5.3] {
            let b = Binomial::new(p);
            assert!(b.valid, "p = {p}");
            for i in -100..=100 {
                let t = i as f64 * (SERIES_T / 100.0);
                let want = (1.0 - t).powf(p) - 1.0;
                for got in [b.minus_one::<Unfused>(t), b.minus_one::<crate::num::Fused>(t)] {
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

    /// Along a slowly moving chain (as in a run), the law with its memory of exact powers and
    /// roots solves the top level's equation to the same rounding floor as a fresh
    /// evaluation, and its controls differ from the fresh ones only where that floor leaves
    /// the root undetermined; nothing accumulates over the 20 000 samples.
    #[test]
    fn the_law_with_memory_solves_the_same_equation() {
        let laws = [HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap(), HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap()];
        let mut states = [HongState::default(); 2];
        let (mut worst_res, mut worst_fresh, mut worst_rel, mut typical) = (0.0f64, 0.0f64, 0.0f64, Vec::new());
        for n in 0..20_000 {
            let t = n as f64 * 1e-3;
            // Decaying oscillations with sign changes, and noise at the 1e-9 level.
            let wiggle = 1e-9 * ((n * 7919 % 1000) as f64 / 500.0 - 1.0);
            let z = |k: usize| 0.3 * (-(0.2 + 0.1 * k as f64) * t).exp() * (1.3 * t + k as f64).cos() + wiggle;
            let (zv, zh) = ([z(0), z(1), z(2), 0.0], [z(3), z(4), z(5), z(6)]);
            let [sv, sh] = &mut states;
            let w = implicit_controls::<Unfused, 2>([&laws[0], &laws[1]], [sv, sh], [&zv[..3], &zh[..]], 1e-3);
            for (i, (law, z)) in laws.iter().zip([&zv[..3], &zh[..]]).enumerate() {
                let top = law.r - 1;
                let (b, e, g) = (law.beta[top], law.outer[top], law.gains[top]);
                let c = if top == 0 { 0.0 } else { spow(law.virtual_controls(z)[top - 1], b) };
                let residual = |w: f64| {
                    let xb = spow(z[top] + 1e-3 * w, b);
                    (spow(-w / g, 1.0 / e) - (xb - c)).abs() / (xb.abs() + c.abs())
                };
                let fresh = law.control_implicit(z, 1e-3);
                worst_res = worst_res.max(residual(w[i]));
                worst_fresh = worst_fresh.max(residual(fresh));
                let rel = (w[i] - fresh).abs() / fresh.abs().max(1e-300);
                worst_rel = worst_rel.max(rel);
                typical.push(rel);
            }
        }
        let (early, late) = (
            typical[..4000].iter().fold(0.0f64, |m, x| m.max(*x)),
            typical[typical.len() - 4000..].iter().fold(0.0f64, |m, x| m.max(*x)),
        );
        typical.sort_by(f64::total_cmp);
        let (median, p99) = (typical[typical.len() / 2], typical[typical.len() * 99 / 100]);
        // The residual is taken against c from the explicit chain, so it also carries that
        // chain's conditioning (level differences that nearly cancel): fresh evaluations
        // show the same size.
        assert!(
            worst_res <= 2.0 * worst_fresh + 1e-15,
            "residual {worst_res:e} against {worst_fresh:e} for fresh evaluations"
        );
        assert!(median <= 4.0 * f64::EPSILON && p99 <= 64.0 * f64::EPSILON, "median {median:e}, 99 % {p99:e}");
        assert!(
            late <= 10.0 * early.max(1e-15),
            "the difference grows: {early:e} in the first 2 s, {late:e} in the last 2 s"
        );
        eprintln!("law with memory: residual <= {worst_res:e} (fresh: {worst_fresh:e}); vs fresh: median {median:e}, 99 % {p99:e}, largest {worst_rel:e}; first 2 s {early:e}, last 2 s {late:e}");
    }

    /// Chain states whose powers overflow take the rescaled route in the implicit law too.
    #[test]
    fn implicit_law_handles_overflowing_levels() {
        let law = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap();
        for z in [[1e300, -1e299, 1e298, 1.0], [-1e280, 1e300, 0.0, -3.0], [1e308, 1e308, -1e308, 1e308]] {
            let (w, we) = (law.control_implicit(&z, 1e-3), law.control(&z));
            assert!(w.is_finite() && we.is_finite(), "{z:?}: {w} {we}");
            assert!(w * we >= 0.0 && w.abs() <= we.abs() * (1.0 + 1e-12), "{z:?}: {w} vs explicit {we}");
        }
    }
}

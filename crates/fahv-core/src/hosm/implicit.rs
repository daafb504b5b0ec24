//! The top level of Hong's law taken implicitly (docs/paper-deviations.md D22): the control
//! w solves w = w_r(z_1, ..., z_(r-1), z_r + dt w), the implicit Euler step of z_r' = w, by
//! safeguarded Halley steps. For speed the powers come from the last exact power of each kind
//! (`powers.rs`, kept between samples in [`HongState`]), several laws advance together, and
//! the iteration starts from the extrapolation of the last two roots.

use super::law::{spow_outer, HongLaw};
use super::powers::{in_series, pow_slope, spow_exact, Binomial, PowerNear};
use crate::num::{MulAdd, Unfused};

/// The top level's Halley steps at most (safeguarded, it converges in a few).
pub(super) const MAX_HALLEY_STEPS: usize = 60;

/// Binomial series of the implicit law's powers (see [`HongState`]): [z_k]^beta_k,
/// [d_(k-1)]^(outer_(k-1) beta_k) with the gain factor gains_(k-1)^beta_k, and the top
/// level's [d]^outer, (1 - t)^beta and [u]^(1/outer). Below the top the first level takes
/// none of them ([`first_level`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ImplicitSeries {
    pub(super) z_series: [Binomial; 4],
    pub(super) d_series: [Binomial; 4],
    pub(super) d_gain: [f64; 4],
    pub(super) top_outer: Binomial,
    pub(super) top_beta: Binomial,
    pub(super) top_inv_outer: Binomial,
}

impl ImplicitSeries {
    /// For the law of length `r` with gains `l`, exponents `beta` and outer exponents `outer`.
    pub(super) fn new(r: usize, l: &[f64; 4], beta: &[f64; 4], outer: &[f64; 4]) -> Self {
        let z_series = beta.map(Binomial::new);
        // d_0 and d_1 take no power: there is no d_0, and d_1's is the first level's product.
        let d_series: [Binomial; 4] =
            std::array::from_fn(|k| Binomial::new(if k <= 1 { 1.0 } else { outer[k - 1] * beta[k] }));
        let d_gain: [f64; 4] = std::array::from_fn(|k| if k == 0 { 0.0 } else { l[k - 1].powf(beta[k]) });
        let top_outer = Binomial::new(outer[r - 1]);
        let top_beta = Binomial::new(beta[r - 1]);
        let top_inv_outer = Binomial::new(1.0 / outer[r - 1]);
        ImplicitSeries { z_series, d_series, d_gain, top_outer, top_beta, top_inv_outer }
    }
}

/// [w_1]^beta_1 from z_1 and gains_0^beta_1, for a chain of two or more. With the
/// equal-degree exponents beta_0 = q_2 = 1 + p, outer_0 = 1 and beta_1 = (2 + p) / q_2 - 1
/// = 1 / (1 + p) (`HongLaw::new`, the only way to build a law), so
///   [w_1]^beta_1 = -gains_0^beta_1 [[z_1]^(1 + p)]^(1 / (1 + p)) = -gains_0^beta_1 z_1:
/// the first level takes no power (tested against the two powers).
#[inline(always)]
pub(super) fn first_level<T: Copy + std::ops::Neg<Output = T> + std::ops::Mul<Output = T>>(d_gain: T, z1: T) -> T {
    -d_gain * z1
}

impl HongLaw {
    /// The explicit control, [z_r]^beta and [w_r]^beta of the top level by the exact chain
    /// with its rescaled levels: for chain states whose powers overflow.
    #[cold]
    #[inline(never)]
    pub(super) fn exact_top_inputs(&self, z: &[f64]) -> (f64, f64, f64) {
        let top = self.r - 1;
        let mut prev = (0.0f64, f64::NEG_INFINITY);
        for (k, &zk) in z[..top].iter().enumerate() {
            let (wk, ln_wk, _, _) = self.level(k, zk, prev);
            prev = (wk, ln_wk);
        }
        let (explicit, _, zb, c) = self.level(top, z[top], prev);
        (explicit, zb, c)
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

/// What the implicit law keeps between samples: for each of its powers, the last point
/// where it was taken exactly. The chain states, the level differences and the top-level
/// root move by about 1e-4 of their size per 1-ms sample, so most powers follow from the
/// last exact one by a short series instead of an exp and an ln (docs/performance.md). A
/// power is taken exactly, and becomes the new base, when its argument has moved more than
/// 5 % from the base; the results do not drift, since every series starts from an exact power.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HongState {
    pub(super) z: [PowerNear; 4],
    pub(super) d: [PowerNear; 4],
    pub(super) outer: PowerNear,
    pub(super) top: PowerNear,
    /// The top level's roots u at the last two samples (0 where there is none).
    pub(super) roots: [f64; 2],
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
    mut states: [&mut HongState; N],
    z: [&[f64]; N],
    dt: f64,
) -> [f64; N] {
    let inputs = explicit_tops::<M, N>(laws, &mut states, z);
    // (Arrays are filled by loops: `array::from_fn` was left out of line, in baseline code.)
    let mut top: [Option<TopSolve>; N] = [const { None }; N];
    for j in 0..N {
        let (explicit, zbt, c) = inputs[j];
        top[j] = Some(TopSolve::new(laws[j], states[j], z[j][laws[j].r - 1], explicit, zbt, c, dt));
    }
    for _ in 0..MAX_HALLEY_STEPS {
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

/// Hong's law evaluated explicitly at every level (`law_step = "explicit"`), with the powers
/// from the last exact ones as the implicit law takes them: each result is the law's
/// explicit control to a few ulps, at a fraction of the exp and ln calls of
/// [`HongLaw::control`].
#[inline(always)]
pub fn explicit_controls<M: MulAdd, const N: usize>(
    laws: [&HongLaw; N],
    mut states: [&mut HongState; N],
    z: [&[f64]; N],
) -> [f64; N] {
    let inputs = explicit_tops::<M, N>(laws, &mut states, z);
    let mut w = [0.0; N];
    for j in 0..N {
        w[j] = inputs[j].0;
    }
    w
}

/// For each law, its top level's inputs: the explicit control -gains_r [d]^outer_r, [z_r]^beta_r
/// and c = [w_(r-1)]^beta_r, with the powers near their last exact ones (the caches in
/// `states` advance).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // k is the level: it indexes every per-level array
fn explicit_tops<M: MulAdd, const N: usize>(
    laws: [&HongLaw; N],
    states: &mut [&mut HongState; N],
    z: [&[f64]; N],
) -> [(f64, f64, f64); N] {
    let mut zb = [[0.0f64; 4]; N];
    // wb[j]: [w_k]^beta_k of the level being formed, from the first level's on (0 at r = 1).
    let mut wb = [0.0f64; N];
    for j in 0..N {
        let law = laws[j];
        // Below the top, [z_1]^beta_0 would enter only the first level, which takes no power.
        let below_top = usize::from(law.r > 1);
        for k in below_top..law.r {
            zb[j][k] = states[j].z[k].get::<M>(z[j][k], &law.implicit.z_series[k], |x| spow_exact(x, law.beta[k]));
        }
        if law.r > 1 {
            wb[j] = first_level(law.implicit.d_gain[1], z[j][0]);
        }
    }
    let levels = laws.iter().map(|l| l.r).max().unwrap_or(1);
    for k in 1..levels - 1 {
        for j in 0..N {
            let law = laws[j];
            if k + 1 < law.r {
                let (d, c) = (zb[j][k] - wb[j], law.outer[k] * law.beta[k + 1]);
                wb[j] = -law.implicit.d_gain[k + 1]
                    * states[j].d[k + 1].get::<M>(d, &law.implicit.d_series[k + 1], |x| spow_exact(x, c));
            }
        }
    }
    let mut out = [(0.0, 0.0, 0.0); N];
    for j in 0..N {
        let (law, z, top_k) = (laws[j], z[j], laws[j].r - 1);
        let (mut zbt, mut c) = (zb[j][top_k], wb[j]);
        let (d, e) = (zbt - c, law.outer[top_k]);
        let mut explicit = -law.gains[top_k]
            * if e == 1.0 || e == 0.5 {
                spow_outer(d, e)
            } else {
                states[j].outer.get::<M>(d, &law.implicit.top_outer, |x| spow_exact(x, e))
            };
        if !(explicit.is_finite() && c.is_finite() && zbt.is_finite()) && z[..=top_k].iter().all(|v| !v.is_nan()) {
            (explicit, zbt, c) = law.exact_top_inputs(z);
        }
        out[j] = (explicit, zbt, c);
    }
    out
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
    fn new(law: &'a HongLaw, state: &HongState, zr: f64, explicit: f64, zb: f64, c: f64, dt: f64) -> Self {
        let (cache, roots) = (state.top, state.roots);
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
        let series_ok = law.implicit.top_beta.valid && zr != 0.0 && d_e.is_finite();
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
        let near_explicit = if !trivial && d_e.is_finite() && law.implicit.top_inv_outer.valid {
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
            let series = &law.implicit.top_inv_outer;
            let tau = M::mul_add(-u, self.near_explicit.inv_base, 1.0);
            let v = if in_series(tau) {
                self.near_explicit.at::<M>(tau, series)
            } else {
                self.cache.get::<M>(u, series, |x| spow_exact(x, inv_e))
            };
            (v, inv_e * v * inv_u)
        };
        let d2u = due * (inv_e - 1.0) * inv_u; // d/du of due
        let (f, floor, xb_slope) = if self.series_ok && in_series(t) {
            let s1 = law.implicit.top_beta.minus_one::<M>(t);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hosm::spow;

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

    /// The explicit law with the cached powers gives the exact chain's control (`control`)
    /// to the rounding of the powers along a slowly moving chain, including its sign changes
    /// and jumps, and takes the rescaled route where the powers overflow.
    #[test]
    fn the_explicit_law_with_memory_is_the_explicit_law() {
        let laws = [HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap(), HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap()];
        let mut states = [HongState::default(); 2];
        let mut rel = Vec::new();
        for n in 0..20_000 {
            let t = n as f64 * 1e-3;
            let jump = if n % 5000 == 2500 { 0.7 } else { 1.0 };
            let z = |k: usize| jump * 0.3 * (-(0.2 + 0.1 * k as f64) * t).exp() * (1.3 * t + k as f64).cos();
            let (zv, zh) = ([z(0), z(1), z(2)], [z(3), z(4), z(5), z(6)]);
            let [sv, sh] = &mut states;
            let w = explicit_controls::<Unfused, 2>([&laws[0], &laws[1]], [sv, sh], [&zv[..], &zh[..]]);
            for (i, z) in [&zv[..], &zh[..]].into_iter().enumerate() {
                let want = laws[i].control(z);
                rel.push((w[i] - want).abs() / want.abs().max(1e-300));
            }
        }
        rel.sort_by(f64::total_cmp);
        let (median, p99) = (rel[rel.len() / 2], rel[rel.len() * 99 / 100]);
        assert!(median <= 4.0 * f64::EPSILON && p99 <= 64.0 * f64::EPSILON, "median {median:e}, 99 % {p99:e}");
        let z = [1e300, -1e299, 1e298, 1.0];
        let w = explicit_controls::<Unfused, 1>([&laws[1]], [&mut HongState::default()], [&z[..]])[0];
        assert!(w.is_finite() && w == laws[1].control(&z), "{w} vs {}", laws[1].control(&z));
    }

    /// The first level's [w_1]^beta_1 is linear in z_1 (`first_level`): against the law's own
    /// two powers, for chains of two to four and degrees across (-1/r, 0).
    #[test]
    fn first_level_is_linear_in_the_first_state() {
        for r in 2..=4 {
            for p in [-0.01, -0.1, -0.2, -0.9 / r as f64] {
                let law = HongLaw::new(&[0.2, 0.3, 0.5, 7.0][..r], p).unwrap();
                assert_eq!(law.outer[0], 1.0);
                assert!((law.beta[0] * law.beta[1] - 1.0).abs() <= 2.0 * f64::EPSILON, "r {r} p {p}");
                for z1 in [3.7e-9, -0.42, 1.0, -2.5e4, 1e-300, 0.0] {
                    let mut z = [0.0; 4];
                    z[0] = z1;
                    let two_powers = spow(law.virtual_controls(&z[..r])[0], law.beta[1]);
                    let linear = first_level(law.implicit.d_gain[1], z1);
                    // The two powers' own error grows with |ln z_1|.
                    let tol = (4.0 + 2.0 * z1.abs().ln().abs()) * f64::EPSILON * two_powers.abs();
                    assert!(
                        linear == two_powers || (linear - two_powers).abs() <= tol,
                        "r {r} p {p} z {z1}: {linear} vs {two_powers}"
                    );
                }
            }
        }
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

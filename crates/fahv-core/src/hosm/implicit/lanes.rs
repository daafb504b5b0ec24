//! [`implicit_controls`](super::implicit_controls) for four runs side by side (`num::lanes`),
//! with each lane's bits those of its run alone.
//!
//! The branchy parts are taken lane by lane: a power whose argument left its series range
//! is taken exactly, by the scalar `PowerNear::get`, in that lane only (the series is
//! evaluated in every lane and the exact lanes overwrite it); each Halley iteration runs in
//! the lanes not yet final, and a final lane is frozen (masked writes), so the iteration
//! runs to the slowest lane without changing the others. The start of the iteration
//! (`TopSolve::new`, straight-line code once per sample) is the scalar one, lane by lane.

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array
#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN takes the exact branch, as in the scalar code

use super::{HongState, TopSolve};
use crate::hosm::law::{spow_outer, HongLaw};
use crate::hosm::powers::{pow_slope, spow_exact, Binomial, PowerNear, SERIES_T};
use crate::num::lanes::{F64x4, LANES};
use crate::num::MulAdd;

/// Four lanes' `PowerNear`.
#[derive(Clone, Copy, Debug)]
struct Near4 {
    inv_base: F64x4,
    pow: F64x4,
}

impl Near4 {
    fn pack(p: [PowerNear; LANES]) -> Self {
        Near4 { inv_base: F64x4(p.map(|p| p.inv_base)), pow: F64x4(p.map(|p| p.pow)) }
    }

    #[inline(always)]
    fn lane(&self, i: usize) -> PowerNear {
        PowerNear { inv_base: self.inv_base.0[i], pow: self.pow.0[i] }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, p: PowerNear) {
        (self.inv_base.0[i], self.pow.0[i]) = (p.inv_base, p.pow);
    }

    #[inline(always)]
    fn at<M: MulAdd>(&self, tau: F64x4, series: &Binomial) -> F64x4 {
        F64x4::mul_add::<M>(self.pow, series.minus_one_by::<M, F64x4>(tau), self.pow)
    }

    /// `PowerNear::get` of [x]^c in every lane.
    #[inline(always)]
    fn get<M: MulAdd>(&mut self, x: F64x4, series: &Binomial, c: f64) -> F64x4 {
        let tau = F64x4::mul_add::<M>(-x, self.inv_base, F64x4::splat(1.0));
        let mut r = self.at::<M>(tau, series);
        for i in 0..LANES {
            if !(tau.0[i].abs() <= SERIES_T) {
                let mut p = self.lane(i);
                r.0[i] = p.get::<M>(x.0[i], series, |x| spow_exact(x, c));
                self.set(i, p);
            }
        }
        r
    }
}

/// Four lanes' [`HongState`] of one law.
#[derive(Clone, Copy, Debug)]
pub struct HongLanes {
    z: [Near4; 4],
    d: [Near4; 4],
    outer: Near4,
    top: Near4,
    roots: [F64x4; 2],
}

impl HongLanes {
    /// The lanes of the states `s`.
    pub fn pack(s: [&HongState; LANES]) -> Self {
        let near = |f: &dyn Fn(&HongState) -> PowerNear| Near4::pack(s.map(f));
        HongLanes {
            z: std::array::from_fn(|k| near(&|h| h.z[k])),
            d: std::array::from_fn(|k| near(&|h| h.d[k])),
            outer: near(&|h| h.outer),
            top: near(&|h| h.top),
            roots: [F64x4(s.map(|h| h.roots[0])), F64x4(s.map(|h| h.roots[1]))],
        }
    }

    /// Lane `to` becomes a copy of lane `from`.
    pub fn copy_lane(&mut self, from: usize, to: usize) {
        for n in self.z.iter_mut().chain(self.d.iter_mut()).chain([&mut self.outer, &mut self.top]) {
            let p = n.lane(from);
            n.set(to, p);
        }
        for r in &mut self.roots {
            r.0[to] = r.0[from];
        }
    }
}

/// [`implicit_controls`](super::implicit_controls) lane by lane: lane i of the result has the
/// bits of the scalar function on lane i of `z` and of the states.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // k is the level: it indexes every per-level array
pub fn implicit_controls_lanes<M: MulAdd, const N: usize>(
    laws: [&HongLaw; N],
    states: [&mut HongLanes; N],
    z: [&[F64x4]; N],
    dt: f64,
) -> [F64x4; N] {
    let zero = F64x4::splat(0.0);
    let mut zb = [[zero; 4]; N];
    for j in 0..N {
        let law = laws[j];
        for k in 0..law.r {
            zb[j][k] = states[j].z[k].get::<M>(z[j][k], &law.implicit.z_series[k], law.beta[k]);
        }
    }
    let mut wb = [zero; N];
    let levels = laws.iter().map(|l| l.r).max().unwrap_or(1);
    for k in 0..levels - 1 {
        for j in 0..N {
            let law = laws[j];
            if k + 1 < law.r {
                let (d, c) = (zb[j][k] - wb[j], law.outer[k] * law.beta[k + 1]);
                wb[j] = F64x4::splat(-law.implicit.d_gain[k + 1])
                    * states[j].d[k + 1].get::<M>(d, &law.implicit.d_series[k + 1], c);
            }
        }
    }
    let mut tops: [Option<TopLanes>; N] = [const { None }; N];
    for j in 0..N {
        let (law, top_k) = (laws[j], laws[j].r - 1);
        let (mut zbt, mut c) = (zb[j][top_k], wb[j]);
        let (d, e) = (zbt - c, law.outer[top_k]);
        let power = if e == 1.0 || e == 0.5 {
            d.map(|x| spow_outer(x, e))
        } else {
            states[j].outer.get::<M>(d, &law.implicit.top_outer, e)
        };
        let mut explicit = F64x4::splat(-law.gains[top_k]) * power;
        for i in 0..LANES {
            let zi: [f64; 4] = std::array::from_fn(|k| if k < law.r { z[j][k].0[i] } else { 0.0 });
            if !(explicit.0[i].is_finite() && c.0[i].is_finite() && zbt.0[i].is_finite())
                && zi[..=top_k].iter().all(|v| !v.is_nan())
            {
                (explicit.0[i], zbt.0[i], c.0[i]) = law.exact_top_inputs(&zi[..law.r]);
            }
        }
        tops[j] = Some(TopLanes::new(law, states[j], z[j][top_k], explicit, zbt, c, dt));
    }
    for _ in 0..60 {
        let mut all_done = true;
        for t in tops.iter_mut().flatten() {
            if !t.done.iter().all(|d| *d) {
                t.step::<M>();
            }
            all_done &= t.done.iter().all(|d| *d);
        }
        if all_done {
            break;
        }
    }
    let mut w = [zero; N];
    for (j, t) in tops.iter().enumerate() {
        if let Some(t) = t {
            let s = &mut *states[j];
            s.top = t.cache;
            let u = F64x4::splat(0.0).select(t.trivial.map(|x| !x), t.u);
            s.roots = [u, s.roots[0].select(t.trivial, zero)];
            w[j] = (F64x4::splat(-t.law.gains[t.law.r - 1]) * t.u).select(t.trivial, t.explicit);
        }
    }
    w
}

/// Four lanes' `TopSolve` of one law.
struct TopLanes<'a> {
    law: &'a HongLaw,
    explicit: F64x4,
    trivial: [bool; LANES],
    zr: F64x4,
    zb: F64x4,
    c: F64x4,
    d_e: F64x4,
    k_t: F64x4,
    dt: f64,
    series_ok: [bool; LANES],
    near_explicit: Near4,
    cache: Near4,
    u: F64x4,
    lo: F64x4,
    hi: F64x4,
    done: [bool; LANES],
}

impl<'a> TopLanes<'a> {
    /// `TopSolve::new` lane by lane (filled by loops: `array::from_fn` stayed out of line).
    #[inline(always)]
    fn new(law: &'a HongLaw, s: &HongLanes, zr: F64x4, explicit: F64x4, zb: F64x4, c: F64x4, dt: f64) -> Self {
        let (z, no) = (F64x4::splat(0.0), [false; LANES]);
        let near = Near4 { inv_base: z, pow: z };
        let mut t = TopLanes {
            law,
            explicit: z,
            trivial: no,
            zr: z,
            zb: z,
            c: z,
            d_e: z,
            k_t: z,
            dt,
            series_ok: no,
            near_explicit: near,
            cache: near,
            u: z,
            lo: z,
            hi: z,
            done: no,
        };
        for i in 0..LANES {
            let st = HongState { top: s.top.lane(i), roots: [s.roots[0].0[i], s.roots[1].0[i]], ..Default::default() };
            let l = TopSolve::new(law, &st, zr.0[i], explicit.0[i], zb.0[i], c.0[i], dt);
            t.explicit.0[i] = l.explicit;
            t.trivial[i] = l.trivial;
            t.zr.0[i] = l.zr;
            t.zb.0[i] = l.zb;
            t.c.0[i] = l.c;
            t.d_e.0[i] = l.d_e;
            t.k_t.0[i] = l.k_t;
            t.series_ok[i] = l.series_ok;
            t.near_explicit.set(i, l.near_explicit);
            t.cache.set(i, l.cache);
            t.u.0[i] = l.u;
            t.lo.0[i] = l.lo;
            t.hi.0[i] = l.hi;
            t.done[i] = l.done;
        }
        t
    }

    /// `TopSolve::phi` in every lane; the exact powers only in the `active` lanes.
    #[inline(always)]
    fn phi<M: MulAdd>(&mut self, u: F64x4, active: [bool; LANES]) -> (F64x4, F64x4, F64x4, F64x4) {
        let law = self.law;
        let top = law.r - 1;
        let (b, e, g) = (law.beta[top], law.outer[top], law.gains[top]);
        let (one, zb, k_t) = (F64x4::splat(1.0), self.zb, self.k_t);
        let inv_e = 1.0 / e;
        let t = k_t * u;
        let (inv_u, inv_omt) = ((one / u).select(u.test(|v| v == 0.0), F64x4::splat(0.0)), one / (one - t));
        let (ue, due) = if inv_e == 1.0 {
            (u, one)
        } else if inv_e == 2.0 {
            (u * u.abs(), F64x4::splat(2.0) * u.abs())
        } else {
            let series = &law.implicit.top_inv_outer;
            let tau = F64x4::mul_add::<M>(-u, self.near_explicit.inv_base, one);
            let mut v = self.near_explicit.at::<M>(tau, series);
            for i in 0..LANES {
                if active[i] && !(tau.0[i].abs() <= SERIES_T) {
                    let mut p = self.cache.lane(i);
                    v.0[i] = p.get::<M>(u.0[i], series, |x| spow_exact(x, inv_e));
                    self.cache.set(i, p);
                }
            }
            (v, F64x4::splat(inv_e) * v * inv_u)
        };
        let d2u = due * (inv_e - 1.0) * inv_u;
        let s1 = law.implicit.top_beta.minus_one_by::<M, F64x4>(t);
        let mut slope = zb * b * k_t * (s1 + 1.0) * inv_omt;
        let mut f = F64x4::mul_add::<M>(-zb, s1, ue - self.d_e);
        let eps4 = 4.0 * f64::EPSILON;
        let mut floor = (ue.abs() + self.d_e.abs() + (zb * s1).abs()) * eps4;
        for i in 0..LANES {
            if active[i] && !(self.series_ok[i] && t.0[i].abs() <= SERIES_T) {
                let (xb, dxb) = pow_slope(self.zr.0[i] - self.dt * g * u.0[i], b);
                f.0[i] = ue.0[i] + self.c.0[i] - xb;
                floor.0[i] = eps4 * (ue.0[i].abs() + self.c.0[i].abs() + xb.abs());
                slope.0[i] = self.dt * g * dxb;
            }
        }
        let d2x = -slope * (b - 1.0) * k_t * inv_omt;
        (f, due + slope, d2u + d2x, floor)
    }

    /// One safeguarded Halley step (`TopSolve::step`) in the lanes not yet final.
    #[inline(always)]
    fn step<M: MulAdd>(&mut self) {
        let active = self.done.map(|d| !d);
        let u = self.u;
        let (f, df, d2f, floor) = self.phi::<M>(u, active);
        let two = F64x4::splat(2.0);
        let halley = two * f * df / F64x4::mul_add::<M>(two * df, df, -(f * d2f));
        let hfd = halley * f * df;
        let newton = f / df;
        let mut step = newton;
        for i in 0..LANES {
            if halley.0[i].is_finite() && hfd.0[i] > 0.0 {
                step.0[i] = halley.0[i];
            }
        }
        let next = u - step;
        for i in 0..LANES {
            if !active[i] || f.0[i].abs() <= floor.0[i] {
                self.done[i] |= active[i];
                continue;
            }
            if f.0[i] > 0.0 {
                self.hi.0[i] = u.0[i];
            } else {
                self.lo.0[i] = u.0[i];
            }
            if step.0[i].abs() <= 1e-6 * u.0[i].abs() {
                self.u.0[i] = next.0[i];
                self.done[i] = true;
                continue;
            }
            let (lo, hi) = (self.lo.0[i], self.hi.0[i]);
            self.u.0[i] = if next.0[i] > lo && next.0[i] < hi { next.0[i] } else { 0.5 * (lo + hi) };
            self.done[i] = lo == hi;
        }
    }
}

//! Hong's law for several runs at once (the batched loop, `sim::lanes`): one chain of each of
//! `W` runs, each lane with its own gains, exponents and memory ([`HongState`]), evaluated
//! in [`F64xN`] lanes. Each lane's control has the bits [`implicit_controls`] (or
//! [`explicit_controls`]) gives that run alone.
//!
//! The law's branches are taken so that the common case is straight-line vector code:
//! - a cached power takes its series in every lane; the lanes whose argument left the
//!   series' range (its exact power, which becomes the new base) are redone one by one by
//!   the scalar code, behind one test of all the lanes;
//! - the top level's Halley iteration runs to the slowest lane; a lane whose iterate is
//!   final is frozen by masks (its cache and iterate no longer change), so every lane takes
//!   exactly the steps it takes alone;
//! - the direct form of the top equation (large steps) and the rescaled chain (overflowing
//!   powers) are scalar, lane by lane, behind one test.
//!
//! Laws whose exponents call for different kinds of top-level power in different lanes
//! (see [`Kinds`]) are not batched here: [`HongLanes::new`] returns None and the caller
//! evaluates the laws one by one.
//!
//! [`implicit_controls`]: super::implicit_controls
//! [`explicit_controls`]: super::explicit_controls

#![allow(clippy::needless_range_loop)] // i is the lane, k the level: they index arrays

use super::implicit::{first_level, HongState, MAX_HALLEY_STEPS};
use super::law::HongLaw;
use super::powers::{in_series, pow_slope, series_minus_one, spow_exact, Binomial, PowerNear, SERIES};
use crate::num::lanes::{F64xN, Mask};
use crate::num::MulAdd;

/// How the top level takes a power whose exponent may be 1 or 2 (or 1 or 1/2): the scalar
/// law branches on the exponent, so the lanes must agree on the branch.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    One,
    Special,
    General,
}

/// The branches of the top level that depend only on the law: the outer power [d]^e
/// (e = 1, 1/2 or general) and the inverse power [u]^(1/e) (1/e = 1, 2 or general).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Kinds {
    outer: Kind,
    inverse: Kind,
}

impl Kinds {
    fn of(law: &HongLaw) -> Self {
        let e = law.outer[law.r - 1];
        let inv_e = 1.0 / e;
        let kind = |x: f64, special: f64| {
            if x == 1.0 {
                Kind::One
            } else if x == special {
                Kind::Special
            } else {
                Kind::General
            }
        };
        Kinds { outer: kind(e, 0.5), inverse: kind(inv_e, 2.0) }
    }
}

/// A binomial series with each lane's coefficients (and each lane's scalar series, for the
/// lanes the scalar code redoes).
#[derive(Clone, Copy, Debug)]
struct Series<const W: usize> {
    coef: [F64xN<W>; SERIES],
    valid: Mask<W>,
    scalar: [Binomial; W],
}

impl<const W: usize> Series<W> {
    fn new(b: [&Binomial; W]) -> Self {
        Series {
            coef: std::array::from_fn(|k| F64xN(std::array::from_fn(|i| b[i].coef[k]))),
            valid: Mask::from_fn(|i| b[i].valid),
            scalar: b.map(|s| *s),
        }
    }

    #[inline(always)]
    fn minus_one<M: MulAdd>(&self, t: F64xN<W>) -> F64xN<W> {
        series_minus_one::<M, F64xN<W>>(&self.coef, t)
    }
}

/// The lanes' [`PowerNear`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PowersNear<const W: usize> {
    inv_base: F64xN<W>,
    pow: F64xN<W>,
}

impl<const W: usize> PowersNear<W> {
    fn lane(&self, i: usize) -> PowerNear {
        PowerNear { inv_base: self.inv_base.0[i], pow: self.pow.0[i] }
    }

    fn set_lane(&mut self, i: usize, p: PowerNear) {
        (self.inv_base.0[i], self.pow.0[i]) = (p.inv_base, p.pow);
    }

    #[inline(always)]
    fn tau<M: MulAdd>(&self, x: F64xN<W>) -> F64xN<W> {
        F64xN::mul_add::<M>(-x, self.inv_base, F64xN::splat(1.0))
    }

    #[inline(always)]
    fn at<M: MulAdd>(&self, tau: F64xN<W>, s: &Series<W>) -> F64xN<W> {
        F64xN::mul_add::<M>(self.pow, s.minus_one::<M>(tau), self.pow)
    }

    /// `PowerNear::get` in every lane: the series where |tau| <= SERIES_T in all lanes, else
    /// the scalar `get` (exact power and new base) in the lanes outside the range.
    #[inline(always)]
    fn get<M: MulAdd>(&mut self, x: F64xN<W>, s: &Series<W>, exact: &dyn Fn(usize, f64) -> f64) -> F64xN<W> {
        let tau = self.tau::<M>(x);
        let r = self.at::<M>(tau, s);
        if tau.all(in_series) {
            return r;
        }
        self.get_outside(x, tau, r, s, exact)
    }

    #[cold]
    #[inline(never)]
    fn get_outside(
        &mut self,
        x: F64xN<W>,
        tau: F64xN<W>,
        mut r: F64xN<W>,
        s: &Series<W>,
        exact: &dyn Fn(usize, f64) -> f64,
    ) -> F64xN<W> {
        // The scalar `get` of these lanes takes its exact branch (its tau is this tau).
        for i in 0..W {
            if !in_series(tau.0[i]) {
                let mut p = self.lane(i);
                r.0[i] = p.retake(x.0[i], &s.scalar[i], |v| exact(i, v));
                self.set_lane(i, p);
            }
        }
        r
    }
}

/// The lanes' [`HongState`], kept by the batch between samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HongStates<const W: usize> {
    z: [PowersNear<W>; 4],
    d: [PowersNear<W>; 4],
    outer: PowersNear<W>,
    top: PowersNear<W>,
    roots: [F64xN<W>; 2],
}

impl<const W: usize> HongStates<W> {
    /// Lane `i` as the single-run state.
    pub fn lane(&self, i: usize) -> HongState {
        HongState {
            z: std::array::from_fn(|k| self.z[k].lane(i)),
            d: std::array::from_fn(|k| self.d[k].lane(i)),
            outer: self.outer.lane(i),
            top: self.top.lane(i),
            roots: [self.roots[0].0[i], self.roots[1].0[i]],
        }
    }
}

/// The lanes' laws for one chain (the same length and [`Kinds`] in every lane).
pub struct HongLanes<const W: usize> {
    laws: [HongLaw; W],
    r: usize,
    kinds: Kinds,
    gains: [F64xN<W>; 4],
    beta: [F64xN<W>; 4],
    outer: [F64xN<W>; 4],
    d_gain: [F64xN<W>; 4],
    z_series: [Series<W>; 4],
    d_series: [Series<W>; 4],
    top_outer: Series<W>,
    top_beta: Series<W>,
    top_inv_outer: Series<W>,
}

impl<const W: usize> HongLanes<W> {
    /// The lanes' laws, or None where they cannot share the vector code (different
    /// chain lengths or top-level branches).
    pub fn new(laws: [&HongLaw; W]) -> Option<Self> {
        let (r, kinds) = (laws[0].r, Kinds::of(laws[0]));
        if laws.iter().any(|l| l.r != r || Kinds::of(l) != kinds) {
            return None;
        }
        let per = |f: &dyn Fn(&HongLaw) -> f64| F64xN(std::array::from_fn(|i| f(laws[i])));
        let series = |f: &dyn Fn(&HongLaw) -> &Binomial| Series::new(std::array::from_fn(|i| f(laws[i])));
        Some(HongLanes {
            laws: laws.map(|l| *l),
            r,
            kinds,
            gains: std::array::from_fn(|k| per(&|l| l.gains[k])),
            beta: std::array::from_fn(|k| per(&|l| l.beta[k])),
            outer: std::array::from_fn(|k| per(&|l| l.outer[k])),
            d_gain: std::array::from_fn(|k| per(&|l| l.implicit.d_gain[k])),
            z_series: std::array::from_fn(|k| series(&|l| &l.implicit.z_series[k])),
            d_series: std::array::from_fn(|k| series(&|l| &l.implicit.d_series[k])),
            top_outer: series(&|l| &l.implicit.top_outer),
            top_beta: series(&|l| &l.implicit.top_beta),
            top_inv_outer: series(&|l| &l.implicit.top_inv_outer),
        })
    }

    /// [`super::implicit_controls`] of the lanes (`z[k]`: the chain's level k in every
    /// lane). A lane's result and memory depend on that lane's inputs and memory alone.
    #[inline(always)]
    pub fn implicit<M: MulAdd>(&self, st: &mut HongStates<W>, z: &[F64xN<W>; 4], dt: f64) -> F64xN<W> {
        let mut top = self.top_solve::<M>(st, z, dt);
        for _ in 0..MAX_HALLEY_STEPS {
            if top.done.all() {
                break;
            }
            top.step::<M>();
        }
        self.solved(st, top)
    }

    /// [`HongLanes::implicit`] of two laws (a run's V and h chains) together, Halley step by
    /// Halley step, so that their independent chains of dependent operations overlap, as in
    /// the single-run law. Each law takes the steps it takes alone: the same bits.
    #[inline(always)]
    pub fn implicit_pair<M: MulAdd>(
        laws: [&Self; 2],
        [sa, sb]: [&mut HongStates<W>; 2],
        z: [&[F64xN<W>; 4]; 2],
        dt: f64,
    ) -> [F64xN<W>; 2] {
        let (mut a, mut b) = (laws[0].top_solve::<M>(sa, z[0], dt), laws[1].top_solve::<M>(sb, z[1], dt));
        for _ in 0..MAX_HALLEY_STEPS {
            let (a_done, b_done) = (a.done.all(), b.done.all());
            if a_done && b_done {
                break;
            }
            if !a_done {
                a.step::<M>();
            }
            if !b_done {
                b.step::<M>();
            }
        }
        [laws[0].solved(sa, a), laws[1].solved(sb, b)]
    }

    /// The top level's equation of every lane, ready for its Halley steps.
    #[inline(always)]
    fn top_solve<M: MulAdd>(&self, st: &mut HongStates<W>, z: &[F64xN<W>; 4], dt: f64) -> TopLanes<'_, W> {
        let (explicit, zb, c) = self.explicit_tops::<M>(st, z);
        TopLanes::new(self, st, z[self.r - 1], explicit, zb, c, dt)
    }

    /// The control from the solved top level, its cache and roots kept in `st`.
    #[inline(always)]
    fn solved(&self, st: &mut HongStates<W>, top: TopLanes<'_, W>) -> F64xN<W> {
        st.top = top.cache;
        let keep = top.trivial;
        st.roots = [top.u.select(keep, F64xN::splat(0.0)), st.roots[0].select(keep, F64xN::splat(0.0))];
        (-self.gains[self.r - 1] * top.u).select(keep, top.explicit)
    }

    /// [`super::explicit_controls`] of the lanes.
    #[inline(always)]
    pub fn explicit<M: MulAdd>(&self, st: &mut HongStates<W>, z: &[F64xN<W>; 4]) -> F64xN<W> {
        self.explicit_tops::<M>(st, z).0
    }

    /// `explicit_tops` of `implicit.rs` in every lane.
    #[inline(always)]
    fn explicit_tops<M: MulAdd>(&self, st: &mut HongStates<W>, z: &[F64xN<W>; 4]) -> (F64xN<W>, F64xN<W>, F64xN<W>) {
        let laws = &self.laws;
        let mut zb = [F64xN::splat(0.0); 4];
        // As in `implicit.rs`: the first level below the top takes no power (`first_level`).
        for k in usize::from(self.r > 1)..self.r {
            zb[k] = st.z[k].get::<M>(z[k], &self.z_series[k], &|i, x| spow_exact(x, laws[i].beta[k]));
        }
        let mut wb = F64xN::splat(0.0);
        if self.r > 1 {
            wb = first_level(self.d_gain[1], z[0]);
        }
        for k in 1..self.r - 1 {
            let d = zb[k] - wb;
            let pow = st.d[k + 1]
                .get::<M>(d, &self.d_series[k + 1], &|i, x| spow_exact(x, laws[i].outer[k] * laws[i].beta[k + 1]));
            wb = -self.d_gain[k + 1] * pow;
        }
        let top = self.r - 1;
        let (zbt, c) = (zb[top], wb);
        let d = zbt - c;
        let outer = match self.kinds.outer {
            Kind::One => d,
            Kind::Special => d.map(|x| x.abs().sqrt().copysign(x)),
            Kind::General => st.outer.get::<M>(d, &self.top_outer, &|i, x| spow_exact(x, laws[i].outer[top])),
        };
        let explicit = -self.gains[top] * outer;
        let finite = explicit.test(f64::is_finite).and(c.test(f64::is_finite)).and(zbt.test(f64::is_finite));
        if finite.all() {
            return (explicit, zbt, c);
        }
        self.exact_tops(z, explicit, zbt, c, finite)
    }

    /// The lanes whose top inputs overflowed, by the scalar law's exact chain.
    #[cold]
    #[inline(never)]
    fn exact_tops(
        &self,
        z: &[F64xN<W>; 4],
        mut explicit: F64xN<W>,
        mut zbt: F64xN<W>,
        mut c: F64xN<W>,
        finite: Mask<W>,
    ) -> (F64xN<W>, F64xN<W>, F64xN<W>) {
        for i in 0..W {
            let zi: [f64; 4] = std::array::from_fn(|k| z[k].0[i]);
            if !finite.lane(i) && zi[..self.r].iter().all(|v| !v.is_nan()) {
                (explicit.0[i], zbt.0[i], c.0[i]) = self.laws[i].exact_top_inputs(&zi[..self.r]);
            }
        }
        (explicit, zbt, c)
    }
}

/// `TopSolve` of `implicit.rs` in every lane.
struct TopLanes<'l, const W: usize> {
    lanes: &'l HongLanes<W>,
    explicit: F64xN<W>,
    trivial: Mask<W>,
    zr: F64xN<W>,
    zb: F64xN<W>,
    c: F64xN<W>,
    d_e: F64xN<W>,
    k_t: F64xN<W>,
    dt: f64,
    series_ok: Mask<W>,
    near_explicit: PowersNear<W>,
    cache: PowersNear<W>,
    u: F64xN<W>,
    lo: F64xN<W>,
    hi: F64xN<W>,
    done: Mask<W>,
}

impl<'l, const W: usize> TopLanes<'l, W> {
    #[inline(always)]
    fn new(
        lanes: &'l HongLanes<W>,
        st: &HongStates<W>,
        zr: F64xN<W>,
        explicit: F64xN<W>,
        zb: F64xN<W>,
        c: F64xN<W>,
        dt: f64,
    ) -> Self {
        let (cache, roots) = (st.top, st.roots);
        let top = lanes.r - 1;
        let (b, e, g) = (lanes.beta[top], lanes.outer[top], lanes.gains[top]);
        let zero = F64xN::splat(0.0);
        let u_e = -explicit / g;
        let d_e = zb - c;
        let k_t = F64xN::splat(dt) * g / zr;
        let series_ok = lanes.top_beta.valid.and(zr.test(|v| v != 0.0)).and(d_e.test(f64::is_finite));
        let positive = u_e.test(|v| v > 0.0);
        let (lo, hi) = (u_e.select(positive, zero), zero.select(positive, u_e));
        let lin = e * (u_e / d_e) * zb * b * k_t + 1.0;
        let mut u = u_e.select(lin.test(|v| v.is_finite() && v >= 1.0), u_e / lin);
        let predicted = roots[0] * 2.0 - roots[1];
        let extrapolate =
            roots[1].test(|v| v != 0.0).and(predicted.test2(lo, |p, l| p > l).and(predicted.test2(hi, |p, h| p < h)));
        u = u.select(extrapolate, predicted);
        let inputs_ok = u_e.test(f64::is_finite).and(c.test(f64::is_finite)).and(zb.test(f64::is_finite));
        let trivial = u_e.test(|v| v == 0.0).or(!inputs_ok.and(Mask::splat(dt > 0.0)));
        let near = (!trivial).and(d_e.test(f64::is_finite)).and(lanes.top_inv_outer.valid);
        let near_explicit =
            PowersNear { inv_base: zero.select(near, u_e.map(|v| 1.0 / v)), pow: zero.select(near, d_e) };
        TopLanes {
            lanes,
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

    /// `TopSolve::phi` in every lane (the cache of [u]^(1/e) changes only in `active` lanes).
    #[inline(always)]
    fn phi<M: MulAdd>(&mut self, u: F64xN<W>, active: Mask<W>) -> (F64xN<W>, F64xN<W>, F64xN<W>, F64xN<W>) {
        let l = self.lanes;
        let top = l.r - 1;
        let (b, e) = (l.beta[top], l.outer[top]);
        let (zb, k_t) = (self.zb, self.k_t);
        let one = F64xN::splat(1.0);
        let inv_e = one / e;
        let t = k_t * u;
        let inv_u = (one / u).select(u.test(|v| v == 0.0), F64xN::splat(0.0));
        let inv_omt = one / (one - t);
        let (ue, due) = match l.kinds.inverse {
            Kind::One => (u, one),
            Kind::Special => (u * u.abs(), u.abs() * 2.0),
            Kind::General => {
                let tau = self.near_explicit.tau::<M>(u);
                let near = self.near_explicit.at::<M>(tau, &l.top_inv_outer);
                let v = if tau.all(in_series) { near } else { self.inverse_outside::<M>(u, tau, near, active) };
                (v, inv_e * v * inv_u)
            }
        };
        let d2u = due * (inv_e - 1.0) * inv_u;
        let s1 = l.top_beta.minus_one::<M>(t);
        let slope = zb * b * k_t * (s1 + 1.0) * inv_omt;
        let mut f = F64xN::mul_add::<M>(-zb, s1, ue - self.d_e);
        let mut floor = (ue.abs() + self.d_e.abs() + (zb * s1).abs()) * (4.0 * f64::EPSILON);
        let mut xb_slope = slope;
        let series = self.series_ok.and(t.test(in_series));
        if !series.all() {
            self.direct(u, ue, series, &mut f, &mut floor, &mut xb_slope);
        }
        let d2x = -xb_slope * (b - 1.0) * k_t * inv_omt;
        (f, due + xb_slope, d2u + d2x, floor)
    }

    /// [u]^(1/e) in the lanes where u is far from the explicit value: the cache, exact in
    /// the active lanes that left its range.
    #[inline(always)]
    fn inverse_outside<M: MulAdd>(&mut self, u: F64xN<W>, tau: F64xN<W>, mut v: F64xN<W>, active: Mask<W>) -> F64xN<W> {
        let l = self.lanes;
        for i in 0..W {
            if in_series(tau.0[i]) {
                continue;
            }
            let law = l.laws[i];
            let inv_e = 1.0 / law.outer[law.r - 1];
            let mut p = self.cache.lane(i);
            v.0[i] = p.get::<M>(u.0[i], &l.top_inv_outer.scalar[i], |x| spow_exact(x, inv_e));
            if active.lane(i) {
                self.cache.set_lane(i, p);
            }
        }
        v
    }

    /// The direct form of the top equation in the lanes where the series does not serve.
    #[cold]
    #[inline(never)]
    fn direct(
        &self,
        u: F64xN<W>,
        ue: F64xN<W>,
        series: Mask<W>,
        f: &mut F64xN<W>,
        floor: &mut F64xN<W>,
        slope: &mut F64xN<W>,
    ) {
        let l = self.lanes;
        for i in 0..W {
            if series.lane(i) {
                continue;
            }
            let law = l.laws[i];
            let top = law.r - 1;
            let (b, g) = (law.beta[top], law.gains[top]);
            let (xb, dxb) = pow_slope(self.zr.0[i] - self.dt * g * u.0[i], b);
            let (ue, c) = (ue.0[i], self.c.0[i]);
            f.0[i] = ue + c - xb;
            floor.0[i] = 4.0 * f64::EPSILON * (ue.abs() + c.abs() + xb.abs());
            slope.0[i] = self.dt * g * dxb;
        }
    }

    /// One safeguarded Halley step in the lanes not yet final.
    #[inline(always)]
    fn step<M: MulAdd>(&mut self) {
        let active = !self.done;
        let u = self.u;
        let (f, df, d2f, floor) = self.phi::<M>(u, active);
        let final_now = f.test2(floor, |f, fl| f.abs() <= fl);
        let moving = active.and(!final_now);
        let positive = f.test(|v| v > 0.0);
        self.hi = self.hi.select(moving.and(positive), u);
        self.lo = self.lo.select(moving.and(!positive), u);
        let halley = f * 2.0 * df / F64xN::mul_add::<M>(df * 2.0, df, -(f * d2f));
        let use_halley = halley.test(f64::is_finite).and((halley * f * df).test(|v| v > 0.0));
        let step = (f / df).select(use_halley, halley);
        let small = step.test2(u, |s, u| s.abs() <= 1e-6 * u.abs());
        let next = u - step;
        let inside = next.test2(self.lo, |n, l| n > l).and(next.test2(self.hi, |n, h| n < h));
        let bisect = (self.lo + self.hi) * 0.5;
        let safeguarded = bisect.select(inside, next);
        let moved = safeguarded.select(small, next);
        self.u = u.select(moving, moved);
        let collapsed = self.lo.test2(self.hi, |l, h| l == h);
        self.done = self.done.or(final_now).or(moving.and(small.or(collapsed)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hosm::{explicit_controls, implicit_controls};
    use crate::num::{Fused, Unfused};

    /// Four (and eight) lanes with their own laws along trajectories that cross zero, jump,
    /// overflow and stall give, sample by sample, the bits of each law evaluated alone, with
    /// the same memory afterwards.
    #[test]
    fn lanes_have_the_bits_of_each_law_alone() {
        check::<Unfused, 4>(true);
        check::<Fused, 4>(true);
        check::<Fused, 4>(false);
        check::<Fused, 8>(true);
    }

    fn check<M: MulAdd, const W: usize>(implicit: bool) {
        let four = [[0.2, 0.3, 0.5, 7.0], [0.25, 0.3, 0.6, 6.0], [0.2, 0.35, 0.5, 9.0], [0.1, 0.3, 0.5, 7.5]];
        // Lanes 4..8 take the first four laws' gains, scaled, so that no two lanes agree.
        let gains: [[f64; 4]; W] = std::array::from_fn(|i| four[i % 4].map(|g| g * (1.0 + 0.1 * (i / 4) as f64)));
        for (r, p) in [(4, -0.1), (3, -0.1), (3, -0.05), (4, -0.12)] {
            let laws: [HongLaw; W] = std::array::from_fn(|i| HongLaw::new(&gains[i][..r], p).unwrap());
            let Some(lanes) = HongLanes::new(std::array::from_fn(|i| &laws[i])) else { panic!("r={r} p={p}") };
            let mut alone = [HongState::default(); W];
            let mut packed = HongStates::<W>::default();
            let mut unif = crate::test_rng::uniform_pm1(0x5851_f42d_4c95_7f2d + r as u64);
            for n in 0..6000 {
                let t = n as f64 * 1e-3;
                let z: [[f64; 4]; W] = std::array::from_fn(|i| {
                    std::array::from_fn(|k| {
                        let base = 0.3 * (-(0.2 + 0.1 * k as f64) * t).exp() * (1.3 * t + (k + i) as f64).cos();
                        match (n + 97 * i) % 1500 {
                            0 => 1e300 * unif(),
                            1 => 0.0,
                            2..=40 => 1e-9 * unif(),
                            _ if n % 700 == 350 => 3.0 * base,
                            _ => base + 1e-10 * unif(),
                        }
                    })
                });
                let zl: [F64xN<W>; 4] = std::array::from_fn(|k| F64xN(std::array::from_fn(|i| z[i][k])));
                let dt = if n % 1000 == 500 { 0.5 } else { 1e-3 };
                let w = if implicit {
                    lanes.implicit::<M>(&mut packed, &zl, dt)
                } else {
                    lanes.explicit::<M>(&mut packed, &zl)
                };
                for i in 0..W {
                    let want = if implicit {
                        implicit_controls::<M, 1>([&laws[i]], [&mut alone[i]], [&z[i][..r]], dt)[0]
                    } else {
                        explicit_controls::<M, 1>([&laws[i]], [&mut alone[i]], [&z[i][..r]])[0]
                    };
                    assert_eq!(w.0[i].to_bits(), want.to_bits(), "r={r} n={n} lane {i}: {} vs {want}", w.0[i]);
                    assert_eq!(packed.lane(i), alone[i], "r={r} n={n} lane {i}: memory");
                }
            }
        }
    }

    /// Two laws solved together (a run's V and h chains) take the steps each takes alone:
    /// the same controls and memory, bit for bit, whichever law needs more steps.
    #[test]
    fn a_pair_of_laws_has_the_bits_of_each_alone() {
        const W: usize = 8;
        let gains = |i: usize, g: &[f64]| g.iter().map(|g| g * (1.0 + 0.05 * i as f64)).collect::<Vec<_>>();
        let v: [HongLaw; W] = std::array::from_fn(|i| HongLaw::new(&gains(i, &[0.5, 0.5, 5.0]), -0.1).unwrap());
        let h: [HongLaw; W] = std::array::from_fn(|i| HongLaw::new(&gains(i, &[0.2, 0.3, 0.5, 7.0]), -0.1).unwrap());
        let (Some(v), Some(h)) =
            (HongLanes::new(std::array::from_fn(|i| &v[i])), HongLanes::new(std::array::from_fn(|i| &h[i])))
        else {
            panic!("the laws share the vector code")
        };
        let (mut pair, mut alone) = ([HongStates::<W>::default(); 2], [HongStates::<W>::default(); 2]);
        let mut unif = crate::test_rng::uniform_pm1(0x2545_f491_4f6c_dd1d);
        for n in 0..4000 {
            let t = n as f64 * 1e-3;
            let z = |j: usize| -> [F64xN<W>; 4] {
                std::array::from_fn(|k| {
                    F64xN(std::array::from_fn(|i| {
                        0.3 * (-(0.2 + 0.1 * k as f64) * t).exp() * (1.3 * t + (i + j) as f64).cos()
                    }))
                })
            };
            let (mut zv, mut zh) = (z(0), z(1));
            // Jumps now and then, in one chain or the other, so that their step counts differ.
            if n % 300 == 150 {
                zv[2] = zv[2] * (1.0 + unif());
            }
            if n % 470 == 200 {
                zh[3] = zh[3] * 3.0;
            }
            let [pv, ph] = &mut pair;
            let w = HongLanes::implicit_pair::<Fused>([&v, &h], [pv, ph], [&zv, &zh], 1e-3);
            let want = [v.implicit::<Fused>(&mut alone[0], &zv, 1e-3), h.implicit::<Fused>(&mut alone[1], &zh, 1e-3)];
            for j in 0..2 {
                assert_eq!(w[j].0.map(f64::to_bits), want[j].0.map(f64::to_bits), "n={n} law {j}");
                assert_eq!(pair[j], alone[j], "n={n} law {j}: memory");
            }
        }
    }

    /// Laws whose top levels branch differently do not share the vector code.
    #[test]
    fn different_top_branches_are_refused() {
        let a = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.1).unwrap(); // outer 1/2 at the top
        let b = HongLaw::new(&[0.2, 0.3, 0.5, 7.0], -0.05).unwrap();
        let c = HongLaw::new(&[0.5, 0.5, 5.0], -0.1).unwrap();
        assert!(HongLanes::new([&a, &a, &a, &a]).is_some());
        assert!(HongLanes::new([&a, &b, &a, &a]).is_none());
        assert!(HongLanes::new([&a, &a, &c, &a]).is_none());
    }
}

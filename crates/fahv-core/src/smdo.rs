//! Sliding-mode disturbance observer (paper eqs 26-28, n = 2, with A_i in its input:
//! docs/paper-deviations.md D13): a Levant (2003) differentiator of the top chain state S
//! with the known part of its rate fed forward, so that zeta_1 estimates the unknown part
//! Delta.

use crate::discretization::Discretization;
use crate::hosm::spow;
use crate::num::lanes::{F64xN, Mask};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmdoGains {
    /// Lipschitz constant L of Delta''.
    pub lipschitz: f64,
    /// (lambda_0, lambda_1, lambda_2).
    pub lambda: [f64; 3],
}

impl SmdoGains {
    /// The paper's values: L = 3, lambda = (1.5, 1.3, 1.1).
    pub fn paper() -> Self {
        SmdoGains { lipschitz: 3.0, lambda: [1.5, 1.3, 1.1] }
    }
    /// Levant (2003) recursive-form gains for n = 2: (2, 1.5, 1.1).
    pub fn levant() -> Self {
        SmdoGains { lipschitz: 3.0, lambda: [2.0, 1.5, 1.1] }
    }
}

/// One channel: state (zeta_0, zeta_1, zeta_2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smdo {
    pub gains: SmdoGains,
    pub z: [f64; 3],
    /// Explicit: Euler from the interval's start. Implicit: implicit Euler with the
    /// set-valued sign (Acary & Brogliato 2010), taken when the interval's end sample
    /// arrives (docs/paper-deviations.md D22).
    pub method: Discretization,
    /// lambda_0 L^(1/3), lambda_1 L^(1/2), lambda_2 L, computed once.
    k: [f64; 3],
    /// lambda_1 L^(1/2) (lambda_0 L^(1/3))^(1/2): the implicit step's non-recursive c1.
    c1: f64,
    /// (A, u~) held over the current interval, awaiting its end sample (implicit method).
    held: Option<(f64, f64)>,
}

impl Smdo {
    /// Started at zeta_0 = S(0), zeta_1 = zeta_2 = 0 (docs/paper-deviations.md D14).
    pub fn new(gains: SmdoGains, s0: f64) -> Self {
        Smdo::at(gains, [s0, 0.0, 0.0])
    }

    /// An observer in state `z`.
    pub fn at(gains: SmdoGains, z: [f64; 3]) -> Self {
        let (l, [g0, g1, g2]) = (gains.lipschitz, gains.lambda);
        let k = [g0 * l.cbrt(), g1 * l.sqrt(), g2 * l];
        Smdo { gains, z, method: Discretization::Explicit, k, c1: k[1] * k[0].sqrt(), held: None }
    }

    /// The same observer advanced by `method`.
    pub fn stepped(self, method: Discretization) -> Self {
        Smdo { method, ..self }
    }

    /// Disturbance estimate used by the control (zeta_1).
    #[inline(always)]
    pub fn estimate(&self) -> f64 {
        self.z[1]
    }

    /// d/dt of the observer state for measured S, known drift A and applied input u~.
    #[inline(always)]
    pub fn rate(&self, s: f64, a: f64, u: f64) -> [f64; 3] {
        let [k0, k1, k2] = self.k;
        let v0 = -k0 * spow(self.z[0] - s, 2.0 / 3.0) + self.z[1];
        // |e|^(1/2) by sqrt: cheaper than powf.
        let e1 = self.z[1] - v0;
        let v1 = -k1 * e1.abs().sqrt().copysign(e1) + self.z[2];
        let sgn = if self.z[2] == v1 { 0.0 } else { (self.z[2] - v1).signum() };
        [v0 + a + u, v1, -k2 * sgn]
    }

    /// Explicit Euler over one interval of length `dt` from S, A and u~ at its start.
    #[inline(always)]
    pub fn step(&mut self, s: f64, a: f64, u: f64, dt: f64) {
        let r = self.rate(s, a, u);
        for (z, r) in self.z.iter_mut().zip(r) {
            *z += dt * r;
        }
    }

    /// A new sample S arrived, `dt` after the previous one. The implicit method closes the
    /// interval that just ended with it, so that the estimate used next includes it.
    #[inline(always)]
    pub fn sample(&mut self, s: f64, dt: f64) {
        if let Some((a, u)) = self.held.take() {
            self.step_implicit(s, a, u, dt);
        }
    }

    /// The drift A and input u~ that hold from sample S until the next one. The explicit
    /// method steps now; the implicit one waits for the interval's end sample: its error
    /// must compare the prediction with the S that these inputs produced, not with the S
    /// that preceded them (that would put u~_k - u~_(k-1) into the estimate, a loop with a
    /// pole near -1.6 through the control).
    #[inline(always)]
    pub fn hold(&mut self, s: f64, a: f64, u: f64, dt: f64) {
        match self.method {
            Discretization::Explicit => self.step(s, a, u, dt),
            Discretization::Implicit => self.held = Some((a, u)),
        }
    }

    /// Implicit Euler over one interval: `s` is the sample at its end, `a`, `u` the values
    /// held over it. In the recursive form zeta_1 - v_0 and zeta_2 - v_1 depend on the error
    /// sigma = zeta_0 - S alone, so the observer is exactly
    ///   zeta_0' = -c0 [sigma]^(2/3) + zeta_1 + A + u,  zeta_1' = -c1 [sigma]^(1/3) + zeta_2,
    ///   zeta_2' = -c2 sgn(sigma),   c0 = k0, c1 = k1 sqrt(k0), c2 = k2.
    /// With every right-hand side taken at the new sigma, eliminating zeta_1+, zeta_2+ gives
    ///   sigma + dt c0 [sigma]^(2/3) + dt^2 c1 [sigma]^(1/3) + dt^3 c2 Sgn(sigma) = r,
    ///   r = zeta_0 - S + dt (zeta_1 + A + u) + dt^2 zeta_2,
    /// whose left side is strictly increasing: sigma = 0 when |r| <= dt^3 c2 (the sign then
    /// takes the value r / (dt^3 c2) in [-1, 1]); otherwise y = |sigma|^(1/3) is the positive
    /// root of y^3 + dt c0 y^2 + dt^2 c1 y = |r| - dt^3 c2.
    #[inline(always)]
    pub fn step_implicit(&mut self, s: f64, a: f64, u: f64, dt: f64) {
        let (c0, c1, c2) = (self.k[0], self.c1, self.k[2]);
        let [z0, z1, z2] = self.z;
        let r = z0 - s + dt * (z1 + a + u) + dt * dt * z2;
        let dead = dt * dt * dt * c2;
        let (y, sgn) = if r.abs() <= dead {
            (0.0, if dead > 0.0 { r / dead } else { 0.0 })
        } else {
            (positive_cubic_root(dt * c0, dt * dt * c1, r.abs() - dead), r.signum())
        };
        // [sigma]^(1/3) = y sgn, [sigma]^(2/3) = y^2 sgn, sigma = y^3 sgn.
        let z2n = z2 - dt * c2 * sgn;
        let z1n = z1 + dt * (-c1 * y * sgn + z2n);
        self.z = [s + y * y * y * sgn, z1n, z2n];
    }
}

/// The positive root of y^3 + a y^2 + b y = c for a, b >= 0, c > 0, by Newton's method from
/// above: each term alone bounds y, and the cubic is convex on y > 0, so the iterates
/// decrease monotonically to the root; it stops when they stop decreasing.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN stops the iteration too
fn positive_cubic_root(a: f64, b: f64, c: f64) -> f64 {
    let mut y = c.cbrt();
    if a > 0.0 {
        y = y.min((c / a).sqrt());
    }
    if b > 0.0 {
        y = y.min(c / b);
    }
    for _ in 0..100 {
        let f = ((y + a) * y + b) * y - c;
        let df = (3.0 * y + 2.0 * a) * y + b;
        if !(f > 0.0 && df > 0.0) {
            break;
        }
        let next = y - f / df;
        if !(next < y) {
            break;
        }
        y = next.max(0.0);
    }
    y
}

/// The implicit observers of one channel of `W` runs side by side (the batched loop,
/// `sim::hosm_lanes`): each lane has the bits of an [`Smdo`] with the implicit method fed
/// that lane's values, whatever the other lanes hold. Like the single-run law, the observers
/// start at the first sample (zeta_0 = S) and step at each later one with the values held.
#[derive(Clone, Copy, Debug)]
pub struct SmdoLanes<const W: usize> {
    /// c0, c1, c2 of [`Smdo::step_implicit`], lane by lane.
    c: [F64xN<W>; 3],
    pub z: [F64xN<W>; 3],
    started: bool,
    /// (A, u~) held over the current interval.
    held: Option<(F64xN<W>, F64xN<W>)>,
}

impl<const W: usize> SmdoLanes<W> {
    /// The lanes' observers, not started.
    pub fn new(gains: [SmdoGains; W]) -> Self {
        let one = gains.map(|g| Smdo::at(g, [0.0; 3]));
        let per = |f: &dyn Fn(&Smdo) -> f64| F64xN(std::array::from_fn(|i| f(&one[i])));
        let c = [per(&|o| o.k[0]), per(&|o| o.c1), per(&|o| o.k[2])];
        SmdoLanes { c, z: [F64xN::splat(0.0); 3], started: false, held: None }
    }

    /// [`Smdo::sample`] (or the start, at the first sample) in every lane.
    #[inline(always)]
    pub fn sample(&mut self, s: F64xN<W>, dt: f64) {
        if !self.started {
            (self.z, self.started) = ([s, F64xN::splat(0.0), F64xN::splat(0.0)], true);
        } else if let Some((a, u)) = self.held.take() {
            self.step_implicit(s, a, u, dt);
        }
    }

    /// [`Smdo::hold`] of the implicit method in every lane.
    #[inline(always)]
    pub fn hold(&mut self, a: F64xN<W>, u: F64xN<W>) {
        self.held = Some((a, u));
    }

    /// Lane `from`'s state and held values into lane `to` (a slot whose run stopped), so
    /// that its iterations follow a live lane's.
    pub fn copy_lane(&mut self, from: usize, to: usize) {
        for z in &mut self.z {
            z.0[to] = z.0[from];
        }
        if let Some((a, u)) = &mut self.held {
            (a.0[to], u.0[to]) = (a.0[from], u.0[from]);
        }
    }

    /// [`Smdo::step_implicit`], the same operations in lanes.
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN > 0 is false, as in the scalar step
    fn step_implicit(&mut self, s: F64xN<W>, a: F64xN<W>, u: F64xN<W>, dt: f64) {
        let [c0, c1, c2] = self.c;
        let [z0, z1, z2] = self.z;
        let (dt1, dt2, zero) = (F64xN::splat(dt), F64xN::splat(dt * dt), F64xN::splat(0.0));
        let r = z0 - s + dt1 * (z1 + a + u) + dt2 * z2;
        let dead = F64xN::splat(dt * dt * dt) * c2;
        let inside = r.abs().test2(dead, |r, d| r <= d);
        let sgn_dead = (r / dead).select(dead.test(|d| !(d > 0.0)), zero);
        let mut y = zero;
        if !inside.all() {
            y = positive_cubic_roots(dt1 * c0, dt2 * c1, r.abs() - dead, !inside).select(inside, zero);
        }
        let sgn = r.signum().select(inside, sgn_dead);
        let z2n = z2 - dt1 * c2 * sgn;
        let z1n = z1 + dt1 * (-c1 * y * sgn + z2n);
        self.z = [s + y * y * y * sgn, z1n, z2n];
    }
}

/// [`positive_cubic_root`] in the lanes `active` (the others' values are not meaningful):
/// each lane's Newton iterates, stopped where the scalar iteration stops, so that the
/// iteration runs to the slowest lane and a lane's root has the scalar bits.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN stops the iteration too
fn positive_cubic_roots<const W: usize>(a: F64xN<W>, b: F64xN<W>, c: F64xN<W>, mut active: Mask<W>) -> F64xN<W> {
    let mut y = c;
    for i in 0..W {
        if active.lane(i) {
            y.0[i] = c.0[i].cbrt();
        }
    }
    let positive = |v: F64xN<W>| v.test(|v| v > 0.0);
    y = y.select(positive(a), y.min((c / a).sqrt()));
    y = y.select(positive(b), y.min(c / b));
    let (two, three, zero) = (F64xN::splat(2.0), F64xN::splat(3.0), F64xN::splat(0.0));
    for _ in 0..100 {
        let f = ((y + a) * y + b) * y - c;
        let df = (three * y + two * a) * y + b;
        active = active.and(f.test2(df, |f, df| f > 0.0 && df > 0.0));
        let next = y - f / df;
        active = active.and(next.test2(y, |n, y| n < y));
        if !active.any() {
            break;
        }
        y = y.select(active, next.max(zero));
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference value of the observer's rate for the paper's gains, to 10 digits.
    #[test]
    fn test_vector() {
        let o = Smdo::at(SmdoGains::paper(), [0.5, 0.1, -0.2]);
        let r = o.rate(0.3, 0.05, -0.1);
        let want = [-0.6898636223, -2.136777882, -3.3];
        for i in 0..3 {
            assert!((r[i] - want[i]).abs() < 1e-9, "{i}: {} vs {}", r[i], want[i]);
        }
    }

    /// With S' = A + u + Delta(t), zeta_1 converges to Delta (here a slow sinusoid).
    #[test]
    fn estimates_a_smooth_disturbance() {
        let dt = 1e-3;
        let delta = |t: f64| 0.2 + 0.5 * (0.5 * t).sin();
        let (mut s, mut o) = (0.0, Smdo::new(SmdoGains::paper(), 0.0));
        let mut worst = 0.0f64;
        for k in 0..40_000 {
            let t = k as f64 * dt;
            let (a, u) = (0.3 * (0.2 * t).cos(), -0.1);
            o.step(s, a, u, dt);
            s += dt * (a + u + delta(t));
            if t > 20.0 {
                worst = worst.max((o.estimate() - delta(t + dt)).abs());
            }
        }
        assert!(worst < 1e-3, "estimate error {worst}");
    }

    /// The recursive form (eqs 26-28, what `rate` evaluates) and the non-recursive form
    /// that `step_implicit` discretizes are the same vector field.
    #[test]
    fn recursive_and_non_recursive_forms_agree() {
        let o = Smdo::at(SmdoGains::paper(), [0.5, 0.1, -0.2]);
        let [k0, k1, k2] = o.k;
        for (s, a, u) in [(0.3, 0.05, -0.1), (0.5, 0.0, 0.0), (0.9, -2.0, 1.0), (0.5 - 1e-9, 0.0, 0.0)] {
            let sig: f64 = 0.5 - s;
            let r = o.rate(s, a, u);
            let want = [
                -k0 * spow(sig, 2.0 / 3.0) + 0.1 + a + u,
                -k1 * k0.sqrt() * spow(sig, 1.0 / 3.0) - 0.2,
                -k2 * sig.signum() * (sig != 0.0) as i32 as f64,
            ];
            for i in 0..3 {
                assert!((r[i] - want[i]).abs() <= 1e-12 * want[i].abs().max(1.0), "{i}: {} vs {}", r[i], want[i]);
            }
        }
    }

    /// The implicit step satisfies implicit Euler: the new state minus the old is dt times
    /// the non-recursive field at the new error, with the sign's value in [-1, 1] (= +-1
    /// off zero).
    #[test]
    fn implicit_step_solves_implicit_euler() {
        let dt = 1e-3;
        for (z, s, a, u) in [
            ([0.5, 0.1, -0.2], 0.3, 0.05, -0.1),
            ([1e-3, 2e-3, -1e-3], 1e-3, -2735.7, 2735.7),
            ([0.0, 0.0, 0.0], 1e-12, 0.0, 0.0), // inside the dead zone: sigma = 0
            ([-4.0, 3.0, 1.0], 2.0, 1e3, -7.0),
        ] {
            let mut o = Smdo::at(SmdoGains::paper(), z).stepped(Discretization::Implicit);
            let [k0, k1, k2] = o.k;
            let (c0, c1, c2) = (k0, k1 * k0.sqrt(), k2);
            o.step_implicit(s, a, u, dt);
            let n = o.z;
            let sig = n[0] - s;
            let sgn = (z[2] - n[2]) / (dt * c2);
            assert!(
                sgn.abs() <= 1.0 + 1e-12 && (sig == 0.0 || (sgn - sig.signum()).abs() < 1e-12),
                "{z:?}: sgn {sgn}, sigma {sig}"
            );
            let r0 = dt * (-c0 * spow(sig, 2.0 / 3.0) + n[1] + a + u);
            let r1 = dt * (-c1 * spow(sig, 1.0 / 3.0) + n[2]);
            let scale = dt * (a.abs() + u.abs() + n[1].abs() + 1.0);
            assert!(((n[0] - z[0]) - r0).abs() <= 1e-12 * scale, "{z:?}: zeta_0 {} vs {}", n[0] - z[0], r0);
            assert!(((n[1] - z[1]) - r1).abs() <= 1e-12 * scale, "{z:?}: zeta_1 {} vs {}", n[1] - z[1], r1);
        }
    }

    /// Both discretizations estimate a smooth disturbance; the explicit one chatters at the
    /// sample rate (its top state, the estimate of Delta', switches by dt lambda_2 L every
    /// sample), the implicit one does not: the total variation of zeta_2 is many times that
    /// of Delta' for the explicit step and matches it for the implicit one.
    #[test]
    fn implicit_step_estimates_without_chattering() {
        let dt = 1e-3;
        let delta = |t: f64| 0.2 + 0.5 * (0.5 * t).sin();
        let run = |m: Discretization| {
            let (mut s, mut o) = (0.0, Smdo::new(SmdoGains::paper(), 0.0).stepped(m));
            let (mut worst, mut tv, mut prev) = (0.0f64, 0.0, f64::NAN);
            for k in 0..40_000 {
                let t = k as f64 * dt;
                let (a, u) = (0.3 * (0.2 * t).cos(), -0.1);
                o.sample(s, dt);
                if t > 20.0 {
                    // The estimate after sample k is that of Delta over the interval that ended.
                    worst = worst.max((o.estimate() - delta(t - dt)).abs());
                    tv += (o.z[2] - prev).abs();
                }
                prev = o.z[2];
                o.hold(s, a, u, dt);
                s += dt * (a + u + delta(t));
            }
            (worst, tv)
        };
        let d_delta = |t: f64| 0.25 * (0.5 * t).cos();
        let tv_true: f64 =
            (20_001..40_000).map(|k| (d_delta(k as f64 * dt) - d_delta((k - 1) as f64 * dt)).abs()).sum();
        let (err_e, tv_e) = run(Discretization::Explicit);
        let (err_i, tv_i) = run(Discretization::Implicit);
        assert!(err_e < 1e-3 && err_i < 1e-3, "errors {err_e}, {err_i}");
        assert!(tv_e > 10.0 * tv_true, "explicit TV of zeta_2 {tv_e} vs {tv_true}");
        assert!((tv_i / tv_true - 1.0).abs() < 0.05, "implicit TV of zeta_2 {tv_i} vs {tv_true}");
    }

    /// Four (and eight) lanes with their own gains, fed signals that the observers track (their errors
    /// inside the dead zone and out), that jump and that stall, give sample by sample the
    /// bits of each observer alone; a lane fed NaN goes NaN alone.
    #[test]
    fn lanes_have_the_bits_of_each_observer_alone() {
        observers_alone::<4>();
        observers_alone::<8>();
    }

    fn observers_alone<const W: usize>() {
        let four = [SmdoGains::paper(), SmdoGains::levant(), SmdoGains { lipschitz: 0.5, lambda: [1.1, 1.5, 2.0] }, {
            SmdoGains { lipschitz: 40.0, lambda: [1.5, 1.3, 1.1] }
        }];
        let gains: [SmdoGains; W] = std::array::from_fn(|i| four[i % 4]);
        let mut alone: Option<[Smdo; W]> = None;
        let mut packed = SmdoLanes::new(gains);
        let mut unif = crate::test_rng::uniform_pm1(0x6a09_e667_f3bc_c909);
        let (mut sv, mut dead_hits, mut out_hits) = ([0.0; W], 0, 0);
        for n in 0..20_000 {
            let t = n as f64 * 1e-3;
            let dt = if n % 5000 == 2500 { 0.2 } else { 1e-3 };
            let inputs: [(f64, f64); W] =
                std::array::from_fn(|i| (0.3 * (0.2 * t + i as f64).cos(), -0.1 + 1e-8 * i as f64 * unif()));
            for i in 0..W {
                let delta = 0.2 + 0.5 * (0.5 * t + i as f64).sin();
                sv[i] += dt * (inputs[i].0 + inputs[i].1 + delta);
                if (n + 311 * i) % 4000 == 0 {
                    sv[i] += 10.0 * unif();
                }
                if n > 15_000 && i == 3 {
                    sv[i] = f64::NAN;
                }
            }
            let s = F64xN(sv);
            packed.sample(s, dt);
            let obs = alone.get_or_insert_with(|| {
                std::array::from_fn(|i| Smdo::new(gains[i], sv[i]).stepped(Discretization::Implicit))
            });
            for i in 0..W {
                let before = obs[i].z;
                obs[i].sample(sv[i], dt);
                let r = before[0] - sv[i] + dt * (before[1] + inputs[i].0 + inputs[i].1) + dt * dt * before[2];
                if n > 0 && r.abs() <= dt * dt * dt * obs[i].k[2] {
                    dead_hits += 1;
                } else {
                    out_hits += 1;
                }
                for k in 0..3 {
                    let (p, want) = (packed.z[k].0[i], obs[i].z[k]);
                    let same = p.to_bits() == want.to_bits() || (p.is_nan() && want.is_nan());
                    assert!(same, "n={n} lane {i} z{k}: {p} vs {want}");
                }
                assert_eq!(packed.z[0].0[i].is_nan(), i == 3 && n > 15_000, "n={n} lane {i}");
                obs[i].hold(sv[i], inputs[i].0, inputs[i].1, dt);
            }
            packed.hold(F64xN(inputs.map(|p| p.0)), F64xN(inputs.map(|p| p.1)));
        }
        assert!(dead_hits > 1000 && out_hits > 1000, "dead zone {dead_hits}, outside {out_hits}");
    }
}

//! The augmented state the RK4 integrates (plant, reference filters, error integrals), its
//! rate, one RK4 step, and the model-domain check of the step loop.

use super::{out_of_line, OutOfLine, Scenario};
use crate::control::Measurement;
use crate::exogenous::{piecewise_linear, ReferenceSpec};
use crate::num::MulAdd;
use crate::plant::{derivatives_disturbed, derivatives_with, ix, Coupling, NU, NX};
use crate::reference::FilterState;

/// Augmented state of the RK4: plant, V and h filters, error integrals.
pub(super) const NA: usize = NX + 4 + 4 + 2;

/// The plant inputs at each RK4 stage (they differ only behind an elevator actuator), and
/// the measured (V, h) the error integrals take when a sensor model is on.
pub(super) struct StageInputs {
    pub u: [[f64; NU]; 4],
    pub measured: Option<[f64; 2]>,
}

/// The loop's precomputed data of a scenario; every method takes that scenario.
pub(super) struct Loop {
    coupling: Coupling,
    /// The paper's loop (a step command, no disturbance, ideal sensor): the step takes the
    /// path without the exogenous inputs, which costs nothing for them (docs/performance.md).
    pub(super) paper: bool,
}

impl Loop {
    pub(super) fn new(sc: &Scenario) -> Self {
        let e = &sc.exogenous;
        let paper = matches!(e.reference, ReferenceSpec::Step) && e.disturbances.is_empty() && e.sensor.is_ideal();
        Loop { coupling: Coupling::of(&sc.truth), paper }
    }

    /// The augmented state at t = 0: the initial plant state, filters at rest there.
    pub(super) fn initial_state(&self, sc: &Scenario) -> [f64; NA] {
        let mut a = [0.0; NA];
        a[..NX].copy_from_slice(&sc.x0);
        a[NX..NX + 4].copy_from_slice(&sc.prefilter.rest(sc.x0[ix::V]));
        a[NX + 4..NX + 8].copy_from_slice(&sc.prefilter.rest(sc.x0[ix::H]));
        a
    }

    fn split(a: &[f64; NA]) -> (&[f64; NX], FilterState, FilterState, [f64; 2]) {
        let x: &[f64; NX] = a[..NX].try_into().unwrap();
        let fv = [a[NX], a[NX + 1], a[NX + 2], a[NX + 3]];
        let fh = [a[NX + 4], a[NX + 5], a[NX + 6], a[NX + 7]];
        (x, fv, fh, [a[NX + 8], a[NX + 9]])
    }

    /// The references (V_d, h_d with four derivatives each) at time t.
    #[inline(always)]
    fn references(sc: &Scenario, t: f64, fv: &FilterState, fh: &FilterState) -> ([f64; 5], [f64; 5]) {
        let p = &sc.prefilter;
        match &sc.exogenous.reference {
            ReferenceSpec::Step => (p.output(fv, sc.command[0]), p.output(fh, sc.command[1])),
            ReferenceSpec::Table { timepts, v, h } => {
                let r = |vals: &Vec<f64>| piecewise_linear(timepts, vals, t);
                let ((rv, dv), (rh, dh)) = (r(v), r(h));
                (p.output_ramp(fv, rv, dv), p.output_ramp(fh, rh, dh))
            }
            ReferenceSpec::Samples { dt, v, h } => (sampled(v, *dt, t), sampled(h, *dt, t)),
        }
    }

    /// The commands the prefilters follow at time t (the samples' values when there is none).
    #[inline(always)]
    fn commands(sc: &Scenario, t: f64) -> [f64; 2] {
        match &sc.exogenous.reference {
            ReferenceSpec::Step => sc.command,
            ReferenceSpec::Table { timepts, v, h } => {
                [piecewise_linear(timepts, v, t).0, piecewise_linear(timepts, h, t).0]
            }
            ReferenceSpec::Samples { dt, v, h } => [sampled(v, *dt, t)[0], sampled(h, *dt, t)[0]],
        }
    }

    #[inline(always)]
    pub(super) fn measure(&self, sc: &Scenario, t: f64, a: &[f64; NA]) -> Measurement {
        let (x, fv, fh, int_e) = Self::split(a);
        let (ref_v, ref_h) = Self::references(sc, t, &fv, &fh);
        Measurement { x: *x, ref_v, ref_h, int_e }
    }

    /// The augmented state's rate at time t and state `a` under the exogenous inputs,
    /// written into `out`. `PAPER` (the paper's loop: step command, no disturbance, ideal
    /// sensor) folds their tests away at compile time.
    #[inline(always)]
    fn rate<M: MulAdd, const PAPER: bool>(
        &self,
        sc: &Scenario,
        t: f64,
        a: &[f64; NA],
        u: &[f64; NU],
        y: Option<[f64; 2]>,
        out: &mut [f64; NA],
    ) {
        let (x, fv, fh, _) = Self::split(a);
        let d = &sc.exogenous.disturbances;
        // One copy of the plant for the four stages (`out_of_line`). The disturbed plant stays
        // inline: both in one function made the paper's loop slower (docs/performance.md).
        let dx = if PAPER || d.is_empty() {
            out_of_line::<M, _>(TruthRate { sc, coupling: self.coupling, x, u })
        } else {
            derivatives_disturbed::<M>(&sc.truth, self.coupling, x, u, &sc.uncertainty, &d.at(t))
        };
        let p = &sc.prefilter;
        let r = if PAPER { sc.command } else { Self::commands(sc, t) };
        let (rv, rh) = (p.rate(&fv, r[0]), p.rate(&fh, r[1]));
        out[..NX].copy_from_slice(&dx);
        out[NX..NX + 4].copy_from_slice(&rv);
        out[NX + 4..NX + 8].copy_from_slice(&rh);
        // Error integrals: the reference is the last filter stage's output (or the samples');
        // behind a sensor model, of the measured V and h held over the step.
        let (ref_v, ref_h) = match &sc.exogenous.reference {
            ReferenceSpec::Samples { .. } if !PAPER => (r[0], r[1]),
            _ => (p.value(&fv), p.value(&fh)),
        };
        let [yv, yh] = if PAPER { [x[ix::V], x[ix::H]] } else { y.unwrap_or([x[ix::V], x[ix::H]]) };
        out[NX + 8] = yv - ref_v;
        out[NX + 9] = yh - ref_h;
    }

    /// One RK4 step from `a` at time t, written into `next` (the buffers live in the caller's
    /// frame: arrays returned by value were copied at every stage).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn rk4<M: MulAdd, const PAPER: bool>(
        &self,
        sc: &Scenario,
        t: f64,
        a: &[f64; NA],
        inp: &StageInputs,
        dt: f64,
        k: &mut [[f64; NA]; 4],
        next: &mut [f64; NA],
    ) {
        let [k1, k2, k3, k4] = k;
        let (u, y) = (&inp.u, inp.measured);
        let fma = M::mul_add;
        // The state a + h k at which the next stage is evaluated.
        let stage = |s: &mut [f64; NA], h: f64, k: &[f64; NA]| {
            for i in 0..NA {
                s[i] = fma(h, k[i], a[i]);
            }
        };
        let tm = t + 0.5 * dt;
        self.rate::<M, PAPER>(sc, t, a, &u[0], y, k1);
        stage(next, 0.5 * dt, k1);
        self.rate::<M, PAPER>(sc, tm, next, &u[1], y, k2);
        stage(next, 0.5 * dt, k2);
        self.rate::<M, PAPER>(sc, tm, next, &u[2], y, k3);
        stage(next, dt, k3);
        self.rate::<M, PAPER>(sc, t + dt, next, &u[3], y, k4);
        for i in 0..NA {
            next[i] = fma(dt / 6.0, fma(2.0, k2[i] + k3[i], k1[i]) + k4[i], a[i]);
        }
    }

    /// Whether the state is inside the model's domain (finite, V, h and alpha in range): the
    /// step loop's test, one conjunction kept apart from the reason (`domain_violation`, cold)
    /// so that the hot path stays a few compares (docs/performance.md).
    #[inline(always)]
    pub(super) fn in_domain(sc: &Scenario, x: &[f64; NX]) -> bool {
        let e = &sc.truth.envelope;
        let (v, h, a) = (x[ix::V], x[ix::H], x[ix::ALPHA]);
        x.iter().all(|v| v.is_finite())
            && v > e.v_min
            && v < e.v_max
            && h > e.h_min
            && h < e.h_max
            && a > e.alpha_min
            && a < e.alpha_max
    }

    /// Why the state is outside the model's domain, if it is.
    #[cold]
    pub(super) fn domain_violation(sc: &Scenario, x: &[f64; NX]) -> Option<String> {
        let e = &sc.truth.envelope;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Some(format!("state {} is not finite", crate::plant::STATE_NAMES[i]));
        }
        let (v, h, a) = (x[ix::V], x[ix::H], x[ix::ALPHA]);
        if !(v > e.v_min && v < e.v_max) {
            return Some(format!("V = {v:.3} ft/s left the model's range [{}, {}]", e.v_min, e.v_max));
        }
        if !(h > e.h_min && h < e.h_max) {
            return Some(format!("h = {h:.3} ft left the model's range [{}, {}]", e.h_min, e.h_max));
        }
        if !(a > e.alpha_min && a < e.alpha_max) {
            return Some(format!(
                "alpha = {:.3} deg left the model's range [{:.2}, {:.2}] deg",
                a.to_degrees(),
                e.alpha_min.to_degrees(),
                e.alpha_max.to_degrees()
            ));
        }
        None
    }
}

/// A sampled reference at t: the Taylor polynomial of degree 4 from the sample at or before
/// t (exact for polynomials of degree 4; its error is O(dt^5), below RK4's); held with zero
/// derivatives after the last sample.
#[inline(always)]
fn sampled(v: &[f64], dt: f64, t: f64) -> [f64; 5] {
    let n = v.len() / 5;
    let q = t / dt;
    // A time on the sample grid up to rounding takes that sample.
    let tol = 1e-9 * q.abs().max(1.0);
    if q > (n - 1) as f64 + tol {
        return [v[5 * (n - 1)], 0.0, 0.0, 0.0, 0.0];
    }
    let k = ((q + tol).floor().max(0.0) as usize).min(n - 1);
    let s = &v[5 * k..5 * k + 5];
    let tau = t - k as f64 * dt;
    let mut out = [0.0; 5];
    // d^i/dt^i of sum_j s_j tau^j / j!, by Horner in tau.
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = 0.0;
        for j in (i..5).rev() {
            acc = acc * tau / ((j - i + 1) as f64) + s[j];
        }
        *o = acc;
    }
    out
}

/// The truth plant's rate at `x` under the inputs `u` (`Loop::rate`).
struct TruthRate<'a> {
    sc: &'a Scenario,
    coupling: Coupling,
    x: &'a [f64; NX],
    u: &'a [f64; NU],
}

impl OutOfLine for TruthRate<'_> {
    type Output = [f64; NX];
    #[inline(always)]
    fn run<M: MulAdd>(self) -> [f64; NX] {
        let TruthRate { sc, coupling, x, u } = self;
        derivatives_with::<M, f64>(&sc.truth, coupling, x, u, &sc.uncertainty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::{Fused, Unfused};
    use crate::Vehicle;

    /// The plant taken out of line has the bits of the plant inlined, in both loops: the
    /// x86-64-v3 function's fused multiply-adds round as the correctly rounded `f64::mul_add`
    /// of the generic code, around the trim.
    #[test]
    fn the_plant_out_of_line_has_the_bits_of_the_plant_inline() {
        let text = include_str!("../../../../python/fahv/vehicles/parker2007-flex.toml");
        let flexible = Vehicle::from_toml_str(text, "parker2007-flex.toml").unwrap();
        let mut sc = Scenario::from_trim(flexible, 7710.0, 85000.0, 100.0, 2000.0).unwrap();
        sc.uncertainty.cl = 1.07;
        let coupling = Coupling::of(&sc.truth);
        let mut unif = crate::test_rng::uniform_pm1(0x9e37_79b9_7f4a_7c15);
        for n in 0..200 {
            let x: [f64; NX] = std::array::from_fn(|j| sc.x0[j] * (1.0 + 0.05 * unif()) + 1e-3 * unif());
            let u = [sc.u0[0] * (1.0 + 0.1 * unif()), sc.u0[1] + 0.02 * unif()];
            let part = || TruthRate { sc: &sc, coupling, x: &x, u: &u };
            let inline = (part().run::<Fused>(), part().run::<Unfused>());
            let outlined = (out_of_line::<Fused, _>(part()), out_of_line::<Unfused, _>(part()));
            assert_eq!(outlined.0.map(f64::to_bits), inline.0.map(f64::to_bits), "fused, sample {n}");
            assert_eq!(outlined.1.map(f64::to_bits), inline.1.map(f64::to_bits), "unfused, sample {n}");
        }
    }
}

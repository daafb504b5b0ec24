//! The augmented state the RK4 integrates (plant, reference filters, error integrals), its
//! rate, one RK4 step, and the model-domain check of the step loop.

use super::Scenario;
use crate::control::Measurement;
use crate::num::MulAdd;
use crate::plant::{derivatives_with, ix, Coupling, NU, NX};
use crate::reference::FilterState;

/// Augmented state of the RK4: plant, V and h filters, error integrals.
pub(super) const NA: usize = NX + 4 + 4 + 2;

/// The loop's precomputed data of a scenario; every method takes that scenario.
pub(super) struct Loop {
    coupling: Coupling,
}

impl Loop {
    pub(super) fn new(sc: &Scenario) -> Self {
        Loop { coupling: Coupling::of(&sc.truth) }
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

    pub(super) fn measure(&self, sc: &Scenario, a: &[f64; NA]) -> Measurement {
        let (x, fv, fh, int_e) = Self::split(a);
        let p = &sc.prefilter;
        Measurement { x: *x, ref_v: p.output(&fv, sc.command[0]), ref_h: p.output(&fh, sc.command[1]), int_e }
    }

    /// The augmented state's rate at `a`, written into `out`.
    #[inline(always)]
    fn rate<M: MulAdd>(&self, sc: &Scenario, a: &[f64; NA], u: &[f64; NU], out: &mut [f64; NA]) {
        let (x, fv, fh, _) = Self::split(a);
        let dx = derivatives_with::<M, f64>(&sc.truth, self.coupling, x, u, &sc.uncertainty);
        let p = &sc.prefilter;
        let (rv, rh) = (p.rate(&fv, sc.command[0]), p.rate(&fh, sc.command[1]));
        out[..NX].copy_from_slice(&dx);
        out[NX..NX + 4].copy_from_slice(&rv);
        out[NX + 4..NX + 8].copy_from_slice(&rh);
        // Error integrals: the reference is the last filter stage's output.
        out[NX + 8] = x[ix::V] - p.value(&fv);
        out[NX + 9] = x[ix::H] - p.value(&fh);
    }

    /// One RK4 step from `a`, written into `next` (the buffers live in the caller's frame:
    /// arrays returned by value were copied at every stage).
    #[inline(always)]
    pub(super) fn rk4<M: MulAdd>(
        &self,
        sc: &Scenario,
        a: &[f64; NA],
        u: &[f64; NU],
        dt: f64,
        k: &mut [[f64; NA]; 4],
        next: &mut [f64; NA],
    ) {
        let [k1, k2, k3, k4] = k;
        let fma = M::mul_add;
        // The state a + h k at which the next stage is evaluated.
        let stage = |y: &mut [f64; NA], h: f64, k: &[f64; NA]| {
            for i in 0..NA {
                y[i] = fma(h, k[i], a[i]);
            }
        };
        self.rate::<M>(sc, a, u, k1);
        stage(next, 0.5 * dt, k1);
        self.rate::<M>(sc, next, u, k2);
        stage(next, 0.5 * dt, k2);
        self.rate::<M>(sc, next, u, k3);
        stage(next, dt, k3);
        self.rate::<M>(sc, next, u, k4);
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

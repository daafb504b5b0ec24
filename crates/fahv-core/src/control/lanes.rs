//! The paper's law (`hosm_smdo`, and `hosm` without the observer) for four runs side by side
//! (`num::lanes`): [`HosmController::update_from`] lane by lane, with each lane's bits those
//! of its run alone. It takes over the runs' law states after their first sample (the one
//! that starts the observers).

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array

use super::{ControlOutput, HosmController, Law, LiftTreatment, Limits, Measurement};
use crate::discretization::Discretization;
use crate::error::{Error, Result};
use crate::hosm::{implicit_controls_lanes, HongLanes, HongLaw};
use crate::iolin::IoLinearization;
use crate::num::lanes::{F64x4, LANES};
use crate::num::MulAdd;
use crate::plant::ix;
use crate::smdo::SmdoLanes;

/// Four runs' implicit HOSM laws with their observers, in lanes.
pub struct HosmLanes {
    lambda: [f64; 2],
    laws: [HongLaw; 2],
    state: [HongLanes; 2],
    observer: Option<[SmdoLanes; 2]>,
    lift: LiftTreatment,
    frozen_de: F64x4,
    limits: Option<Limits>,
}

impl HosmLanes {
    /// The lanes of the laws `l`, each after its first sample, if all are the paper's law
    /// with the implicit top level and observer (or none), on the design-model chains, with
    /// the same gains; else None (they then run lane by lane).
    pub fn pack(l: [&Law; LANES]) -> Option<Self> {
        let mut c: [Option<&HosmController>; LANES] = [None; LANES];
        for (ci, li) in c.iter_mut().zip(l) {
            *ci = match li {
                Law::Hosm(h) => Some(h),
                Law::Smc(_) => None,
            };
        }
        let c = c.map(|x| x.ok_or(())).into_iter().collect::<std::result::Result<Vec<_>, ()>>().ok()?;
        let c0 = c[0];
        let same = |h: &HosmController| {
            h.law_step == Discretization::Implicit
                && h.measured.is_none()
                && h.use_observer == c0.use_observer
                && h.observer.is_some() == h.use_observer
                && (h.lambda, h.law_v, h.law_h) == (c0.lambda, c0.law_v, c0.law_h)
                && (h.base.lift, h.base.limits) == (c0.base.lift, c0.base.limits)
        };
        if !c.iter().all(|h| same(h)) {
            return None;
        }
        let observer = match c0.use_observer {
            false => None,
            true => {
                let ch = |k: usize| SmdoLanes::pack(std::array::from_fn(|i| &c[i].observer.as_ref().unwrap()[k]));
                Some([ch(0)?, ch(1)?])
            }
        };
        let state = |k: usize| HongLanes::pack(std::array::from_fn(|i| &c[i].law_state[k]));
        Some(HosmLanes {
            lambda: c0.lambda,
            laws: [c0.law_v, c0.law_h],
            state: [state(0), state(1)],
            observer,
            lift: c0.base.lift,
            frozen_de: F64x4(std::array::from_fn(|i| c[i].base.frozen_de)),
            limits: c0.base.limits,
        })
    }

    /// The frozen elevator deflection the design model sees at the next sample (None: its
    /// lift is removed).
    pub fn frozen(&self) -> Option<F64x4> {
        match self.lift {
            LiftTreatment::Removed => None,
            LiftTreatment::FilteredCommand { .. } => Some(self.frozen_de),
        }
    }

    /// Lane `to` becomes a copy of lane `from` (a masked lane follows a live one).
    pub fn copy_lane(&mut self, from: usize, to: usize) {
        for s in &mut self.state {
            s.copy_lane(from, to);
        }
        for o in self.observer.iter_mut().flatten() {
            o.copy_lane(from, to);
        }
        self.frozen_de.0[to] = self.frozen_de.0[from];
    }

    /// `HosmController::update_from` in every lane, from the lanes' measurements `m` and
    /// linearizations `io`.
    #[inline(always)]
    pub fn update<M: MulAdd>(
        &mut self,
        m: &[Measurement; LANES],
        io: &IoLinearization<F64x4>,
        dt: f64,
    ) -> [Result<ControlOutput>; LANES] {
        let p = |f: &dyn Fn(&Measurement) -> f64| F64x4(std::array::from_fn(|i| f(&m[i])));
        let (xv, xh, ie) = (p(&|m| m.x[ix::V]), p(&|m| m.x[ix::H]), [p(&|m| m.int_e[0]), p(&|m| m.int_e[1])]);
        let rv: [F64x4; 5] = std::array::from_fn(|k| p(&|m| m.ref_v[k]));
        let rh: [F64x4; 5] = std::array::from_fn(|k| p(&|m| m.ref_h[k]));
        let ev = [xv - rv[0], io.v_dot - rv[1], io.v_ddot - rv[2]];
        let eh = [xh - rh[0], io.h_dot - rh[1], io.h_ddot - rh[2], io.h_dddot - rh[3]];
        let (lv, lh) = (self.lambda[0], self.lambda[1]);
        let zv = [ev[0] + ie[0] * lv, ev[1] + ev[0] * lv, ev[2] + ev[1] * lv];
        let zh = [eh[0] + ie[1] * lh, eh[1] + eh[0] * lh, eh[2] + eh[1] * lh, eh[3] + eh[2] * lh];
        let a_ref = [-rv[3] + ev[2] * lv, -rh[4] + eh[3] * lh];
        let a = [io.f[0] + a_ref[0], io.f[1] + a_ref[1]];
        let s = [zv[2], zh[3]];
        if let Some(obs) = &mut self.observer {
            for i in 0..2 {
                obs[i].sample(s[i], dt);
            }
        }
        let zero = F64x4::splat(0.0);
        let d_hat = self.observer.as_ref().map_or([zero; 2], |o| [o[0].z[1], o[1].z[1]]);
        let [sv, sh] = &mut self.state;
        let w = implicit_controls_lanes::<M, 2>([&self.laws[0], &self.laws[1]], [sv, sh], [&zv, &zh], dt);
        let nu = [w[0] - d_hat[0] - a_ref[0], w[1] - d_hat[1] - a_ref[1]];
        let (u, bu, saturated, singular) = self.inputs(io, nu, dt);
        if let Some(obs) = &mut self.observer {
            for i in 0..2 {
                obs[i].hold(a[i], bu[i]);
            }
        }
        let lane = |v: &[F64x4], i: usize| -> [f64; 4] { std::array::from_fn(|k| v.get(k).map_or(0.0, |x| x.0[i])) };
        std::array::from_fn(|i| match singular[i] {
            Some(det) => Err(Error::Singular { message: format!("decoupling matrix B is singular (det {det:.3e})") }),
            None => {
                let (cv, ch, dh, sf) = (lane(&zv, i), lane(&zh, i), lane(&d_hat, i), lane(&s, i));
                Ok(ControlOutput {
                    u: [u[0].0[i], u[1].0[i]],
                    chain_v: [cv[0], cv[1], cv[2]],
                    chain_h: ch,
                    d_hat: [dh[0], dh[1]],
                    surface: [sf[0], sf[1]],
                    saturated: saturated[i],
                })
            }
        })
    }

    /// `DesignLoop::inputs` in every lane: (u, B u, saturated, the determinant where B is
    /// singular).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn inputs(
        &mut self,
        io: &IoLinearization<F64x4>,
        nu: [F64x4; 2],
        dt: f64,
    ) -> ([F64x4; 2], [F64x4; 2], [bool; LANES], [Option<f64>; LANES]) {
        let [[a, b], [c, d]] = io.b;
        let det = a * d - b * c;
        let scale = (a.abs() + b.abs()) * (c.abs() + d.abs());
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let singular = std::array::from_fn(|i| {
            let (det, scale) = (det.0[i], scale.0[i]);
            (!(det.abs() > 1e-12 * scale) || !det.is_finite()).then_some(det)
        });
        let (r0, r1) = (nu[0] - io.f[0], nu[1] - io.f[1]);
        let mut u = [(d * r0 - b * r1) / det, (a * r1 - c * r0) / det];
        let mut saturated = [false; LANES];
        if let Some(l) = self.limits {
            for (ui, lim) in u.iter_mut().zip([l.phi_c, l.delta_e]) {
                for (i, sat) in saturated.iter_mut().enumerate() {
                    let c = ui.0[i].clamp(lim[0], lim[1]);
                    *sat |= c != ui.0[i];
                    ui.0[i] = c;
                }
            }
        }
        if let LiftTreatment::FilteredCommand { tau } = self.lift {
            self.frozen_de = self.frozen_de + (u[1] - self.frozen_de) * (dt / (tau + dt));
        }
        let applied = [a * u[0] + b * u[1], c * u[0] + d * u[1]];
        (u, applied, saturated, singular)
    }
}

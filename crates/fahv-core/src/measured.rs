//! The output chains of `hosm_red` (docs/paper-deviations.md E1): the design model's lower
//! derivatives of V and h corrected by the model error that Levant differentiators of the
//! measured V and h reveal, and their estimate of the disturbance at the top of each chain.

use crate::iolin::{design_state, io_linearization, ElevatorLift, IoLinearization};
use crate::plant::{ix, NX};
use crate::red::Red;
use crate::vehicle::Vehicle;

/// The differentiators (from the first sample on) and the low-pass filters behind them.
#[derive(Clone, Debug)]
pub struct MeasuredChains {
    /// Bounds L on |Delta''| of the V and h differentiators.
    lipschitz: [f64; 2],
    /// Time constants (s) of the lower model errors' and of the disturbance's low-pass.
    tau: [f64; 2],
    red: Option<(Red<5>, Red<6>)>,
    /// The inputs applied over the last interval (phi_c NaN until the first one).
    last_u: [f64; 2],
    /// Low-passed model errors of V', V'', h', h'', h'''.
    corr: [f64; 5],
    /// Low-passed disturbance estimates of the V and h chains.
    d_hat: [f64; 2],
}

impl MeasuredChains {
    /// Chains for a run starting at the trim's elevator deflection `de0`.
    pub fn new(lipschitz: [f64; 2], tau: [f64; 2], de0: f64) -> Self {
        MeasuredChains { lipschitz, tau, red: None, last_u: [f64::NAN, de0], corr: [0.0; 5], d_hat: [0.0; 2] }
    }

    /// The output errors at a sample: V and h as measured, their derivatives from the design
    /// model `io` plus the low-passed measured model error (the differentiators start at the
    /// design model's values at the first sample). Returns (e_V chain, e_h chain).
    #[inline(always)]
    pub fn errors(
        &mut self,
        x: &[f64; NX],
        ref_v: &[f64; 5],
        ref_h: &[f64; 5],
        io: &IoLinearization,
        dt: f64,
    ) -> ([f64; 3], [f64; 4]) {
        let (v, h, l) = (x[ix::V], x[ix::H], self.lipschitz);
        let (rv, rh) = self.red.get_or_insert_with(|| {
            (
                Red::new(l[0], [v, io.v_dot, io.v_ddot, 0.0, 0.0]),
                Red::new(l[1], [h, io.h_dot, io.h_ddot, io.h_dddot, 0.0, 0.0]),
            )
        });
        rv.sample(v, dt);
        rh.sample(h, dt);
        // Model errors are slow; the filter keeps the differentiators' fast transients out of
        // the loop.
        let raw =
            [rv.z[1] - io.v_dot, rv.z[2] - io.v_ddot, rh.z[1] - io.h_dot, rh.z[2] - io.h_ddot, rh.z[3] - io.h_dddot];
        let a = dt / (self.tau[0] + dt);
        for (c, r) in self.corr.iter_mut().zip(raw) {
            *c += a * (r - *c);
        }
        let c = self.corr;
        (
            [v - ref_v[0], io.v_dot + c[0] - ref_v[1], io.v_ddot + c[1] - ref_v[2]],
            [h - ref_h[0], io.h_dot + c[2] - ref_h[1], io.h_ddot + c[3] - ref_h[2], io.h_dddot + c[4] - ref_h[3]],
        )
    }

    /// The low-passed disturbance estimates at the top of the V and h chains (after `errors`).
    #[inline(always)]
    pub fn disturbance(&mut self, dt: f64) -> [f64; 2] {
        if let Some((rv, rh)) = &self.red {
            let a = dt / (self.tau[1] + dt);
            self.d_hat[0] += a * (rv.z[3] - self.d_hat[0]);
            self.d_hat[1] += a * (rh.z[4] - self.d_hat[1]);
        }
        self.d_hat
    }

    /// The known inputs after the control `u` (with design-model top input `bu`) was chosen.
    /// The applied inputs change at the sample, and with them the true V', V'', h'' and h'''
    /// through the elevator's lift and drag (the path the design model leaves out), and the
    /// part of V''' and h'''' the design model's B u does not carry: the differentiators take
    /// these jumps from the model with the elevator's lift at the new and at the old inputs.
    /// Over the coming interval the known top of each chain is the design model's f + B u.
    #[inline(always)]
    pub fn hold(&mut self, design: &Vehicle, x: &[f64; NX], io: &IoLinearization, u: [f64; 2], bu: [f64; 2]) {
        let x = design_state(x);
        // The first interval starts from the trim's elevator (phi_c's change only enters f + B u).
        let old_u = [if self.last_u[0].is_nan() { u[0] } else { self.last_u[0] }, self.last_u[1]];
        let new = io_linearization(design, &x, ElevatorLift::Frozen(u[1]));
        let old = io_linearization(design, &x, ElevatorLift::Frozen(old_u[1]));
        self.last_u = u;
        // The top derivative with the elevator's lift at the applied deflection: f + B u.
        let top = |io: &IoLinearization, u: [f64; 2], i: usize| io.f[i] + io.b[i][0] * u[0] + io.b[i][1] * u[1];
        let du = [u[0] - old_u[0], u[1] - old_u[1]];
        let known_step = |i: usize| io.b[i][0] * du[0] + io.b[i][1] * du[1];
        let delta_jump = |i: usize| top(&new, u, i) - top(&old, old_u, i) - known_step(i);
        if let Some((rv, rh)) = self.red.as_mut() {
            rv.jump([0.0, new.v_dot - old.v_dot, new.v_ddot - old.v_ddot, delta_jump(0), 0.0]);
            rh.jump([0.0, 0.0, new.h_ddot - old.h_ddot, new.h_dddot - old.h_dddot, delta_jump(1), 0.0]);
            rv.hold([0.0, 0.0, io.f[0] + bu[0], 0.0, 0.0]);
            rh.hold([0.0, 0.0, 0.0, io.f[1] + bu[1], 0.0, 0.0]);
        }
    }
}

//! Tracking controllers on the input-output linearization: the paper's continuous HOSM with
//! the sliding-mode disturbance observer (and without it), and the traditional sliding-mode
//! baselines with sign and saturation reaching laws. All share one design-model evaluation.

use crate::accelerations::{AccelerationChains, ErrorsAt, HoldAt};
use crate::discretization::Discretization;
use crate::error::{check_positive, invalid, Error, Result};
use crate::hosm::{explicit_controls, implicit_controls, HongLaw, HongState};
use crate::iolin::{design_state, io_linearization_with, ElevatorLift, IoLinearization};
use crate::measured::MeasuredChains;
use crate::num::{MulAdd, Scalar};
use crate::plant::{ix, NX};
use crate::sim::out_of_line;
use crate::smdo::{Smdo, SmdoGains};
use crate::vehicle::Vehicle;
use serde::{Deserialize, Serialize};

/// Which law, selected by name in a scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerKind {
    HosmSmdo,
    Hosm,
    SmcSign,
    SmcSat,
    /// Extension beyond the paper: Hong's law on chains from Levant differentiators of the
    /// measured V and h (docs/paper-deviations.md E1).
    HosmRed,
}

impl ControllerKind {
    pub const NAMES: [&'static str; 5] = ["hosm_smdo", "hosm", "smc_sign", "smc_sat", "hosm_red"];
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "hosm_smdo" => Some(Self::HosmSmdo),
            "hosm" => Some(Self::Hosm),
            "smc_sign" => Some(Self::SmcSign),
            "smc_sat" => Some(Self::SmcSat),
            "hosm_red" => Some(Self::HosmRed),
            _ => None,
        }
    }
}

/// How the design model treats the elevator's lift and drag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LiftTreatment {
    Removed,
    /// Frozen at a first-order low-pass (time constant `tau`, s) of the commanded delta_e.
    FilteredCommand {
        tau: f64,
    },
}

/// Gains of the traditional SMC baseline (all fahv's choices; docs/paper-deviations.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcGains {
    /// Surface bandwidths: S_V = (d/dt + lambda_V)^3 int e_V, S_h = (d/dt + lambda_h)^4 int e_h.
    pub lambda: [f64; 2],
    /// Reaching gains k_i in S_i' = -k_i sign(S_i).
    pub k: [f64; 2],
    /// Boundary-layer widths of `smc_sat`.
    pub boundary: [f64; 2],
}

impl Default for SmcGains {
    fn default() -> Self {
        SmcGains { lambda: [0.5, 0.5], k: [0.3, 8.0], boundary: [0.01, 0.1] }
    }
}

/// Position limits (lo, hi) of the inputs; delta_e in rad.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    pub phi_c: [f64; 2],
    pub delta_e: [f64; 2],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    /// lambda_V, lambda_h of the integral sliding variables (eqs 5-6).
    pub lambda: [f64; 2],
    pub gains_v: [f64; 3],
    pub gains_h: [f64; 4],
    pub p: f64,
    pub smdo: SmdoGains,
    /// How the sampled observer and the top level of Hong's law are evaluated
    /// (docs/paper-deviations.md D22).
    pub observer_step: Discretization,
    pub law_step: Discretization,
    pub lift: LiftTreatment,
    pub smc: SmcGains,
    pub limits: Option<Limits>,
    /// Bounds L on |Delta''| of the V and h differentiators of `hosm_red`.
    pub red_lipschitz: [f64; 2],
    /// `hosm_red`'s low-pass time constants (s) of the lower model errors and of Delta.
    pub red_tau: [f64; 2],
    /// Where `hosm_red` takes its chains from.
    pub red_chains: RedChains,
    /// Bandwidths (rad/s) of the observers of the accelerations of V, gamma and Q that the
    /// design model misses (`RedChains::Accelerations`).
    pub red_omega: [f64; 3],
}

impl Default for ControllerConfig {
    /// The paper's law with the gains of `schema::ControllerOptions::default()`.
    fn default() -> Self {
        crate::schema::ControllerOptions::default().config(ControllerKind::HosmSmdo)
    }
}

/// What the controller sees at a sample.
#[derive(Clone, Copy, Debug, Default)]
pub struct Measurement {
    pub x: [f64; NX],
    /// V_d and its derivatives up to order 4.
    pub ref_v: [f64; 5],
    pub ref_h: [f64; 5],
    /// Integrals of e_V and e_h since t = 0.
    pub int_e: [f64; 2],
}

/// What one update produced.
#[derive(Clone, Copy, Debug, Default)]
pub struct ControlOutput {
    /// Applied (phi_c, delta_e), after limits.
    pub u: [f64; 2],
    /// Paper chain states (s1, s1', s1'') and (s2, s2', s2'', s2''').
    pub chain_v: [f64; 3],
    pub chain_h: [f64; 4],
    /// Observer's disturbance estimates (zero without an observer).
    pub d_hat: [f64; 2],
    /// The controller's own switching variables (the s-chain top for HOSM, S_i for SMC).
    pub surface: [f64; 2],
    pub saturated: bool,
}

/// Output errors and their derivatives from the design model: e, e', e'', e''' (h only).
/// `T` is f64 for one run, or one number per lane for the batched loop (`sim::hosm_lanes`).
pub(crate) struct Errors<T = f64> {
    pub v: [T; 3],
    pub h: [T; 4],
}

#[inline(always)]
fn errors(m: &Measurement, io: &IoLinearization) -> Errors {
    errors_of(m.x[ix::V], m.x[ix::H], &m.ref_v, &m.ref_h, io)
}

/// The errors of the measured V and h against the references V_d, h_d and their
/// derivatives, the derivatives of V and h taken from the design model's linearization.
#[inline(always)]
pub(crate) fn errors_of<T: Scalar>(v: T, h: T, ref_v: &[T; 5], ref_h: &[T; 5], io: &IoLinearization<T>) -> Errors<T> {
    Errors {
        v: [v - ref_v[0], io.v_dot - ref_v[1], io.v_ddot - ref_v[2]],
        h: [h - ref_h[0], io.h_dot - ref_h[1], io.h_ddot - ref_h[2], io.h_dddot - ref_h[3]],
    }
}

/// The part every law shares: the design model, the elevator-lift treatment, and the map
/// from desired output derivatives (V''', h'''') to inputs.
struct DesignLoop {
    design: Vehicle,
    lift: LiftTreatment,
    frozen_de: f64,
    limits: Option<Limits>,
}

impl DesignLoop {
    #[inline(always)]
    fn elevator_lift(&self) -> ElevatorLift {
        match self.lift {
            LiftTreatment::Removed => ElevatorLift::Removed,
            LiftTreatment::FilteredCommand { .. } => ElevatorLift::Frozen(self.frozen_de),
        }
    }

    #[inline(always)]
    fn evaluate<M: MulAdd>(&self, m: &Measurement) -> IoLinearization {
        io_linearization_with::<M>(&self.design, &design_state(&m.x), self.elevator_lift())
    }

    /// Solve B u = nu - f, apply limits, update the frozen deflection. Returns (u, B u).
    #[inline(always)]
    fn inputs(&mut self, io: &IoLinearization, nu: [f64; 2], dt: f64) -> Result<([f64; 2], [f64; 2], bool)> {
        let [[a, b], [c, d]] = io.b;
        let det = a * d - b * c;
        let scale = (a.abs() + b.abs()) * (c.abs() + d.abs());
        // Written negated so that a NaN determinant or scale also counts as singular.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(det.abs() > 1e-12 * scale) || !det.is_finite() {
            return Err(Error::Singular { message: format!("decoupling matrix B is singular (det {det:.3e})") });
        }
        let (r0, r1) = (nu[0] - io.f[0], nu[1] - io.f[1]);
        let mut u = [(d * r0 - b * r1) / det, (a * r1 - c * r0) / det];
        let mut saturated = false;
        if let Some(l) = self.limits {
            for (ui, lim) in u.iter_mut().zip([l.phi_c, l.delta_e]) {
                let c = ui.clamp(lim[0], lim[1]);
                saturated |= c != *ui;
                *ui = c;
            }
        }
        if let LiftTreatment::FilteredCommand { tau } = self.lift {
            self.frozen_de += dt / (tau + dt) * (u[1] - self.frozen_de);
        }
        let applied = [a * u[0] + b * u[1], c * u[0] + d * u[1]];
        Ok((u, applied, saturated))
    }
}

/// The paper's law (eq. 29), with or without the observer.
pub struct HosmController {
    base: DesignLoop,
    lambda: [f64; 2],
    law_v: HongLaw,
    law_h: HongLaw,
    /// The implicit laws' memory of their last exact powers.
    law_state: [HongState; 2],
    smdo_gains: SmdoGains,
    observer_step: Discretization,
    law_step: Discretization,
    observer: Option<[Smdo; 2]>,
    use_observer: bool,
    chains: Chains,
}

/// Where a HOSM law takes its output chains from.
#[derive(Clone, Debug)]
enum Chains {
    /// The design model (the paper's laws).
    Design,
    /// `hosm_red` with `RedChains::Differentiators`.
    Differentiators(Box<MeasuredChains>),
    /// `hosm_red` with `RedChains::Accelerations`.
    Accelerations(Box<AccelerationChains>),
}

impl Chains {
    /// The output errors at a sample and, with the accelerations, the part of each chain's
    /// drift they explain (the observer then estimates only the rest).
    #[inline(always)]
    fn errors<M: MulAdd>(
        &mut self,
        base: &DesignLoop,
        m: &Measurement,
        io: &IoLinearization,
        dt: f64,
    ) -> (Errors, Option<[f64; 2]>) {
        match self {
            Chains::Design => (errors(m, io), None),
            Chains::Differentiators(c) => {
                let (v, h) = c.errors(&m.x, &m.ref_v, &m.ref_h, io, dt);
                (Errors { v, h }, None)
            }
            Chains::Accelerations(c) => {
                // In a function compiled like the loop (`ErrorsAt`).
                let lift = base.elevator_lift();
                let (v, h) = out_of_line::<M, _>(ErrorsAt { chains: c, design: &base.design, m, io, lift, dt });
                (Errors { v, h }, Some(c.drift_correction()))
            }
        }
    }

    /// After the control `u` (design-model top input `bu`) was chosen.
    #[inline(always)]
    fn hold<M: MulAdd>(&mut self, base: &DesignLoop, m: &Measurement, io: &IoLinearization, u: [f64; 2], bu: [f64; 2]) {
        match self {
            Chains::Design => {}
            Chains::Differentiators(c) => c.hold(&base.design, &m.x, io, u, bu),
            Chains::Accelerations(c) => {
                out_of_line::<M, _>(HoldAt { chains: c, design: &base.design, x: &m.x, de: u[1] })
            }
        }
    }
}

/// The two sources of `hosm_red`'s chains (docs/paper-deviations.md E1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RedChains {
    /// Levant differentiators of the measured V and h, their model errors low-passed.
    Differentiators,
    /// The design model with the accelerations of V, gamma and Q that linear observers of
    /// the measured states find missing; the paper's observer takes the rest at the top.
    Accelerations,
}

/// Traditional sliding-mode control on the same linearization: a non-adaptive version of
/// Xu, Mirmirani & Ioannou (2004), the paper's [2] (docs/paper-deviations.md D19).
pub struct SmcController {
    base: DesignLoop,
    lambda: [f64; 2],
    paper_lambda: [f64; 2],
    gains: SmcGains,
    saturate: bool,
}

/// One of the laws, dispatched by a match rather than a virtual call, so that the
/// simulator's step loop compiles the law into itself (see `sim::simulate`).
#[allow(clippy::large_enum_variant)] // one per run; a box would add a pointer chase per step
pub enum Law {
    Hosm(HosmController),
    Smc(SmcController),
}

impl Law {
    /// One sample, with the hot path's kernels evaluated by `M` (`num::MulAdd`).
    #[inline(always)]
    pub fn update<M: MulAdd>(&mut self, m: &Measurement, dt: f64) -> Result<ControlOutput> {
        // Each variant evaluates its own linearization: through the shared `base()` the
        // single-run loop took 2 % more instructions.
        match self {
            Law::Hosm(c) => {
                let io = c.base.evaluate::<M>(m);
                c.update_from::<M>(m, &io, dt)
            }
            Law::Smc(c) => {
                let io = c.base.evaluate::<M>(m);
                c.update_from(m, &io, dt)
            }
        }
    }

    /// [`Law::update`] with the design model's linearization at `m` given (the batched loop
    /// evaluates it for several runs at once, `sim::lanes`): `io` must be what
    /// `io_linearization_with::<M>(self.design(), design_state(&m.x), self.elevator_lift())`
    /// gives, and then the result has the bits of `update`.
    #[inline(always)]
    pub fn update_from<M: MulAdd>(&mut self, m: &Measurement, io: &IoLinearization, dt: f64) -> Result<ControlOutput> {
        match self {
            Law::Hosm(c) => c.update_from::<M>(m, io, dt),
            Law::Smc(c) => c.update_from(m, io, dt),
        }
    }

    /// The HOSM law, if this is one.
    pub fn hosm(&self) -> Option<&HosmController> {
        match self {
            Law::Hosm(c) => Some(c),
            Law::Smc(_) => None,
        }
    }

    /// The HOSM law, if this is one, to update.
    pub fn hosm_mut(&mut self) -> Option<&mut HosmController> {
        match self {
            Law::Hosm(c) => Some(c),
            Law::Smc(_) => None,
        }
    }

    fn base(&self) -> &DesignLoop {
        match self {
            Law::Hosm(c) => &c.base,
            Law::Smc(c) => &c.base,
        }
    }

    /// The design model the law linearizes.
    pub fn design(&self) -> &Vehicle {
        &self.base().design
    }

    /// How the design model sees the elevator's lift at the next sample.
    #[inline(always)]
    pub fn elevator_lift(&self) -> ElevatorLift {
        self.base().elevator_lift()
    }
}

/// A sampled controller of the step loop: called once per sample with the time, the
/// measurement and the step; its inputs are held over the coming step (zero-order hold).
/// Generic over the kernels `M` so that the built-in laws compile into the loop.
pub trait Control {
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput>;
}

impl Control for Law {
    #[inline(always)]
    fn control<M: MulAdd>(&mut self, _t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput> {
        self.update::<M>(m, dt)
    }
}

/// A borrowed controller (the caller keeps it, e.g. to read its state after the run).
impl<C: Control> Control for &mut C {
    #[inline(always)]
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput> {
        (**self).control::<M>(t, m, dt)
    }
}

/// A controller given as a function `(t, measurement) -> (phi_c, delta_e)` (a user's law, a
/// Python callable in the bindings); its outputs pass `limits` like the built-in laws'.
pub struct External<F> {
    pub law: F,
    pub limits: Option<Limits>,
}

impl<F: FnMut(f64, &Measurement) -> Result<[f64; 2]>> Control for External<F> {
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, _dt: f64) -> Result<ControlOutput> {
        held_output((self.law)(t, m)?, self.limits)
    }
}

/// The output of given inputs (a user law's or an override): finite, then clamped to
/// `limits`; the chains, estimates and surfaces a user law does not produce are NaN.
pub fn held_output(u: [f64; 2], limits: Option<Limits>) -> Result<ControlOutput> {
    if !u.iter().all(|v| v.is_finite()) {
        return Err(invalid("controller", format!("returned a non-finite (phi_c, delta_e) = ({}, {})", u[0], u[1])));
    }
    let mut out = ControlOutput {
        u,
        chain_v: [f64::NAN; 3],
        chain_h: [f64::NAN; 4],
        d_hat: [f64::NAN; 2],
        surface: [f64::NAN; 2],
        saturated: false,
    };
    if let Some(l) = limits {
        for (ui, lim) in out.u.iter_mut().zip([l.phi_c, l.delta_e]) {
            let c = ui.clamp(lim[0], lim[1]);
            out.saturated |= c != *ui;
            *ui = c;
        }
    }
    Ok(out)
}

/// Build the configured law; `de0` seeds the frozen elevator deflection (the initial trim).
pub fn build(cfg: &ControllerConfig, design: &Vehicle, de0: f64) -> Result<Law> {
    check_config(cfg)?;
    let base = DesignLoop { design: design.clone(), lift: cfg.lift, frozen_de: de0, limits: cfg.limits };
    Ok(match cfg.kind {
        ControllerKind::HosmSmdo | ControllerKind::Hosm | ControllerKind::HosmRed => {
            let red = (cfg.kind == ControllerKind::HosmRed).then_some(cfg.red_chains);
            let law_v = hong_law(&cfg.gains_v, cfg.p, "gains_V")?;
            let law_h = hong_law(&cfg.gains_h, cfg.p, "gains_h")?;
            Law::Hosm(HosmController {
                base,
                lambda: cfg.lambda,
                law_v,
                law_h,
                law_state: [HongState::default(); 2],
                smdo_gains: cfg.smdo,
                observer_step: cfg.observer_step,
                law_step: cfg.law_step,
                observer: None,
                use_observer: cfg.kind == ControllerKind::HosmSmdo || red == Some(RedChains::Accelerations),
                chains: match red {
                    None => Chains::Design,
                    Some(RedChains::Differentiators) => {
                        Chains::Differentiators(Box::new(MeasuredChains::new(cfg.red_lipschitz, cfg.red_tau, de0)))
                    }
                    Some(RedChains::Accelerations) => {
                        Chains::Accelerations(Box::new(AccelerationChains::new(cfg.red_omega, de0, design)))
                    }
                },
            })
        }
        ControllerKind::SmcSign | ControllerKind::SmcSat => {
            let g = cfg.smc;
            Law::Smc(SmcController {
                base,
                lambda: g.lambda,
                paper_lambda: cfg.lambda,
                gains: g,
                saturate: cfg.kind == ControllerKind::SmcSat,
            })
        }
    })
}

/// Hong's law of one chain; its errors named by the `controller_options` field at fault.
fn hong_law(gains: &[f64], p: f64, gains_field: &str) -> Result<HongLaw> {
    HongLaw::new(gains, p).map_err(|e| match e.field() {
        Some("p") => e.for_field("controller_options.p"),
        _ => e.for_field(&format!("controller_options.{gains_field}")),
    })
}

/// The gains' checks that need no law built: all in `controller_options`' field names.
fn check_config(cfg: &ControllerConfig) -> Result<()> {
    // The field's name is formatted only for a bad value: every run checks its controller.
    let positive = |field: &str, values: &[f64]| -> Result<()> {
        match values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            Some(v) => check_positive(&format!("controller_options.{field}"), *v),
            None => Ok(()),
        }
    };
    positive("lambda_V", &cfg.lambda[..1])?;
    positive("lambda_h", &cfg.lambda[1..])?;
    if let LiftTreatment::FilteredCommand { tau } = cfg.lift {
        positive("lift_tau", &[tau])?;
    }
    positive("smdo_L", &[cfg.smdo.lipschitz])?;
    positive("smdo_lambda", &cfg.smdo.lambda)?;
    positive("smc_lambda", &cfg.smc.lambda)?;
    positive("smc_k", &cfg.smc.k)?;
    positive("smc_boundary", &cfg.smc.boundary)?;
    positive("red_L", &cfg.red_lipschitz)?;
    positive("red_omega", &cfg.red_omega)?;
    if !cfg.red_tau.iter().all(|t| t.is_finite() && *t >= 0.0) {
        return Err(invalid("controller_options.red_tau", format!("must be finite and >= 0, got {:?}", cfg.red_tau)));
    }
    if let Some(l) = cfg.limits {
        for (field, [lo, hi]) in
            [("controller_options.limits.phi_c", l.phi_c), ("controller_options.limits.delta_e", l.delta_e)]
        {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(invalid(field, format!("needs finite lo < hi, got ({lo}, {hi})")));
            }
        }
    }
    Ok(())
}

/// Paper chains z_1 = (s1, s1', s1''), z_2 = (s2, .., s2''') from the errors (eqs 5-6, 12).
#[inline(always)]
pub(crate) fn paper_chains<T: Scalar>(e: &Errors<T>, int_e: [T; 2], lambda: [T; 2]) -> ([T; 3], [T; 4]) {
    let (lv, lh) = (lambda[0], lambda[1]);
    (
        [e.v[0] + lv * int_e[0], e.v[1] + lv * e.v[0], e.v[2] + lv * e.v[1]],
        [e.h[0] + lh * int_e[1], e.h[1] + lh * e.h[0], e.h[2] + lh * e.h[1], e.h[3] + lh * e.h[2]],
    )
}

/// A_i of eq (10) without f (the input map adds f back): the references' top derivatives
/// and the chains' lower terms.
#[inline(always)]
pub(crate) fn reference_drift<T: Scalar>(e: &Errors<T>, ref_v: &[T; 5], ref_h: &[T; 5], lambda: [T; 2]) -> [T; 2] {
    let (lv, lh) = (lambda[0], lambda[1]);
    [-ref_v[3] + lv * e.v[2], -ref_h[4] + lh * e.h[3]]
}

/// A HOSM sample up to Hong's law: the chains the law takes and what the input map and the
/// observer need after it.
#[derive(Clone, Copy, Debug)]
pub struct HosmSample {
    pub zv: [f64; 3],
    pub zh: [f64; 4],
    a_ref: [f64; 2],
    a: [f64; 2],
    s: [f64; 2],
    d_hat: [f64; 2],
}

impl HosmController {
    #[inline(always)]
    fn update_from<M: MulAdd>(&mut self, m: &Measurement, io: &IoLinearization, dt: f64) -> Result<ControlOutput> {
        let p = self.before_law::<M>(m, io, dt);
        let (zv, zh) = (p.zv, p.zh);
        let [sv, sh] = &mut self.law_state;
        let w = match self.law_step {
            Discretization::Explicit => explicit_controls::<M, 2>([&self.law_v, &self.law_h], [sv, sh], [&zv, &zh]),
            Discretization::Implicit => implicit_controls::<M, 2>([&self.law_v, &self.law_h], [sv, sh], [&zv, &zh], dt),
        };
        self.after_law::<M>(m, io, dt, &p, w)
    }

    /// The sample up to the law: errors, chains, drift, and the observer's sample.
    #[inline(always)]
    pub fn before_law<M: MulAdd>(&mut self, m: &Measurement, io: &IoLinearization, dt: f64) -> HosmSample {
        let (e, df) = self.chains.errors::<M>(&self.base, m, io, dt);
        let (zv, zh) = paper_chains(&e, m.int_e, self.lambda);
        let a_ref = reference_drift(&e, &m.ref_v, &m.ref_h, self.lambda);
        // The drift with the measured accelerations: the observer takes only the rest.
        let a = match df {
            Some(df) => [io.f[0] + df[0] + a_ref[0], io.f[1] + df[1] + a_ref[1]],
            None => [io.f[0] + a_ref[0], io.f[1] + a_ref[1]],
        };
        let s = [zv[2], zh[3]];
        let (gains, method) = (self.smdo_gains, self.observer_step);
        match self.observer.as_mut() {
            Some(obs) => {
                for i in 0..2 {
                    obs[i].sample(s[i], dt);
                }
            }
            None if self.use_observer => {
                self.observer = Some([Smdo::new(gains, s[0]).stepped(method), Smdo::new(gains, s[1]).stepped(method)]);
            }
            None => {}
        }
        let mut d_hat = match &mut self.chains {
            Chains::Differentiators(c) => c.disturbance(dt),
            _ => self.observer.map_or([0.0; 2], |o| [o[0].estimate(), o[1].estimate()]),
        };
        if let Some(df) = df {
            d_hat = [d_hat[0] + df[0], d_hat[1] + df[1]];
        }
        HosmSample { zv, zh, a_ref, a, s, d_hat }
    }

    /// The sample after the law's controls `w` (V, h): the inputs and the observer's hold.
    #[inline(always)]
    pub fn after_law<M: MulAdd>(
        &mut self,
        m: &Measurement,
        io: &IoLinearization,
        dt: f64,
        p: &HosmSample,
        w: [f64; 2],
    ) -> Result<ControlOutput> {
        let HosmSample { zv, zh, a_ref, a, s, d_hat } = *p;
        // u~ = -A - d_hat + w  <=>  B u = nu - f with nu = -A_ref - d_hat + w.
        let nu = [w[0] - d_hat[0] - a_ref[0], w[1] - d_hat[1] - a_ref[1]];
        let (u, bu, saturated) = self.base.inputs(io, nu, dt)?;
        if let Some(obs) = self.observer.as_mut() {
            for i in 0..2 {
                obs[i].hold(s[i], a[i], bu[i], dt);
            }
        }
        self.chains.hold::<M>(&self.base, m, io, u, bu);
        Ok(ControlOutput { u, chain_v: zv, chain_h: zh, d_hat, surface: s, saturated })
    }

    /// What the batched loop needs to take this law's samples in lanes
    /// (`sim::hosm_lanes`): lambda and the observer's gains (None without an observer), when
    /// the chains come from the design model and the observer steps implicitly and has not
    /// started (the batch starts it, in lanes, at the first sample).
    pub fn paper_sample(&self) -> Option<([f64; 2], Option<SmdoGains>)> {
        let implicit = self.observer_step == Discretization::Implicit;
        match (&self.chains, self.use_observer) {
            (Chains::Design, false) => Some((self.lambda, None)),
            (Chains::Design, true) if implicit && self.observer.is_none() => Some((self.lambda, Some(self.smdo_gains))),
            _ => None,
        }
    }

    /// The input map of [`HosmController::after_law`]: B u = nu - f solved, limited, and the
    /// frozen deflection updated. Returns (u, B u, saturated).
    #[inline(always)]
    pub fn input_map(&mut self, io: &IoLinearization, nu: [f64; 2], dt: f64) -> Result<([f64; 2], [f64; 2], bool)> {
        self.base.inputs(io, nu, dt)
    }

    /// Hong's laws of the V and h chains.
    pub fn laws(&self) -> [&HongLaw; 2] {
        [&self.law_v, &self.law_h]
    }

    /// How the laws' top levels are evaluated.
    pub fn law_step(&self) -> Discretization {
        self.law_step
    }
}

impl SmcController {
    #[inline]
    fn reach(&self, i: usize, s: f64) -> f64 {
        let k = self.gains.k[i];
        if self.saturate {
            -k * (s / self.gains.boundary[i]).clamp(-1.0, 1.0)
        } else if s == 0.0 {
            0.0
        } else {
            -k * s.signum()
        }
    }

    #[inline(always)]
    fn update_from(&mut self, m: &Measurement, io: &IoLinearization, dt: f64) -> Result<ControlOutput> {
        let e = errors(m, io);
        let (zv, zh) = paper_chains(&e, m.int_e, self.paper_lambda);
        let (l1, l2) = (self.lambda[0], self.lambda[1]);
        // (d/dt + l)^3 int e and (d/dt + l)^4 int e, binomial coefficients.
        let sv = e.v[2] + 3.0 * l1 * e.v[1] + 3.0 * l1 * l1 * e.v[0] + l1.powi(3) * m.int_e[0];
        let sh =
            e.h[3] + 4.0 * l2 * e.h[2] + 6.0 * l2 * l2 * e.h[1] + 4.0 * l2.powi(3) * e.h[0] + l2.powi(4) * m.int_e[1];
        // S' = e^(r) + (lower terms) = -k sign(S), with e^(r) = y^(r) - y_d^(r).
        let nu_v = m.ref_v[3] - 3.0 * l1 * e.v[2] - 3.0 * l1 * l1 * e.v[1] - l1.powi(3) * e.v[0] + self.reach(0, sv);
        let nu_h =
            m.ref_h[4] - 4.0 * l2 * e.h[3] - 6.0 * l2 * l2 * e.h[2] - 4.0 * l2.powi(3) * e.h[1] - l2.powi(4) * e.h[0]
                + self.reach(1, sh);
        let (u, _, saturated) = self.base.inputs(io, [nu_v, nu_h], dt)?;
        Ok(ControlOutput { u, chain_v: zv, chain_h: zh, d_hat: [0.0; 2], surface: [sv, sh], saturated })
    }
}

//! The scenario schema: every field a user sets for one closed-loop run, with its default,
//! defined once here. Scenario files (`file.rs`), the Python `fahv.Scenario` (its defaults
//! are read from `ScenarioSpec::default()`) and the bindings all go through these types;
//! `ScenarioSpec::resolve` turns a spec and its vehicles into the simulator's `Scenario`.

mod file;

pub use file::{locate_field, CompareSettings, MonteCarloSettings, ScenarioDocument};

use serde::{Deserialize, Serialize};

use crate::control::{ControllerConfig, ControllerKind, LiftTreatment, Limits, RedChains, SmcGains};
use crate::discretization::Discretization;
use crate::error::{check_finite, check_number, check_positive, invalid, Error, Result};
use crate::exogenous::{ActuatorSpec, Disturbances, ReferenceSpec, SensorSpec};
use crate::plant::{ix, Uncertainty, NU, NX};
use crate::reference::{Prefilter, PrefilterOrder};
use crate::sim::{Exogenous, Scenario, SimConfig};
use crate::smdo::SmdoGains;
use crate::vehicle::Vehicle;

/// One closed-loop run as the user describes it (field names are the Python API's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioSpec {
    /// A label for the run (results and reports); never a path.
    pub name: String,
    /// Truth plant: a shipped vehicle's name or a vehicle file.
    pub vehicle: String,
    /// The controller's design model; None means the nominal `vehicle`.
    pub design_vehicle: Option<String>,
    /// Initial level-flight trim point of the nominal plant, ft/s and ft.
    #[serde(rename = "V0")]
    pub v0: f64,
    pub h0: f64,
    /// Optional 13-element initial state (then `initial_inputs` too) instead of the trim.
    pub initial_state: Option<Vec<f64>>,
    pub initial_inputs: Option<Vec<f64>>,
    /// Step commands applied at t = 0, ft/s and ft.
    #[serde(rename = "dV")]
    pub dv: f64,
    pub dh: f64,
    /// One of `ControllerKind::NAMES`.
    pub controller: String,
    pub controller_options: ControllerOptions,
    pub prefilter: PrefilterSpec,
    pub dt: f64,
    pub duration: f64,
    /// Keep every n-th sample in the result (metrics always use every step).
    pub record_every: i64,
    /// Multipliers on the truth plant's C_L, C_D, C_M, C_T (eq 4: each in [0.9, 1.1]).
    pub uncertainty: UncertaintySpec,
    /// Truth-plant mass and pitch-inertia factors (the design model keeps the nominal ones).
    pub mass_scale: f64,
    pub inertia_scale: f64,
    /// Monte-Carlo dispersions beyond eq (4): uniform half-widths.
    pub dispersions: Dispersions,
    /// Metric windows, s, and the settling threshold and high-pass cut-off of the metrics.
    pub tracking_from: f64,
    pub chatter_from: f64,
    pub final_window: f64,
    pub settle_eps: f64,
    pub highpass_hz: f64,
    /// The command: the paper's steps (dV, dh), a piecewise-linear table through the same
    /// prefilter, or sampled references (`fahv.Reference`).
    pub reference: ReferenceSpec,
    /// Additive disturbances on V', gamma', Q' and a vertical gust; none by default.
    pub disturbances: Disturbances,
    /// A second-order elevator actuator with rate and position limits; none by default.
    pub actuator: Option<ActuatorSpec>,
    /// What the controller measures: delay and seeded noise; ideal by default.
    pub sensor: SensorSpec,
}

impl Default for ScenarioSpec {
    /// The paper's Case 1 (§4): trim at 7710 ft/s, 85 000 ft; steps of 100 ft/s and 2000 ft.
    fn default() -> Self {
        ScenarioSpec {
            name: "custom".into(),
            vehicle: "parker2007".into(),
            design_vehicle: None,
            v0: 7710.0,
            h0: 85000.0,
            initial_state: None,
            initial_inputs: None,
            dv: 100.0,
            dh: 2000.0,
            controller: "hosm_smdo".into(),
            controller_options: ControllerOptions::default(),
            prefilter: PrefilterSpec::default(),
            dt: 1e-3,
            duration: 300.0,
            record_every: 10,
            uncertainty: UncertaintySpec::default(),
            mass_scale: 1.0,
            inertia_scale: 1.0,
            dispersions: Dispersions::default(),
            tracking_from: 30.0,
            chatter_from: 50.0,
            final_window: 10.0,
            settle_eps: 1e-3,
            highpass_hz: 1.0,
            reference: ReferenceSpec::Step,
            disturbances: Disturbances::default(),
            actuator: None,
            sensor: SensorSpec::default(),
        }
    }
}

/// Gains of all controllers: the paper's (§4), and fahv's choices where it is silent
/// (docs/paper-deviations.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)] // the names of the paper's symbols, as in the Python API
pub struct ControllerOptions {
    pub lambda_V: f64,
    pub lambda_h: f64,
    pub gains_V: [f64; 3],
    pub gains_h: [f64; 4],
    pub p: f64,
    pub smdo_L: f64,
    pub smdo_lambda: [f64; 3],
    /// Implicit (default) or explicit evaluation of the observer and of the law's top level (D22).
    pub observer_step: Discretization,
    pub law_step: Discretization,
    /// The design model's elevator lift: kept at a low-pass of the command, or removed (D9).
    pub elevator_lift: ElevatorLiftOption,
    pub lift_tau: f64,
    pub smc_lambda: [f64; 2],
    /// Reaching gains above the largest |Delta_i| the observer sees in Case 1 (D19).
    pub smc_k: [f64; 2],
    pub smc_boundary: [f64; 2],
    /// Position limits of (phi_c, delta_e); none by default.
    pub limits: Option<Limits>,
    /// `hosm_red` (an extension, E1): bounds L on |Delta''| of its V and h differentiators.
    pub red_L: [f64; 2],
    /// `hosm_red`: low-pass time constants (s) of the measured lower model errors and of the
    /// disturbance estimate.
    pub red_tau: [f64; 2],
    /// `hosm_red`: its chains from the design model with the accelerations that observers of
    /// the measured V, gamma and Q find missing ("accelerations", the default) or from Levant
    /// differentiators of the measured V and h ("differentiators").
    pub red_chains: RedChains,
    /// `hosm_red` with "accelerations": the observers' bandwidths (rad/s) for V, gamma and Q.
    pub red_omega: [f64; 3],
}

impl Default for ControllerOptions {
    fn default() -> Self {
        let smdo = SmdoGains::paper();
        let smc = SmcGains::default();
        ControllerOptions {
            lambda_V: 0.5,
            lambda_h: 0.5,
            gains_V: [0.5, 0.5, 5.0],
            gains_h: [0.2, 0.3, 0.5, 7.0],
            p: -0.1,
            smdo_L: smdo.lipschitz,
            smdo_lambda: smdo.lambda,
            observer_step: Discretization::Implicit,
            law_step: Discretization::Implicit,
            elevator_lift: ElevatorLiftOption::Filtered,
            lift_tau: 1.0,
            smc_lambda: smc.lambda,
            smc_k: smc.k,
            smc_boundary: smc.boundary,
            limits: None,
            red_L: [2.0, 10.0],
            red_tau: [2.0, 0.5],
            red_chains: RedChains::Accelerations,
            red_omega: [5.0, 5.0, 10.0],
        }
    }
}

impl ControllerOptions {
    /// The controller configuration of law `kind` with these gains.
    pub fn config(&self, kind: ControllerKind) -> ControllerConfig {
        ControllerConfig {
            kind,
            lambda: [self.lambda_V, self.lambda_h],
            gains_v: self.gains_V,
            gains_h: self.gains_h,
            p: self.p,
            smdo: SmdoGains { lipschitz: self.smdo_L, lambda: self.smdo_lambda },
            observer_step: self.observer_step,
            law_step: self.law_step,
            lift: match self.elevator_lift {
                ElevatorLiftOption::Removed => LiftTreatment::Removed,
                ElevatorLiftOption::Filtered => LiftTreatment::FilteredCommand { tau: self.lift_tau },
            },
            smc: SmcGains { lambda: self.smc_lambda, k: self.smc_k, boundary: self.smc_boundary },
            limits: self.limits,
            red_lipschitz: self.red_L,
            red_tau: self.red_tau,
            red_chains: self.red_chains,
            red_omega: self.red_omega,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElevatorLiftOption {
    Filtered,
    Removed,
}

/// The command prefilter: omega (rad/s), zeta, order 2 (the paper's) or 4.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrefilterSpec {
    pub omega: f64,
    pub zeta: f64,
    pub order: i64,
}

impl Default for PrefilterSpec {
    fn default() -> Self {
        let p = Prefilter::default();
        PrefilterSpec { omega: p.omega, zeta: p.zeta, order: 2 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct UncertaintySpec {
    pub C_L: f64,
    pub C_D: f64,
    pub C_M: f64,
    pub C_T: f64,
}

impl Default for UncertaintySpec {
    fn default() -> Self {
        UncertaintySpec { C_L: 1.0, C_D: 1.0, C_M: 1.0, C_T: 1.0 }
    }
}

impl UncertaintySpec {
    pub const KEYS: [&'static str; 4] = ["C_L", "C_D", "C_M", "C_T"];

    pub fn multipliers(&self) -> Uncertainty {
        Uncertainty { cl: self.C_L, cd: self.C_D, cm: self.C_M, ct: self.C_T }
    }
}

/// Uniform half-widths of the Monte-Carlo dispersions: V0 (ft/s), h0 (ft), and the relative
/// mass and inertia (each below 1, so that every draw stays positive).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dispersions {
    #[serde(rename = "V0")]
    pub v0: f64,
    pub h0: f64,
    pub mass: f64,
    pub inertia: f64,
}

impl ScenarioSpec {
    /// The checks that need no vehicle; `resolve` then checks the resolved scenario.
    pub fn validate(&self) -> Result<()> {
        ControllerKind::from_name(&self.controller).ok_or_else(|| Error::UnknownName {
            field: "controller".into(),
            name: self.controller.clone(),
            expected: ControllerKind::NAMES.iter().map(|s| s.to_string()).collect(),
        })?;
        for (field, v) in [("V0", self.v0), ("mass_scale", self.mass_scale), ("inertia_scale", self.inertia_scale)] {
            check_positive(field, v)?;
        }
        for (field, v) in [("h0", self.h0), ("dV", self.dv), ("dh", self.dh)] {
            check_number(field, v)?;
        }
        if self.initial_state.is_some() != self.initial_inputs.is_some() {
            return Err(invalid("initial_inputs", "initial_state and initial_inputs go together"));
        }
        if !matches!(self.prefilter.order, 2 | 4) {
            return Err(invalid("prefilter.order", format!("must be 2 or 4, got {}", self.prefilter.order)));
        }
        if self.record_every < 1 {
            return Err(invalid("record_every", format!("must be >= 1, got {}", self.record_every)));
        }
        self.dispersions.validate()
    }

    /// The simulator's scenario: the spec's vehicles (the truth scaled by `mass_scale` and
    /// `inertia_scale`), the initial trim of the nominal truth unless a state is given, and
    /// every value checked. `design` None means the nominal truth.
    pub fn resolve(&self, truth: &Vehicle, design: Option<&Vehicle>) -> Result<Scenario> {
        self.validate()?;
        let (x0, u0) = self.initial_condition(truth)?;
        let kind = ControllerKind::from_name(&self.controller).expect("validated");
        let mut scaled = truth.clone();
        scaled.m *= self.mass_scale;
        scaled.iyy *= self.inertia_scale;
        let sc = Scenario {
            design: design.unwrap_or(truth).clone(),
            truth: scaled,
            uncertainty: self.uncertainty.multipliers(),
            x0,
            u0,
            command: [x0[ix::V] + self.dv, x0[ix::H] + self.dh],
            prefilter: Prefilter {
                omega: self.prefilter.omega,
                zeta: self.prefilter.zeta,
                order: if self.prefilter.order == 4 { PrefilterOrder::Fourth } else { PrefilterOrder::Second },
            },
            controller: self.controller_options.config(kind),
            sim: self.sim_config(),
            exogenous: Exogenous {
                reference: self.reference.clone(),
                disturbances: self.disturbances.clone(),
                actuator: self.actuator,
                sensor: self.sensor.clone(),
            },
        };
        sc.validate()?;
        Ok(sc)
    }

    /// The step and metric settings (record_every as given: `validate` checks it is >= 1).
    pub fn sim_config(&self) -> SimConfig {
        SimConfig {
            dt: self.dt,
            duration: self.duration,
            record_every: self.record_every.max(0) as usize,
            tracking_from: self.tracking_from,
            chatter_from: self.chatter_from,
            final_window: self.final_window,
            settle_eps: self.settle_eps,
            highpass_hz: self.highpass_hz,
            signals: None,
        }
    }

    /// Initial state and inputs: the given ones, or the level-flight trim of the nominal
    /// truth plant at (V0, h0).
    pub fn initial_condition(&self, truth: &Vehicle) -> Result<([f64; NX], [f64; NU])> {
        match (&self.initial_state, &self.initial_inputs) {
            (Some(x), Some(u)) => Ok((fixed(x, "initial_state")?, fixed(u, "initial_inputs")?)),
            _ => {
                let t = crate::trim::trim(truth, self.v0, self.h0, &Uncertainty::default()).map_err(|e| match e {
                    Error::Invalid { ref field, .. } if field == "V" => e.for_field("V0"),
                    Error::Invalid { ref field, .. } if field == "h" => e.for_field("h0"),
                    e => e,
                })?;
                Ok((t.state, t.inputs))
            }
        }
    }
}

fn fixed<const N: usize>(v: &[f64], field: &str) -> Result<[f64; N]> {
    let a: [f64; N] = v.try_into().map_err(|_| invalid(field, format!("expected {N} elements, got {}", v.len())))?;
    check_finite(field, &a)?;
    Ok(a)
}

impl Dispersions {
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [("dispersions.V0", self.v0), ("dispersions.h0", self.h0)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(field, format!("must be a finite half-width >= 0, got {v}")));
            }
        }
        for (field, v) in [("dispersions.mass", self.mass), ("dispersions.inertia", self.inertia)] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(invalid(field, format!("must be a relative half-width in [0, 1), got {v}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;

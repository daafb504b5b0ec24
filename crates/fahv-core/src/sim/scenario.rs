//! The resolved scenario the step loop runs: vehicles, initial state, command, prefilter,
//! controller and step settings, and the checks a run makes before its first step.

use super::{Record, Signals};
use crate::control::ControllerConfig;
use crate::error::{check_finite, check_number, check_positive, invalid, Result};
use crate::exogenous::{ActuatorSpec, Disturbances, ReferenceSpec, SensorSpec};
use crate::limits::human_bytes;
use crate::plant::{Uncertainty, NU, NX};
use crate::reference::Prefilter;
use crate::schema::UncertaintySpec;
use crate::vehicle::Vehicle;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    pub dt: f64,
    /// Horizon, s: the run takes the whole steps of dt that fit in it.
    pub duration: f64,
    /// Record every n-th step (the first and last sample are always kept).
    pub record_every: usize,
    /// Start of the window of the `*_after` tracking metrics, s.
    pub tracking_from: f64,
    /// Start of the window of the chattering metrics, s.
    pub chatter_from: f64,
    /// Length of the final window, s.
    pub final_window: f64,
    /// |s| threshold of the settling-time metrics.
    pub settle_eps: f64,
    /// Cut-off of the high-pass filter of the chattering RMS, Hz.
    pub highpass_hz: f64,
    /// The signals the run records (None: all of them, by group).
    pub signals: Option<Signals>,
}

impl SimConfig {
    /// Samples a complete run of `steps` steps records: every record_every-th step and the last.
    pub fn samples(&self, steps: usize) -> usize {
        let every = self.record_every.max(1);
        steps / every + 1 + usize::from(!steps.is_multiple_of(every))
    }

    fn validate_windows(&self) -> Result<()> {
        for (field, v) in [("tracking_from", self.tracking_from), ("chatter_from", self.chatter_from)] {
            check_number(field, v)?;
        }
        if !(self.final_window.is_finite() && self.final_window >= 0.0) {
            return Err(invalid("final_window", format!("must be finite and >= 0, got {}", self.final_window)));
        }
        check_positive("settle_eps", self.settle_eps)?;
        check_positive("highpass_hz", self.highpass_hz)
    }
}

impl Default for SimConfig {
    /// The step settings of `ScenarioSpec::default()`.
    fn default() -> Self {
        crate::schema::ScenarioSpec::default().sim_config()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Truth plant (full model with elastic modes) and the controller's design model.
    pub truth: Vehicle,
    pub design: Vehicle,
    pub uncertainty: Uncertainty,
    pub x0: [f64; NX],
    /// Inputs at t = 0 (the trim inputs); seeds the frozen elevator deflection.
    pub u0: [f64; NU],
    /// Commanded final (V, h): steps applied at t = 0.
    pub command: [f64; 2],
    pub prefilter: Prefilter,
    pub controller: ControllerConfig,
    pub sim: SimConfig,
    pub exogenous: Exogenous,
}

/// Beyond the paper's loop: a time-varying command, disturbances and a gust, an elevator
/// actuator and a sensor model. The default is the paper's loop (step command, none of them).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Exogenous {
    pub reference: ReferenceSpec,
    pub disturbances: Disturbances,
    pub actuator: Option<ActuatorSpec>,
    pub sensor: SensorSpec,
}

impl Exogenous {
    fn validate(&self, dt: f64) -> Result<()> {
        self.reference.validate()?;
        self.disturbances.validate()?;
        if let Some(a) = &self.actuator {
            a.validate()?;
        }
        self.sensor.sigmas()?;
        self.sensor.delay_steps(dt).map(|_| ())
    }

    /// Whether the run records the exogenous channels (anything but the command is active).
    pub fn recorded(&self) -> bool {
        !self.disturbances.is_empty() || self.actuator.is_some() || !self.sensor.is_ideal()
    }
}

impl Scenario {
    /// Every check of the resolved scenario that a run would make, without running it (the
    /// controller is built once to check its gains).
    pub fn validate(&self) -> Result<()> {
        self.steps()?;
        crate::control::build(&self.controller, &self.design, self.u0[1]).map(|_| ())
    }

    /// The number of steps of the run, after checking the step, the horizon, the values and
    /// that its record fits the limit (`limits::max_record_bytes`).
    pub fn steps(&self) -> Result<usize> {
        let steps = self.step_count()?;
        let samples = self.sim.samples(steps);
        let (bytes, limit) =
            (Record::bytes(samples, self.exogenous.recorded(), self.sim.signals), crate::limits::max_record_bytes()?);
        if bytes > limit as f64 {
            let s = &self.sim;
            let msg = format!(
                "duration = {} s at dt = {} s recording every {} step(s) keeps {samples} samples of {} \
                 channels, {}, more than the limit of {} ({} bytes; set it with fahv.set_limits or {}): \
                 raise record_every, or shorten duration",
                s.duration,
                s.dt,
                s.record_every,
                Record::channels(self.exogenous.recorded(), s.signals),
                human_bytes(bytes),
                human_bytes(limit as f64),
                limit,
                crate::limits::MAX_RECORD_BYTES_ENV,
            );
            return Err(invalid("record_every", msg));
        }
        Ok(steps)
    }

    /// The samples a complete run records and their bytes (the record the step loop reserves).
    pub fn recorded_samples(&self) -> Result<(usize, f64)> {
        let samples = self.sim.samples(self.step_count()?);
        Ok((samples, Record::bytes(samples, self.exogenous.recorded(), self.sim.signals)))
    }

    /// The steps of the run after every check but the record's size.
    fn step_count(&self) -> Result<usize> {
        let s = &self.sim;
        check_positive("dt", s.dt)?;
        // RK4 on the fastest plant mode: |lambda dt| must stay well inside the stability region.
        let actuator = self.exogenous.actuator.map(|a| a.omega);
        let fastest = self
            .truth
            .omega
            .iter()
            .chain([&self.truth.omega_n])
            .chain(actuator.as_ref())
            .fold(0.0f64, |m, w| m.max(*w));
        if fastest * s.dt > 1.0 {
            let need = 1.0 / fastest;
            let msg = format!(
                "{} s is too large for the fastest plant or actuator mode ({fastest} rad/s): need dt <= {need:.3e} s",
                s.dt
            );
            return Err(invalid("dt", msg));
        }
        check_positive("duration", s.duration)?;
        // Whole steps that do not run past the duration: a duration that is a multiple of dt up
        // to the division's rounding (0.7 / 0.001 = 699.9999999999999) takes that multiple.
        let q = s.duration / s.dt;
        let steps = if (q - q.round()).abs() <= 1e-9 * q.max(1.0) { q.round() } else { q.floor() };
        if steps > 1e9 {
            return Err(invalid("duration", format!("{steps} steps is more than the 1e9 fahv accepts")));
        }
        if s.record_every == 0 {
            return Err(invalid("record_every", "must be >= 1"));
        }
        s.validate_windows()?;
        check_finite("initial_state", &self.x0)?;
        check_finite("initial_inputs", &self.u0)?;
        check_finite("command", &self.command)?;
        for (key, m) in UncertaintySpec::KEYS.iter().zip(self.uncertainty.as_array()) {
            check_positive(&format!("uncertainty.{key}"), m)?;
        }
        check_positive("prefilter.omega", self.prefilter.omega)?;
        check_positive("prefilter.zeta", self.prefilter.zeta)?;
        self.exogenous.validate(s.dt)?;
        Ok(steps as usize)
    }
    /// Start in level-flight trim of the nominal truth plant at (V, h) and command steps
    /// (dV, dh); the paper's Case 1 is `from_trim(v, 7710, 85000, 100, 2000)`.
    pub fn from_trim(truth: Vehicle, v: f64, h: f64, dv: f64, dh: f64) -> Result<Scenario> {
        let t = crate::trim::trim(&truth, v, h, &Uncertainty::default())?;
        Ok(Scenario {
            design: truth.clone(),
            truth,
            uncertainty: Uncertainty::default(),
            x0: t.state,
            u0: t.inputs,
            command: [v + dv, h + dh],
            prefilter: Prefilter::default(),
            controller: ControllerConfig::default(),
            sim: SimConfig::default(),
            exogenous: Exogenous::default(),
        })
    }
}

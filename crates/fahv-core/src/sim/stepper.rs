//! The resumable step loop: sample, control, record, integrate, one step at a time. Both
//! `simulate` and the bindings' step-wise `Simulator` run this code, so they cannot diverge.

use std::borrow::Borrow;

use super::exo::{self, Actuator, Sensor};
use super::integrate::{Loop, NA};
use super::metrics::MetricsAccumulator;
use super::{Outcome, Record, Scenario};
use crate::control::{held_output, Control, ControlOutput, Measurement};
use crate::error::Result;
use crate::num::MulAdd;
use crate::plant::{INPUT_NAMES, NX};

/// A closed-loop run in progress. `S` is the scenario (owned or borrowed), `C` the controller.
pub struct Stepper<S: Borrow<Scenario>, C: Control> {
    sc: S,
    lp: Loop,
    ctrl: C,
    a: [f64; NA],
    k: usize,
    steps: usize,
    k_buf: [[f64; NA]; 4],
    next: [f64; NA],
    /// The output of the sample taken at step k, held over the next step.
    held: Option<ControlOutput>,
    /// That sample's measurement, where `held` is Some. A batched run's measurement stays
    /// in the batch (copying it here was 4 % of the batched step's instructions) until the
    /// run leaves its lane: `leave_lane`.
    held_measurement: Measurement,
    rec: Record,
    metrics: MetricsAccumulator,
    /// Why the run stopped (failure or interruption), None while it can go on.
    stopped: Option<String>,
    interrupted: bool,
    /// Started outside the model's domain: nothing was integrated.
    never_stepped: bool,
    /// The elevator actuator and the sensor model, when the scenario has them.
    actuator: Option<Actuator>,
    sensor: Option<Sensor>,
}

impl<S: Borrow<Scenario>, C: Control> Stepper<S, C> {
    /// A run at t = 0 (checks the scenario's step settings first).
    pub fn new(sc: S, ctrl: C) -> Result<Self> {
        let s = sc.borrow();
        let steps = s.steps()?;
        let cfg = &s.sim;
        let lp = Loop::new(s);
        let a = lp.initial_state(s);
        // Exactly the samples of a complete run, so that recording never allocates in the loop.
        let rec = Record::with_capacity(cfg.samples(steps), s.exogenous.recorded(), cfg.signals)?;
        let (mut rec, metrics) = (rec, MetricsAccumulator::new(cfg, cfg.duration));
        let actuator = s.exogenous.actuator.map(|spec| Actuator::new(spec, s.u0[1]));
        let sensor = Sensor::of(s)?;
        let (mut stopped, mut never_stepped) = (None, false);
        if let Some(why) = Loop::domain_violation(s, &s.x0) {
            // Nothing to integrate: keep the initial sample so the result is not empty.
            push_initial(&mut rec, s, &lp, &a)?;
            stopped = Some(format!("started outside the model's domain at t = 0 s: {why}"));
            never_stepped = true;
        }
        let (k_buf, next) = ([[0.0; NA]; 4], [0.0; NA]);
        let interrupted = false;
        Ok(Stepper {
            sc,
            lp,
            ctrl,
            a,
            k: 0,
            steps,
            k_buf,
            next,
            held: None,
            held_measurement: Measurement::default(),
            rec,
            metrics,
            stopped,
            interrupted,
            never_stepped,
            actuator,
            sensor,
        })
    }

    pub fn scenario(&self) -> &Scenario {
        self.sc.borrow()
    }

    pub fn time(&self) -> f64 {
        self.k as f64 * self.scenario().sim.dt
    }

    /// Steps taken, and the steps of the horizon.
    pub fn steps(&self) -> (usize, usize) {
        (self.k, self.steps)
    }

    /// The plant's state now.
    pub fn state(&self) -> [f64; NX] {
        self.a[..NX].try_into().unwrap()
    }

    /// What the controller sees now (state, reference, error integrals): the sample taken at
    /// this step, else the true state with the reference.
    #[inline(always)]
    pub fn measurement(&self) -> Measurement {
        match self.held {
            Some(_) => self.held_measurement,
            None => self.lp.measure(self.scenario(), self.time(), &self.a),
        }
    }

    pub fn controller(&self) -> &C {
        &self.ctrl
    }

    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.ctrl
    }

    /// Why the run stopped, if it failed or was interrupted.
    pub fn stopped(&self) -> Option<&str> {
        self.stopped.as_deref()
    }

    /// Move the horizon to `steps` steps (never before the current step): a finished run
    /// continues with its prefilter, observer and clock.
    pub fn extend_to(&mut self, steps: usize) {
        self.steps = self.steps.max(steps).max(self.k);
    }

    /// One step of dt: sample (unless step k's sample was taken), then integrate. `u`
    /// replaces the controller's output at this sample (through the limits). Returns false
    /// when the run is at its horizon, failed, or `should_stop` (polled every 4096 steps) said so.
    #[inline(always)]
    pub fn advance<M: MulAdd>(&mut self, u: Option<[f64; 2]>, should_stop: &dyn Fn() -> bool) -> bool {
        if self.stopped.is_some() {
            return false;
        }
        // The sample stays in `held` (not copied out: the step only needs its inputs).
        if self.held.is_none() && !self.sample::<M>(u) {
            return false;
        }
        if self.k == self.steps {
            return false;
        }
        if self.k.is_multiple_of(4096) && should_stop() {
            self.interrupted = true;
            self.stopped = Some(format!("interrupted at t = {} s", self.time()));
            return false;
        }
        self.integrate::<M>()
    }

    /// Take the sample at step k: control, metrics, record.
    #[inline(always)]
    fn sample<M: MulAdd>(&mut self, u: Option<[f64; 2]>) -> bool {
        let sc = self.sc.borrow();
        let t = self.k as f64 * sc.sim.dt;
        let mut m = self.lp.measure(sc, t, &self.a);
        if let Some(sensor) = &mut self.sensor {
            m.x = sensor.measure(self.k, &m.x);
        }
        self.sample_from::<M>(m, u)
    }

    /// The sample at step k from its measurement `m`: control, metrics, record; it is held
    /// over the coming step. False when the run stopped.
    #[inline(always)]
    fn sample_from<M: MulAdd>(&mut self, m: Measurement, u: Option<[f64; 2]>) -> bool {
        let sc = self.sc.borrow();
        let (cfg, t) = (&sc.sim, self.k as f64 * sc.sim.dt);
        let out = match u {
            None => self.ctrl.control::<M>(t, &m, cfg.dt),
            Some(u) => held_output(u, sc.controller.limits),
        };
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                self.stopped = Some(format!("controller failed at t = {t} s: {e}"));
                return false;
            }
        };
        if let Some(i) = out.u.iter().position(|u| !u.is_finite()) {
            // The controller's fault, before the plant integrates it into a non-finite state.
            self.stopped =
                Some(format!("controller produced a non-finite {} at t = {t} s ({})", INPUT_NAMES[i], out.u[i]));
            return false;
        }
        let x: [f64; NX] = self.a[..NX].try_into().unwrap();
        self.metrics.observe(t, &x, &m, &out);
        if self.k.is_multiple_of(cfg.record_every) || self.k == self.steps {
            if let Err(e) = push_sample(&mut self.rec, sc, self.actuator.as_ref(), t, &x, &m, &out) {
                // Only a run extended past its horizon can grow the record (fallibly).
                self.stopped = Some(format!("recording failed at t = {t} s: {e}"));
                return false;
            }
        }
        (self.held, self.held_measurement) = (Some(out), m);
        true
    }

    /// For the batched loop, whose lanes keep the state: the sample at step k from its
    /// measurement `m` (whose state is the plant's: the batch's runs have an ideal sensor),
    /// with the controller's output `out` where the batch computed it. True when the sample
    /// passed its checks: the batch's metrics (`MetricsLanes`) then take it.
    #[inline(always)]
    pub(super) fn sample_lane<M: MulAdd>(&mut self, m: &Measurement, out: Option<Result<ControlOutput>>) -> bool {
        let out = match out {
            Some(out) => out,
            None => self.ctrl.control::<M>(self.time(), m, self.scenario().sim.dt),
        };
        self.sample_at(m, out)
    }

    /// [`Stepper::sample_from`] for the batch, without the metrics (the batch keeps them in
    /// lanes): the plant's state measured as `m`, where the controller gave `out`. The
    /// single-run loop keeps its own copy of these lines: calling this from `sample_from`
    /// made its step 2-4 % slower (docs/performance.md, "Copies").
    #[inline(always)]
    fn sample_at(&mut self, m: &Measurement, out: Result<ControlOutput>) -> bool {
        match out {
            Ok(o) => {
                self.held = Some(o);
                self.check_held(|| *m)
            }
            Err(e) => {
                self.stopped = Some(format!("controller failed at t = {} s: {e}", self.time()));
                false
            }
        }
    }

    /// [`Stepper::sample_lane`] with the output the batch computed written by `fill` straight
    /// into the held sample: built apart and moved in, it cost 6 % of the batched step of
    /// eight lanes (docs/performance.md).
    #[inline(always)]
    pub(super) fn sample_lane_filled(
        &mut self,
        m: impl FnOnce() -> Measurement,
        fill: impl FnOnce(&mut ControlOutput),
    ) -> bool {
        fill(self.held.insert(ControlOutput::default()));
        self.check_held(m)
    }

    /// The checks and record of the sample just held (dropped again where it fails them);
    /// `m` gives its measurement, which only a recorded sample reads.
    #[inline(always)]
    fn check_held(&mut self, m: impl FnOnce() -> Measurement) -> bool {
        let sc = self.sc.borrow();
        let (cfg, t) = (&sc.sim, self.k as f64 * sc.sim.dt);
        let Some(out) = &self.held else { return false };
        if let Some(i) = out.u.iter().position(|u| !u.is_finite()) {
            // The controller's fault, before the plant integrates it into a non-finite state.
            self.stopped =
                Some(format!("controller produced a non-finite {} at t = {t} s ({})", INPUT_NAMES[i], out.u[i]));
            self.held = None;
            return false;
        }
        if self.k.is_multiple_of(cfg.record_every) || self.k == self.steps {
            let m = m();
            if let Err(e) = push_sample(&mut self.rec, sc, self.actuator.as_ref(), t, &m.x, &m, out) {
                // Only a run extended past its horizon can grow the record (fallibly). The
                // sample stays held for the batch's metrics; the run takes no step from it.
                self.stopped = Some(format!("recording failed at t = {t} s: {e}"));
            }
        }
        true
    }

    /// For the batched loop, which keeps the metrics of its runs in lanes.
    pub(super) fn metrics_mut(&mut self) -> &mut MetricsAccumulator {
        &mut self.metrics
    }

    /// Integrate over [t, t + dt] with the held output; false when the state left the domain.
    #[inline(always)]
    fn integrate<M: MulAdd>(&mut self) -> bool {
        let (Some(out), m) = (&self.held, &self.held_measurement) else { return false };
        let sc = self.sc.borrow();
        let (dt, t) = (sc.sim.dt, self.k as f64 * sc.sim.dt);
        let y = self.sensor.as_ref().map(|_| &m.x);
        let inputs = exo::stage_inputs::<M>(self.actuator.as_mut(), &out.u, y, dt);
        if self.lp.paper {
            self.lp.rk4::<M, true>(sc, t, &self.a, &inputs, dt, &mut self.k_buf, &mut self.next);
        } else {
            self.lp.rk4::<M, false>(sc, t, &self.a, &inputs, dt, &mut self.k_buf, &mut self.next);
        }
        self.accept()
    }

    /// Take the state integrated into `next` over [t, t + dt] with the held output; false
    /// (and the run stopped) when it left the domain.
    #[inline(always)]
    fn accept(&mut self) -> bool {
        let sc = self.sc.borrow();
        let (dt, t) = (sc.sim.dt, self.k as f64 * sc.sim.dt);
        let xn: &[f64; NX] = self.next[..NX].try_into().unwrap();
        if let Some(why) = if Loop::in_domain(sc, xn) { None } else { Loop::domain_violation(sc, xn) } {
            self.stopped = Some(format!("left the model's domain at t = {:.3} s: {why}", t + dt));
            // Keep the last good sample in the record.
            if self.rec.time.last() != Some(&t) {
                if let Some(out) = &self.held {
                    let m = &self.held_measurement;
                    let x: [f64; NX] = self.a[..NX].try_into().unwrap();
                    // A failed push only loses this last sample; the stop reason stays the domain's.
                    let _ = push_sample(&mut self.rec, sc, self.actuator.as_ref(), t, &x, m, out);
                }
            }
            return false;
        }
        self.a = self.next;
        if let Some(a) = &mut self.actuator {
            a.commit();
        }
        self.k += 1;
        self.held = None;
        true
    }

    /// For the batched loop (`sim::lanes`): the augmented state the run starts from.
    pub(super) fn augmented_state(&self) -> &[f64; NA] {
        &self.a
    }

    /// For the batched loop: the sample at step k is still to be taken.
    #[inline(always)]
    pub(super) fn awaiting_sample(&self) -> bool {
        self.stopped.is_none() && self.held.is_none()
    }

    /// For the batched loop: the sample at step k was taken and the step is to integrate.
    #[inline(always)]
    pub(super) fn awaiting_step(&self) -> bool {
        self.stopped.is_none() && self.held.is_some() && self.k < self.steps
    }

    /// The output of the sample taken at step k (held over the coming step).
    #[inline(always)]
    pub(super) fn held(&self) -> Option<&ControlOutput> {
        self.held.as_ref()
    }

    /// For the batched loop: the run stops (interrupted, as `advance` does).
    pub(super) fn interrupt(&mut self) {
        self.interrupted = true;
        self.stopped = Some(format!("interrupted at t = {} s", self.time()));
    }

    /// For the batched loop, which keeps the state in its lanes: the step from the held
    /// sample ended inside the model's domain. The run's own state is not updated (the batch
    /// hands it over only where the run stops: `leave_lane`).
    #[inline(always)]
    pub(super) fn step_lane(&mut self) -> bool {
        if self.held.is_none() {
            return false;
        }
        self.k += 1;
        self.held = None;
        true
    }

    /// For the batched loop: the step from the held sample, whose measurement was `m`, ended
    /// at the state that `fill` writes, outside the model's domain. The run stops as
    /// `advance` stops it, with its last good sample recorded; false when it stopped.
    #[cold]
    pub(super) fn leave_lane(&mut self, m: &Measurement, fill: impl FnOnce(&mut [f64; NA])) -> bool {
        if self.held.is_none() {
            return false;
        }
        self.held_measurement = *m;
        // The state at the sample (the batch's runs have an ideal sensor).
        self.a[..NX].copy_from_slice(&m.x);
        fill(&mut self.next);
        self.accept()
    }

    /// The outcome so far, the run left as it is (the record and metrics are copied).
    pub fn outcome(&self) -> Outcome {
        self.outcome_of(self.rec.clone(), self.metrics.clone())
    }

    /// The outcome of the run, ending it.
    pub fn finish(mut self) -> Outcome {
        if self.rec.time.is_empty() {
            // The controller failed at t = 0: keep the initial sample so the result is not empty.
            let _ = push_initial(&mut self.rec, self.sc.borrow(), &self.lp, &self.a);
        }
        let rec = std::mem::take(&mut self.rec);
        let metrics = self.metrics.clone();
        self.outcome_of(rec, metrics)
    }

    fn outcome_of(&self, record: Record, metrics: MetricsAccumulator) -> Outcome {
        let t = self.time();
        let metrics = if self.never_stepped { metrics.initial() } else { metrics.finish(t) };
        let (success, message) = match &self.stopped {
            Some(why) => (false, why.clone()),
            None if self.k >= self.steps => (true, String::from("completed")),
            None => (true, format!("in progress at t = {t} s")),
        };
        Outcome { record, metrics, success, message, t_end: t, steps: self.k, interrupted: self.interrupted }
    }
}

/// Record the sample at t of state x, with the exogenous channels the run records (the
/// elevator as applied: behind the actuator if there is one).
#[inline(always)]
fn push_sample(
    rec: &mut Record,
    sc: &Scenario,
    actuator: Option<&Actuator>,
    t: f64,
    x: &[f64; NX],
    m: &Measurement,
    out: &ControlOutput,
) -> Result<()> {
    let applied = actuator.map_or(out.u[1], |a| a.applied());
    rec.push(t, x, m, out, exo::channels(sc, t, applied, &m.x).as_ref())
}

/// The sample at t = 0 of a run that took none (it started outside the domain, or its
/// controller failed at once), so that the result is not empty.
fn push_initial(rec: &mut Record, s: &Scenario, lp: &Loop, a: &[f64; NA]) -> Result<()> {
    let out = ControlOutput { u: s.u0, ..Default::default() };
    rec.push(0.0, &s.x0, &lp.measure(s, 0.0, a), &out, exo::channels(s, 0.0, s.u0[1], &s.x0).as_ref())
}

//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

mod cpu;
mod integrate;
mod metrics;
mod scenario;
mod trace;

pub use cpu::{cpu_path, simulate};
pub use metrics::Metrics;
pub use scenario::{Scenario, SimConfig};
pub use trace::{Record, Trace};

use crate::control::{build, ControlOutput};
use crate::error::Result;
use crate::limits::human_bytes;
use crate::num::MulAdd;
use crate::plant::{INPUT_NAMES, NX};
use integrate::{Loop, NA};
use metrics::MetricsAccumulator;

#[derive(Clone, Debug)]
pub struct Outcome {
    pub record: Record,
    pub metrics: Metrics,
    pub success: bool,
    pub message: String,
    /// Time reached (the stop time when the run failed).
    pub t_end: f64,
    pub steps: usize,
    pub interrupted: bool,
}

/// The step loop: sample, control, record, integrate, until the end, a failure or a stop.
#[inline(always)]
fn simulate_loop<M: MulAdd>(sc: &Scenario, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    let steps = sc.steps()?;
    let cfg = &sc.sim;
    let dt = cfg.dt;
    let mut ctrl = build(&sc.controller, &sc.design, sc.u0[1])?;
    let lp = Loop::new(sc);
    let mut a = lp.initial_state();
    // Exactly the samples of a complete run, so that recording never allocates in the loop.
    let mut rec = Record::with_capacity(cfg.samples(steps))?;
    let mut metrics = MetricsAccumulator::new(cfg, sc.sim.duration);
    if let Some(why) = lp.domain_violation(&sc.x0) {
        // Nothing to integrate: keep the initial sample so the result is not empty.
        rec.push(0.0, &sc.x0, &lp.measure(&a), &ControlOutput { u: sc.u0, ..Default::default() })?;
        let message = format!("started outside the model's domain at t = 0 s: {why}");
        let metrics = metrics.initial();
        return Ok(Outcome { record: rec, metrics, success: false, message, t_end: 0.0, steps: 0, interrupted: false });
    }
    let (mut success, mut message, mut interrupted) = (true, String::from("completed"), false);
    let (mut k_buf, mut next) = ([[0.0; NA]; 4], [0.0; NA]);
    let mut k = 0usize;
    loop {
        let t = k as f64 * dt;
        let m = lp.measure(&a);
        let out = match ctrl.update::<M>(&m, dt) {
            Ok(o) => o,
            Err(e) => {
                success = false;
                message = format!("controller failed at t = {t} s: {e}");
                break;
            }
        };
        if let Some(i) = out.u.iter().position(|u| !u.is_finite()) {
            // The controller's fault, before the plant integrates it into a non-finite state.
            success = false;
            message = format!("controller produced a non-finite {} at t = {t} s ({})", INPUT_NAMES[i], out.u[i]);
            break;
        }
        let x: [f64; NX] = a[..NX].try_into().unwrap();
        metrics.observe(t, &x, &m, &out);
        if k.is_multiple_of(cfg.record_every) || k == steps {
            rec.push(t, &x, &m, &out)?;
        }
        if k == steps {
            break;
        }
        if k.is_multiple_of(4096) && should_stop() {
            success = false;
            interrupted = true;
            message = format!("interrupted at t = {t} s");
            break;
        }
        lp.rk4::<M>(&a, &out.u, dt, &mut k_buf, &mut next);
        let xn: &[f64; NX] = next[..NX].try_into().unwrap();
        if let Some(why) = if lp.in_domain(xn) { None } else { lp.domain_violation(xn) } {
            success = false;
            message = format!("left the model's domain at t = {:.3} s: {why}", t + dt);
            // Keep the last good sample in the record.
            if rec.time.last() != Some(&t) {
                rec.push(t, &x, &m, &out)?;
            }
            break;
        }
        a = next;
        k += 1;
    }
    if rec.time.is_empty() {
        // The controller failed at t = 0: keep the initial sample so the result is not empty.
        rec.push(0.0, &sc.x0, &lp.measure(&a), &ControlOutput { u: sc.u0, ..Default::default() })?;
    }
    let t = k as f64 * dt;
    Ok(Outcome { record: rec, metrics: metrics.finish(t), success, message, t_end: t, steps: k, interrupted })
}

/// Run many scenarios on `workers` threads; results come back in input order, each one
/// identical to a serial run. The records of a batch are held together, so a batch whose
/// records would exceed the limit (`limits::max_record_bytes`) together is refused: every
/// result is that error.
pub fn simulate_many(
    scenarios: &[Scenario],
    workers: usize,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    use rayon::prelude::*;
    if let Err(e) = check_batch(scenarios) {
        return scenarios.iter().map(|_| Err(e.clone())).collect();
    }
    let run = || scenarios.par_iter().map(|s| simulate(s, should_stop)).collect();
    // More threads than runs (or than any machine has cores) only costs memory and time.
    let threads = workers.clamp(1, scenarios.len().clamp(1, 512));
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(run),
        Err(_) => scenarios.iter().map(|s| simulate(s, should_stop)).collect(),
    }
}

/// The records of all the (valid) runs of a batch fit the limit together.
fn check_batch(scenarios: &[Scenario]) -> Result<()> {
    if scenarios.len() < 2 {
        return Ok(()); // one run is checked by its own steps()
    }
    let total: f64 = scenarios.iter().filter_map(|s| s.recorded_samples().ok()).map(|(_, bytes)| bytes).sum();
    let limit = crate::limits::max_record_bytes()?;
    if total > limit as f64 {
        let msg = format!(
            "the batch's {} runs would record {} together, more than the limit of {} ({limit} bytes; set it with \
             fahv.set_limits or {}): run fewer at once, or raise record_every",
            scenarios.len(),
            human_bytes(total),
            human_bytes(limit as f64),
            crate::limits::MAX_RECORD_BYTES_ENV,
        );
        return Err(crate::error::invalid("record_every", msg));
    }
    Ok(())
}

//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

mod cpu;
mod exo;
mod integrate;
mod metrics;
mod scenario;
mod stepper;
mod trace;

pub use cpu::{advance, control_once, cpu_path, simulate, simulate_with};
pub use metrics::Metrics;
pub use scenario::{Exogenous, Scenario, SimConfig};
pub use stepper::Stepper;
pub use trace::{Record, Trace, EXOGENOUS_CHANNELS, EXOGENOUS_NAMES};

use crate::control::Control;
use crate::error::Result;
use crate::limits::human_bytes;
use crate::num::MulAdd;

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
fn simulate_loop<M: MulAdd, C: Control>(sc: &Scenario, ctrl: C, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    let mut st = Stepper::new(sc, ctrl)?;
    while st.advance::<M>(None, should_stop) {}
    Ok(st.finish())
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

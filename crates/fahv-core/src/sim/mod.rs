//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

mod cpu;
mod integrate;
mod metrics;
mod scenario;
mod stepper;
mod trace;

pub use cpu::{advance, control_once, cpu_path, simulate, simulate_with};
pub use metrics::Metrics;
pub use scenario::{Scenario, SimConfig};
pub use stepper::Stepper;
pub use trace::{Record, Trace};

use crate::control::Control;
use crate::error::Result;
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
/// identical to a serial run.
pub fn simulate_many(
    scenarios: &[Scenario],
    workers: usize,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    use rayon::prelude::*;
    let run = || scenarios.par_iter().map(|s| simulate(s, should_stop)).collect();
    // More threads than runs (or than any machine has cores) only costs memory and time.
    let threads = workers.clamp(1, scenarios.len().clamp(1, 512));
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(run),
        Err(_) => scenarios.iter().map(|s| simulate(s, should_stop)).collect(),
    }
}

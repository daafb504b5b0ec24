//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

mod cpu;
mod exo;
mod integrate;
mod lanes;
mod metrics;
mod scenario;
mod stepper;
mod trace;

pub use cpu::{advance, control_once, cpu_path, simulate, simulate_with};
pub use lanes::{batchable, lane_eligible, lane_width, simulate_batch};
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
/// result is that error. Runs of one scenario family go four at a time through the batched
/// loop (`simulate_many_lanes`), which gives the same bits.
pub fn simulate_many(
    scenarios: &[Scenario],
    workers: usize,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    simulate_many_lanes(scenarios, workers, None, should_stop)
}

/// [`simulate_many`] with `lanes` runs at most per batch of the batched loop (`sim::lanes`;
/// None: four, 1: every run alone in the single-run loop). Consecutive runs that are
/// `batchable` share a batch; the others run alone. A run's result does not depend on the
/// batch it ran in, the worker count or the order: it has the bits of `simulate`.
pub fn simulate_many_lanes(
    scenarios: &[Scenario],
    workers: usize,
    lanes: Option<i64>,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    use rayon::prelude::*;
    let width = match lanes::lane_width(lanes).and_then(|w| check_batch(scenarios).map(|_| w)) {
        Ok(w) => w,
        Err(e) => return scenarios.iter().map(|_| Err(e.clone())).collect(),
    };
    let groups = batches(scenarios, width);
    let run = || -> Vec<Vec<Result<Outcome>>> {
        groups
            .par_iter()
            .map(|g| {
                let scs: Vec<&Scenario> = g.clone().map(|i| &scenarios[i]).collect();
                simulate_batch(&scs, should_stop)
            })
            .collect()
    };
    // More threads than runs (or than any machine has cores) only costs memory and time.
    let threads = workers.clamp(1, groups.len().clamp(1, 512));
    let results = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(run),
        Err(_) => groups
            .iter()
            .map(|g| simulate_batch(&g.clone().map(|i| &scenarios[i]).collect::<Vec<_>>(), should_stop))
            .collect(),
    };
    results.into_iter().flatten().collect()
}

/// Consecutive runs in batches of at most `width` batchable runs (a run that is not
/// batchable with the batch's first starts a new one).
fn batches(scenarios: &[Scenario], width: usize) -> Vec<std::ops::Range<usize>> {
    let mut groups = Vec::new();
    let mut start = 0;
    while start < scenarios.len() {
        let mut end = start + 1;
        while end < scenarios.len() && end - start < width && batchable(&scenarios[start], &scenarios[end]) {
            end += 1;
        }
        groups.push(start..end);
        start = end;
    }
    groups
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

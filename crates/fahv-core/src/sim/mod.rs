//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

mod cpu;
mod exo;
mod hosm_lanes;
mod integrate;
mod lanes;
mod metrics;
mod scenario;
mod stepper;
mod trace;

pub use cpu::{advance, batch_path, control_once, cpu_path, simulate, simulate_with};
pub(crate) use cpu::{out_of_line, OutOfLine};
pub use lanes::{batchable, default_lanes, lane_eligible, lane_width, simulate_batch};
pub use metrics::Metrics;
pub use scenario::{Exogenous, Scenario, SimConfig};
pub use stepper::Stepper;
pub use trace::{Record, Signals, Trace, EXOGENOUS_CHANNELS, EXOGENOUS_NAMES, SIGNAL_NAMES};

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
/// None: [`default_lanes`], 1: every run alone in the single-run loop). Runs that are `batchable` share a
/// batch (`batches`); the others run alone. A run's result does not depend on the
/// batch it ran in, the worker count or the order: it has the bits of `simulate`.
pub fn simulate_many_lanes(
    scenarios: &[Scenario],
    workers: usize,
    lanes: Option<i64>,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    use rayon::prelude::*;
    let width = match batch_width(lanes, scenarios.len(), workers).and_then(|w| check_batch(scenarios).map(|_| w)) {
        Ok(w) => w,
        Err(e) => return scenarios.iter().map(|_| Err(e.clone())).collect(),
    };
    let groups = longest_first(batches(scenarios, width), scenarios);
    let run_group = |g: &Vec<usize>| {
        let outs = simulate_batch(&g.iter().map(|&i| &scenarios[i]).collect::<Vec<_>>(), should_stop);
        g.iter().copied().zip(outs).collect::<Vec<_>>()
    };
    // More threads than batches (or than any machine has cores) only costs memory and time.
    let threads = workers.clamp(1, groups.len().clamp(1, 512));
    // The workers take the batches one at a time in this order (`par_bridge`), so that the
    // long ones start first and the short ones fill in at the end.
    // One thread: this one (a pool per call would start a thread for nothing).
    let pool = (threads > 1).then(|| rayon::ThreadPoolBuilder::new().num_threads(threads).build().ok()).flatten();
    let results: Vec<Vec<(usize, Result<Outcome>)>> = match pool {
        Some(pool) => pool.install(|| groups.iter().par_bridge().map(run_group).collect()),
        None => groups.iter().map(run_group).collect(),
    };
    // Every run is in one batch: back to input order.
    let mut out: Vec<(usize, Result<Outcome>)> = results.into_iter().flatten().collect();
    out.sort_unstable_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, r)| r).collect()
}

/// The batch width for `runs` runs on `workers` workers: `lanes`'s ([`lane_width`]), or less
/// where full batches would leave a worker idle (eight runs on two workers: two batches of
/// four, not one of eight). `monte_carlo` cuts its chunks by the same rule.
pub fn batch_width(lanes: Option<i64>, runs: usize, workers: usize) -> Result<usize> {
    Ok(spread_width(lane_width(lanes)?, runs, workers))
}

fn spread_width(width: usize, runs: usize, workers: usize) -> usize {
    width.min(runs.div_ceil(workers.max(1))).max(1)
}

/// Batches of at most `width` batchable runs. Each batch starts at the first run not yet in
/// one and takes the batchable runs among the next `BATCH_WINDOW`, so that the runs of a
/// family interleaved with others (a comparison of laws at two step sizes) still share
/// batches. The results go back in input order.
fn batches(scenarios: &[Scenario], width: usize) -> Vec<Vec<usize>> {
    const BATCH_WINDOW: usize = 32;
    let mut placed = vec![false; scenarios.len()];
    let mut groups = Vec::new();
    for start in 0..scenarios.len() {
        if placed[start] {
            continue;
        }
        let mut group = vec![start];
        let window = (start + 1)..scenarios.len().min(start + 1 + BATCH_WINDOW);
        for j in window {
            if group.len() == width {
                break;
            }
            if !placed[j] && batchable(&scenarios[start], &scenarios[j]) {
                placed[j] = true;
                group.push(j);
            }
        }
        groups.push(group);
    }
    groups
}

/// The batches with the most steps first (then the fuller ones; otherwise in their order):
/// a comparison at dt and dt/2 then starts its dt/2 runs, which take twice as long, first.
fn longest_first(mut groups: Vec<Vec<usize>>, scenarios: &[Scenario]) -> Vec<Vec<usize>> {
    let steps = |g: &Vec<usize>| g.iter().filter_map(|&i| scenarios[i].steps().ok()).max().unwrap_or(0);
    groups.sort_by_key(|g| std::cmp::Reverse((steps(g), g.len())));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vehicle;

    /// Interleaved families share batches within the window; what cannot share runs alone.
    #[test]
    fn batches_take_a_familys_runs_across_others() {
        let base = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
        let runs: Vec<Scenario> = (0..7)
            .map(|i| {
                let mut s = base.clone();
                s.sim.dt *= if i % 2 == 1 { 0.5 } else { 1.0 };
                s
            })
            .collect();
        assert_eq!(batches(&runs, 4), vec![vec![0, 2, 4, 6], vec![1, 3, 5]]);
        assert_eq!(batches(&runs, 2), vec![vec![0, 2], vec![1, 3], vec![4, 6], vec![5]]);
        assert_eq!(batches(&runs, 1), (0..7).map(|i| vec![i]).collect::<Vec<_>>());
        // The dt/2 runs take twice the steps: their batches go first, the fuller before.
        assert_eq!(longest_first(batches(&runs, 2), &runs), vec![vec![1, 3], vec![5], vec![0, 2], vec![4, 6]]);
    }

    /// Every worker gets a batch where the runs allow it; the width caps the batches.
    #[test]
    fn batches_spread_over_the_workers() {
        assert_eq!(spread_width(8, 8, 2), 4);
        assert_eq!(spread_width(8, 200, 2), 8);
        assert_eq!(spread_width(8, 12, 2), 6);
        assert_eq!(spread_width(4, 3, 8), 1);
        assert_eq!(spread_width(8, 5, 1), 5);
        assert_eq!(spread_width(8, 0, 0), 1);
        assert_eq!(batch_width(Some(2), 8, 1).unwrap(), 2);
        assert_eq!(batch_width(None, 2, 2).unwrap(), 1);
        assert!(batch_width(Some(9), 8, 1).is_err());
    }
}

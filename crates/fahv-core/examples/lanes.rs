//! Monte-Carlo throughput of the batched loop against the single-run loop, on one worker.
//!
//! Runs `n` Case 2 runs (the paper's flexible truth, the rigid design, multipliers drawn
//! uniformly in [0.9, 1.1], `secs` s at 1 ms, recording every 100th sample) through
//! `simulate_many_lanes` with lanes = 1 and the default width (eight lanes with AVX-512,
//! else four), interleaved `reps` times, and prints the minimum wall time of each and
//! whether the results agree bitwise.
//!
//! ```text
//! cargo run --release -p fahv-core --example lanes -- [n] [secs] [reps] [only this width]
//! ```
//!
//! `FAHV_LANES_RECORD=10` records every 10th sample instead (what recording costs).
//! `FAHV_LANES_LAWS=hosm_smdo,smc_sign` gives the runs these controllers in turn (default:
//! every run the paper's `hosm_smdo`), to time batches of mixed laws as `fahv.compare` makes.

use std::time::Instant;

use fahv_core::schema::ScenarioSpec;
use fahv_core::sim::{batch_path, cpu_path, default_lanes, simulate_many_lanes, Outcome, Scenario};
use fahv_core::Vehicle;

fn family(n: usize, secs: f64) -> Vec<Scenario> {
    let text = std::fs::read_to_string("python/fahv/vehicles/parker2007-flex.toml")
        .or_else(|_| std::fs::read_to_string("../../python/fahv/vehicles/parker2007-flex.toml"))
        .expect("run from the repository");
    let truth = Vehicle::from_toml_str(&text, "parker2007-flex.toml").unwrap();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut unif = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let laws = std::env::var("FAHV_LANES_LAWS").unwrap_or_default();
    let laws: Vec<&str> = laws.split(',').filter(|l| !l.is_empty()).collect();
    (0..n)
        .map(|i| {
            let every = std::env::var("FAHV_LANES_RECORD").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
            let mut spec = ScenarioSpec { duration: secs, record_every: every, ..Default::default() };
            if !laws.is_empty() {
                spec.controller = laws[i % laws.len()].to_string();
            }
            for c in [&mut spec.uncertainty.C_L, &mut spec.uncertainty.C_D, &mut spec.uncertainty.C_M] {
                *c = 0.9 + 0.2 * unif();
            }
            spec.uncertainty.C_T = 0.9 + 0.2 * unif();
            spec.resolve(&truth, Some(&Vehicle::parker2007())).unwrap()
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (n, secs, reps) = (arg(1, 8.0) as usize, arg(2, 300.0), arg(3, 3.0) as usize);
    let runs = family(n, secs);
    if let Some(lanes) = args.get(4).and_then(|s| s.parse::<i64>().ok()) {
        // One pass at one width (for callgrind: `... lanes 4 1 1 4`).
        let out = simulate_many_lanes(&runs, 1, Some(lanes), &|| false);
        println!("lanes = {lanes}: {} succeeded", out.iter().filter(|o| matches!(o, Ok(o) if o.success)).count());
        return;
    }
    let mut best = [f64::INFINITY; 2];
    let mut results: [Vec<Outcome>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..reps {
        for (j, lanes) in [Some(1), None].into_iter().enumerate() {
            let t0 = Instant::now();
            let out = simulate_many_lanes(&runs, 1, lanes, &|| false);
            best[j] = best[j].min(t0.elapsed().as_secs_f64());
            results[j] = out.into_iter().map(|o| o.unwrap()).collect();
        }
    }
    let same = results[0].iter().zip(&results[1]).all(|(a, b)| {
        a.success == b.success
            && a.metrics.values().iter().zip(b.metrics.values()).all(|(x, y)| x.to_bits() == y.to_bits())
            && a.record.states.channel(0).iter().zip(b.record.states.channel(0)).all(|(x, y)| x == y)
    });
    let ok = results[0].iter().filter(|o| o.success).count();
    println!("cpu_path: {}, batch_path: {}", cpu_path(), batch_path());
    println!("{n} Case 2 runs of {secs} s, 1 worker, wall time min of {reps}:");
    println!("  lanes = 1: {:.3} s ({:.4} s per run)", best[0], best[0] / n as f64);
    println!("  lanes = {}: {:.3} s ({:.4} s per run)", default_lanes(), best[1], best[1] / n as f64);
    println!("  throughput ratio: {:.2}x; {ok}/{n} succeeded; bitwise equal: {same}", best[0] / best[1]);
}

//! Criterion benches of the hot path (`cargo bench -p fahv-core`): plant derivatives, the
//! design model's input-output linearization (single-pass and generic), one controller
//! update, one closed-loop RK4 step, a whole Case 1 run, and the batched loop's step (four
//! Case 2 runs in lanes against the same four runs one at a time). Sample sizes and measurement
//! times are small so the whole suite takes well under a minute; instruction counts that do
//! not depend on machine load come from `benches/instructions.py`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use fahv_core::control::{build, Measurement};
use fahv_core::iolin::{design_state, io_linearization, io_linearization_generic, ElevatorLift};
use fahv_core::num::Unfused;
use fahv_core::plant::{derivatives, Uncertainty};
use fahv_core::sim::{simulate, simulate_batch, Scenario};
use fahv_core::Vehicle;

fn case1() -> Scenario {
    Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap()
}

/// An off-trim state and inputs, so that no term of the model vanishes.
fn off_trim(sc: &Scenario) -> ([f64; 13], [f64; 2]) {
    let mut x = sc.x0;
    x[1] = 0.01;
    x[3] = 0.002;
    x[6] = 0.03;
    (x, [sc.u0[0] + 0.01, sc.u0[1] - 0.01])
}

fn kernels(c: &mut Criterion) {
    let sc = case1();
    let (x, u) = off_trim(&sc);
    let unc = Uncertainty::default();
    let mut g = c.benchmark_group("kernels");
    g.sample_size(30).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(1));
    g.bench_function("plant_derivatives", |b| b.iter(|| derivatives(&sc.truth, black_box(&x), black_box(&u), &unc)));
    let xd = design_state(&x);
    let lift = ElevatorLift::Frozen(u[1]);
    g.bench_function("io_linearization", |b| b.iter(|| io_linearization(&sc.design, black_box(&xd), black_box(lift))));
    g.bench_function("io_linearization_generic", |b| {
        b.iter(|| io_linearization_generic(&sc.design, black_box(&xd), black_box(lift)))
    });
    let m = Measurement {
        x,
        ref_v: [7711.0, 0.1, 0.01, 0.0, 0.0],
        ref_h: [85010.0, 1.0, 0.1, -0.01, 0.001],
        int_e: [0.01, 0.1],
    };
    // A fresh controller per batch keeps the observer state from drifting under the
    // repeated measurement.
    g.bench_function("controller_update", |b| {
        b.iter_batched_ref(
            || build(&sc.controller, &sc.design, sc.u0[1]).unwrap(),
            |ctrl| ctrl.update::<Unfused>(black_box(&m), 1e-3).unwrap(),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let sc = case1();
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    // One closed-loop step (controller update + RK4 over plant, prefilters and integrals +
    // metrics), from a 1-s run: criterion reports the time per step.
    let mut short = sc.clone();
    short.sim.duration = 1.0;
    let steps = (short.sim.duration / short.sim.dt).round() as u64;
    g.throughput(Throughput::Elements(steps));
    g.bench_function("rk4_step_in_1s_run", |b| b.iter(|| simulate(black_box(&short), &|| false).unwrap()));
    g.throughput(Throughput::Elements((sc.sim.duration / sc.sim.dt).round() as u64));
    g.bench_function("case1_300s", |b| b.iter(|| simulate(black_box(&sc), &|| false).unwrap()));
    g.finish();
}

/// Four 1-s runs of Case 2 (multipliers 0.9..1.1, mass and inertia dispersed), on the rigid
/// parker2007 truth.
fn case2_family() -> Vec<Scenario> {
    (0..4)
        .map(|i| {
            let mut sc = case1();
            let f = i as f64 / 3.0;
            sc.uncertainty =
                fahv_core::Uncertainty { cl: 0.9 + 0.2 * f, cd: 1.1 - 0.2 * f, cm: 0.95 + 0.1 * f, ct: 1.0 };
            sc.truth.m *= 1.0 + 0.02 * f;
            sc.sim.duration = 1.0;
            sc
        })
        .collect()
}

fn batched(c: &mut Criterion) {
    let runs = case2_family();
    let refs: Vec<&Scenario> = runs.iter().collect();
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    // Time per lane-step (one run's step): four runs of 1000 steps each.
    g.throughput(Throughput::Elements(4 * 1000));
    g.bench_function("batched_step_4_lanes", |b| b.iter(|| simulate_batch(black_box(&refs), &|| false)));
    g.bench_function("single_run_step_x4", |b| {
        b.iter(|| runs.iter().map(|s| simulate(black_box(s), &|| false).unwrap().steps).sum::<usize>())
    });
    g.finish();
}

criterion_group!(benches, kernels, closed_loop, batched);
criterion_main!(benches);

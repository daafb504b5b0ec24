//! Runs one core operation `n` times, for instruction counting with callgrind
//! (`benches/instructions.py`) and for profiling with perf.
//!
//! Usage: `ops <derivatives|iolin|update|step|case1|case1_short> [n] [explicit]`
//! (`explicit`: the observer and Hong's law evaluated explicitly).

use std::hint::black_box;

use fahv_core::control::{build, Measurement};
use fahv_core::discretization::Discretization;
use fahv_core::iolin::{design_state, io_linearization, ElevatorLift};
use fahv_core::num::Unfused;
use fahv_core::plant::{derivatives, Uncertainty};
use fahv_core::sim::{simulate, Scenario};
use fahv_core::Vehicle;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let op = args.get(1).map(String::as_str).unwrap_or("case1");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut sc = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
    if args.get(3).map(String::as_str) == Some("explicit") {
        sc.controller.observer_step = Discretization::Explicit;
        sc.controller.law_step = Discretization::Explicit;
    }
    let mut x = sc.x0;
    // Off trim so that no term vanishes.
    x[1] = 0.01;
    x[3] = 0.002;
    x[6] = 0.03;
    let u = [sc.u0[0] + 0.01, sc.u0[1] - 0.01];
    let unc = Uncertainty::default();
    let mut acc = 0.0;
    match op {
        "derivatives" => {
            for _ in 0..n {
                acc += black_box(derivatives(&sc.truth, black_box(&x), black_box(&u), &unc))[0];
            }
        }
        "iolin" => {
            let xd = design_state(&x);
            for _ in 0..n {
                acc +=
                    black_box(io_linearization(&sc.design, black_box(&xd), ElevatorLift::Frozen(black_box(u[1])))).f[1];
            }
        }
        "update" => {
            let mut c = build(&sc.controller, &sc.design, sc.u0[1]).unwrap();
            let m = Measurement {
                x,
                ref_v: [7711.0, 0.1, 0.01, 0.0, 0.0],
                ref_h: [85010.0, 1.0, 0.1, -0.01, 0.001],
                int_e: [0.01, 0.1],
            };
            for _ in 0..n {
                acc += black_box(c.update::<Unfused>(black_box(&m), 1e-3).unwrap()).u[0];
            }
        }
        "case1" | "case1_short" | "step" => {
            let mut s = sc.clone();
            if op != "case1" {
                s.sim.duration = 1.0;
            }
            for _ in 0..n {
                let o = simulate(black_box(&s), &|| false).unwrap();
                assert!(o.success, "{}", o.message);
                acc += o.metrics.max_abs_err_h;
            }
        }
        other => panic!("unknown op {other}"),
    }
    println!("{op} x{n}: {acc:e}");
}

//! The batched loop (`sim::simulate_batch`, `simulate_many_lanes`): every run's result has the
//! bits of the run alone, whichever runs share its batch, in whatever order, with failing
//! lanes, for every built-in law; runs that cannot share a batch run alone. On a processor
//! with AVX-512 the batches run the x86-64-v4 loop, so these tests also hold it to the
//! x86-64-v3 single-run loop's bits.

use fahv_core::control::{LiftTreatment, Limits};
use fahv_core::schema::ScenarioSpec;
use fahv_core::sim::{
    batchable, simulate, simulate_batch, simulate_many_lanes, Outcome, Scenario, Signals, SIGNAL_NAMES,
};
use fahv_core::Vehicle;

fn flex() -> Vehicle {
    let text = include_str!("../../../python/fahv/vehicles/parker2007-flex.toml");
    Vehicle::from_toml_str(text, "parker2007-flex.toml").unwrap()
}

/// Case 2 run `i` of a small family: the paper's setup (flexible truth, rigid design) with
/// its own multipliers, mass, inertia and trim point.
fn run(i: usize, controller: &str, duration: f64) -> Scenario {
    let f = |k: usize| ((i * 7 + k * 3) % 11) as f64 / 10.0 - 0.5; // in [-0.5, 0.5]
    let mut spec = ScenarioSpec { duration, record_every: 7, controller: controller.into(), ..Default::default() };
    spec.tracking_from = 0.5 * duration;
    spec.chatter_from = 0.25 * duration;
    spec.final_window = 0.1 * duration;
    spec.uncertainty.C_L = 1.0 + 0.2 * f(0);
    spec.uncertainty.C_D = 1.0 + 0.2 * f(1);
    spec.uncertainty.C_M = 1.0 + 0.2 * f(2);
    spec.uncertainty.C_T = 1.0 + 0.2 * f(3);
    spec.mass_scale = 1.0 + 0.1 * f(4);
    spec.inertia_scale = 1.0 + 0.1 * f(5);
    spec.v0 = 7710.0 + 20.0 * f(6);
    spec.h0 = 85000.0 + 200.0 * f(7);
    spec.resolve(&flex(), Some(&Vehicle::parker2007())).unwrap()
}

fn bits(o: &Outcome) -> (bool, String, usize, u64, Vec<u64>) {
    let r = &o.record;
    let mut v: Vec<u64> = r.time.iter().map(|x| x.to_bits()).collect();
    for tr in [
        &r.states,
        &r.inputs,
        &r.ref_v,
        &r.ref_h,
        &r.chain_v,
        &r.chain_h,
        &r.d_hat,
        &r.surface,
        &r.exogenous,
        &r.signals,
    ] {
        for i in 0..tr.channels() {
            v.extend(tr.channel(i).iter().map(|x| x.to_bits()));
        }
    }
    v.extend(o.metrics.values().iter().map(|x| x.to_bits()));
    (o.success, o.message.clone(), o.steps, o.t_end.to_bits(), v)
}

fn alone(s: &Scenario) -> (bool, String, usize, u64, Vec<u64>) {
    bits(&simulate(s, &|| false).unwrap())
}

#[test]
fn a_batch_gives_every_run_its_bits_alone() {
    // Eight runs: one batch of eight lanes where AVX-512 runs it, else two of four.
    let runs: Vec<Scenario> = (0..8).map(|i| run(i, "hosm_smdo", 1.5)).collect();
    assert!(runs.iter().all(|s| batchable(&runs[0], s)));
    let refs: Vec<&Scenario> = runs.iter().collect();
    let got = simulate_batch(&refs, &|| false);
    for (s, o) in runs.iter().zip(&got) {
        let o = o.as_ref().unwrap();
        assert!(o.success, "{}", o.message);
        assert_eq!(bits(o), alone(s));
    }
    // The same runs in another order and in smaller batches.
    let rev: Vec<&Scenario> = runs.iter().rev().collect();
    for (s, o) in rev.iter().zip(simulate_batch(&rev, &|| false)) {
        assert_eq!(bits(&o.unwrap()), alone(s));
    }
    for part in [&refs[1..], &refs[3..], &refs[..4], &refs[5..]] {
        for (s, o) in part.iter().zip(simulate_batch(part, &|| false)) {
            assert_eq!(bits(&o.unwrap()), alone(s));
        }
    }
}

/// A run given a choice of signals records exactly those rows of its whole record, alone and
/// in a batch, and no group.
#[test]
fn chosen_signals_are_the_rows_of_the_whole_record() {
    let chosen = Signals::named(&["h_d", "V", "h", "phi_c", "delta_e", "alpha", "gamma", "V_d", "surface_h"]).unwrap();
    let whole: Vec<Scenario> = (0..5).map(|i| run(i, "hosm_smdo", 0.6)).collect();
    let part: Vec<Scenario> = whole
        .iter()
        .map(|s| {
            let mut s = s.clone();
            s.sim.signals = Some(chosen);
            s
        })
        .collect();
    let refs: Vec<&Scenario> = part.iter().collect();
    for ((got, p), w) in simulate_batch(&refs, &|| false).into_iter().zip(&part).zip(&whole) {
        let (got, w) = (got.unwrap(), simulate(w, &|| false).unwrap());
        assert_eq!(bits(&got), alone(p));
        let (r, rw) = (&got.record, &w.record);
        let names = r.signal_names();
        assert_eq!(names, ["V", "gamma", "alpha", "h", "phi_c", "delta_e", "V_d", "h_d", "surface_h"]);
        let groups = [&rw.states, &rw.inputs, &rw.ref_v, &rw.ref_h, &rw.chain_v, &rw.chain_h, &rw.d_hat, &rw.surface];
        let rows: Vec<&[f64]> = groups.iter().flat_map(|g| (0..g.channels()).map(|i| g.channel(i))).collect();
        assert_eq!(rows.len(), SIGNAL_NAMES.len());
        assert_eq!((r.signals.channels(), r.signals.len(), r.time.len()), (names.len(), rw.time.len(), rw.time.len()));
        for (i, name) in names.iter().enumerate() {
            let j = SIGNAL_NAMES.iter().position(|n| n == name).unwrap();
            assert_eq!(
                r.signals.channel(i).iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                rows[j].iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "{name}"
            );
        }
        assert!(groups.iter().all(|g| !g.is_empty()));
        let mine = [&r.states, &r.inputs, &r.ref_v, &r.ref_h, &r.chain_v, &r.chain_h, &r.d_hat, &r.surface];
        assert!(mine.iter().all(|g| g.channels() == 0));
        assert_eq!(r.time, rw.time);
        assert_eq!(got.metrics.values().map(f64::to_bits), w.metrics.values().map(f64::to_bits));
    }
}

#[test]
fn every_builtin_law_batches_bitwise() {
    for law in ["hosm", "smc_sign", "smc_sat", "hosm_red"] {
        let runs: Vec<Scenario> = (0..3).map(|i| run(i + 4, law, 0.6)).collect();
        let refs: Vec<&Scenario> = runs.iter().collect();
        for (s, o) in runs.iter().zip(simulate_batch(&refs, &|| false)) {
            assert_eq!(bits(&o.unwrap()), alone(s), "{law}");
        }
    }
}

/// Runs of different laws and gains share a batch (a comparison, a gain sweep: each lane
/// runs its own law), and each keeps its bits alone.
#[test]
fn different_laws_and_gains_share_a_batch_bitwise() {
    let mut runs: Vec<Scenario> =
        ["hosm_smdo", "smc_sign", "hosm_red", "hosm"].iter().map(|c| run(1, c, 0.6)).collect();
    runs[0].controller.gains_h[3] *= 1.3;
    runs[3].controller.lambda = [0.7, 0.4];
    let mut tau = runs[1].clone(); // the lift frozen with another time constant
    tau.controller.lift = LiftTreatment::FilteredCommand { tau: 0.5 };
    let [r0, r1, r2, r3] = [&runs[0], &runs[1], &runs[2], &runs[3]];
    let batches: [&[&Scenario]; 3] = [&[r0, r1, r2, r3], &[r2, &tau, r0, r3], &[r3, r0, &tau, r1, r2, r0, r1, r3]];
    for batch in batches {
        assert!(batch.iter().all(|s| batchable(batch[0], s)));
        for (s, o) in batch.iter().zip(simulate_batch(batch, &|| false)) {
            let o = o.unwrap();
            assert!(o.success, "{}", o.message);
            assert_eq!(bits(&o), alone(s), "{:?}", s.controller.kind);
        }
    }
    let mut removed = runs[1].clone();
    removed.controller.lift = LiftTreatment::Removed;
    assert!(!batchable(&runs[0], &removed), "one linearization serves the batch: the lift is treated alike");
}

/// Hong's law runs in lanes for HOSM batches with one discretization (implicit or explicit
/// top level); batches whose laws cannot share the vector code (another homogeneity degree
/// changes the top level's powers, or mixed discretizations) run their laws lane by lane.
/// Every run keeps its bits alone either way, over a run long enough for the laws' cached
/// powers to be retaken many times.
#[test]
fn hosm_laws_in_lanes_keep_their_bits() {
    use fahv_core::discretization::Discretization::{Explicit, Implicit};
    let family = |f: &dyn Fn(usize, &mut Scenario)| -> Vec<Scenario> {
        (0..8)
            .map(|i| {
                let mut s = run(i, if i % 4 == 2 { "hosm" } else { "hosm_smdo" }, 4.0);
                f(i, &mut s);
                s
            })
            .collect()
    };
    let batches = [
        family(&|_, _| {}),
        family(&|_, s| s.controller.law_step = Explicit),
        family(&|i, s| s.controller.law_step = if i == 1 { Explicit } else { Implicit }),
        family(&|i, s| s.controller.p = if i == 3 { -0.05 } else { -0.1 }),
        // An SMC law among them runs its law lane by lane beside the packed ones.
        family(&|i, s| {
            if i == 1 {
                *s = run(i, "smc_sat", 4.0);
            }
        }),
        // An explicit observer takes its sample lane by lane beside the paper's in lanes.
        family(&|i, s| {
            if i == 0 {
                s.controller.observer_step = Explicit;
            }
        }),
        // Each lane's own limits (some saturating) and frozen-lift time constant.
        family(&|i, s| {
            s.controller.lift = LiftTreatment::FilteredCommand { tau: 0.02 * (i + 1) as f64 };
            if i % 2 == 1 {
                s.controller.limits = Some(Limits { phi_c: [0.0, 0.12 + 0.01 * i as f64], delta_e: [-0.3, 0.3] });
            }
        }),
    ];
    for runs in &batches {
        let refs: Vec<&Scenario> = runs.iter().collect();
        assert!(refs.iter().all(|s| batchable(refs[0], s)));
        for (s, o) in runs.iter().zip(simulate_batch(&refs, &|| false)) {
            let o = o.unwrap();
            assert!(o.success, "{}", o.message);
            assert_eq!(bits(&o), alone(s), "{:?} p={}", s.controller.law_step, s.controller.p);
            // The limited runs do saturate.
            assert!(s.controller.limits.is_none() || o.metrics.saturation_events > 1000);
        }
    }
}

/// A lane that leaves the domain, one that starts outside it and one whose scenario is
/// refused leave the others' bits alone, and fail as they fail alone.
#[test]
fn failing_lanes_are_masked() {
    let good: Vec<Scenario> = (0..2).map(|i| run(i, "hosm_smdo", 0.8)).collect();
    let mut leaves = good[0].clone();
    leaves.x0[2] = leaves.truth.envelope.alpha_max - 1e-4; // alpha about to leave its range
    leaves.x0[3] = 0.05;
    let mut outside = good[1].clone();
    outside.x0[0] = outside.truth.envelope.v_max + 1.0;
    let (a, b, l, o) = (&good[0], &good[1], &leaves, &outside);
    let batches: [&[&Scenario]; 3] = [&[a, l, b, o], &[l, o, b, a], &[a, b, a, l, b, a, o, b]];
    for batch in batches {
        assert!(batch.iter().all(|s| batchable(batch[0], s)));
        let got = simulate_batch(batch, &|| false);
        for (s, o) in batch.iter().zip(got) {
            assert_eq!(bits(&o.unwrap()), alone(s));
        }
    }
    let alone_leaves = simulate(&leaves, &|| false).unwrap();
    assert!(!alone_leaves.success && alone_leaves.message.contains("domain"), "{}", alone_leaves.message);
    let mut refused = good[1].clone();
    refused.sim.dt = -1.0;
    assert!(!batchable(&good[0], &refused));
}

/// `simulate_many_lanes` gives the same bits at any width and worker count, in input order,
/// and runs what cannot share a batch alone.
#[test]
fn many_runs_in_lanes_keep_their_order_and_bits() {
    let mut runs: Vec<Scenario> = (0..7).map(|i| run(i, "hosm_smdo", 0.4)).collect();
    runs[3].controller.lift = LiftTreatment::Removed; // not batchable with the others
    assert!(!batchable(&runs[2], &runs[3]) && !batchable(&runs[3], &runs[4]));
    let want: Vec<_> = runs.iter().map(alone).collect();
    let widths = [(1, None), (2, Some(4)), (2, Some(3)), (1, Some(1)), (2, Some(2)), (1, Some(8)), (2, Some(5))];
    for (workers, lanes) in widths {
        let got = simulate_many_lanes(&runs, workers, lanes, &|| false);
        let got: Vec<_> = got.into_iter().map(|o| bits(&o.unwrap())).collect();
        assert_eq!(got, want, "workers {workers} lanes {lanes:?}");
    }
    // Two families interleaved (two step sizes, as `fahv.compare` orders its runs): each
    // family shares batches across the other's runs, and the results stay in input order.
    let mixed: Vec<Scenario> = (0..6)
        .map(|i| {
            let mut s = run(i, if i % 3 == 0 { "smc_sign" } else { "hosm_smdo" }, 0.4);
            if i % 2 == 1 {
                s.sim.dt *= 0.5;
            }
            s
        })
        .collect();
    let want: Vec<_> = mixed.iter().map(alone).collect();
    for lanes in [None, Some(2), Some(3), Some(8)] {
        let got: Vec<_> =
            simulate_many_lanes(&mixed, 2, lanes, &|| false).into_iter().map(|o| bits(&o.unwrap())).collect();
        assert_eq!(got, want, "lanes {lanes:?}");
    }
    for bad in [0, 9, -1] {
        let got = simulate_many_lanes(&runs, 1, Some(bad), &|| false);
        assert!(got.iter().all(|o| matches!(o, Err(e) if e.field() == Some("lanes"))));
    }
}

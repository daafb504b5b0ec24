//! The step-wise loop and user controllers: `Stepper` gives bitwise `simulate`'s run, a
//! horizon can be extended, and an `External` law passes the limits and the finite check.

use fahv_core::control::{build, External, Limits, Measurement};
use fahv_core::sim::{advance, simulate, simulate_with, Outcome, Scenario, Stepper};
use fahv_core::Vehicle;

fn case1(duration: f64) -> Scenario {
    let mut sc = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
    sc.sim.duration = duration;
    sc
}

fn bits(o: &Outcome) -> Vec<u64> {
    let r = &o.record;
    let mut v: Vec<u64> = r.time.iter().map(|x| x.to_bits()).collect();
    for tr in [&r.states, &r.inputs, &r.ref_v, &r.d_hat] {
        for i in 0..tr.channels() {
            v.extend(tr.channel(i).iter().map(|x| x.to_bits()));
        }
    }
    v.extend(o.metrics.values().iter().map(|x| x.to_bits()));
    v
}

#[test]
fn stepping_to_the_end_is_simulate_bitwise() {
    let sc = case1(0.5);
    let want = simulate(&sc, &|| false).unwrap();
    let law = build(&sc.controller, &sc.design, sc.u0[1]).unwrap();
    let mut st = Stepper::new(sc.clone(), law).unwrap();
    let mut n = 0;
    while advance(&mut st, None) {
        n += 1;
    }
    assert_eq!(n, want.steps);
    let got = st.finish();
    assert_eq!((got.success, &got.message, got.steps), (true, &want.message, want.steps));
    assert_eq!(bits(&got), bits(&want));
}

#[test]
fn a_finished_run_continues_as_one_longer_run() {
    let long = simulate(&case1(0.4), &|| false).unwrap();
    let sc = case1(0.2);
    let law = build(&sc.controller, &sc.design, sc.u0[1]).unwrap();
    let mut st = Stepper::new(&sc, law).unwrap();
    while advance(&mut st, None) {}
    assert_eq!(st.steps(), (200, 200));
    st.extend_to(400);
    while advance(&mut st, None) {}
    let got = st.finish();
    // The same samples (0.2 s is on the recording grid); the final-window metrics depend on
    // the horizon.
    assert_eq!(got.record.time, long.record.time);
    for (a, b) in [(&got.record.states, &long.record.states), (&got.record.d_hat, &long.record.d_hat)] {
        for i in 0..a.channels() {
            assert_eq!(a.channel(i), b.channel(i));
        }
    }
    assert_eq!(got.metrics.max_abs_err_h.to_bits(), long.metrics.max_abs_err_h.to_bits());
}

#[test]
fn external_laws_pass_limits_and_fail_on_non_finite_outputs() {
    let mut sc = case1(0.05);
    sc.controller.limits = Some(Limits { phi_c: [0.0, 0.1], delta_e: [-0.2, 0.2] });
    let law = External { law: |_t: f64, _m: &Measurement| Ok([0.5, -1.0]), limits: sc.controller.limits };
    let o = simulate_with(&sc, law, &|| false).unwrap();
    assert!(o.success, "{}", o.message);
    assert!(o.record.inputs.channel(0).iter().all(|u| *u == 0.1));
    assert!(o.record.inputs.channel(1).iter().all(|u| *u == -0.2));
    assert_eq!(o.metrics.saturation_events, 51);
    let law =
        External { law: |t: f64, _m: &Measurement| Ok([if t > 0.01 { f64::NAN } else { 0.1 }, 0.0]), limits: None };
    let o = simulate_with(&sc, law, &|| false).unwrap();
    assert!(!o.success);
    assert!(
        o.message.starts_with("controller failed at t = 0.011 s") && o.message.contains("non-finite"),
        "{}",
        o.message
    );
}

//! Bounded resources and the controller's faults: a run whose record would not fit the limit
//! is refused before anything is allocated, and a controller that outputs a non-finite input
//! stops the run as the controller's fault.

use fahv_core::control::ControllerKind;
use fahv_core::limits::{max_record_bytes, set_max_record_bytes, DEFAULT_MAX_RECORD_BYTES};
use fahv_core::sim::{simulate, simulate_many, Record, Scenario};
use fahv_core::Vehicle;
use std::sync::Mutex;

/// The limit is process-wide: the tests that change it or need the default take turns.
static LIMIT: Mutex<()> = Mutex::new(());

fn case1() -> Scenario {
    Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap()
}

/// 1e6 s recorded at every 1-ms step would ask for ~296 GB; the run is refused with an error
/// naming record_every, duration and dt and the estimate, before any allocation.
#[test]
fn a_record_larger_than_the_limit_is_refused_up_front() {
    let mut sc = case1();
    sc.sim.duration = 1e6;
    sc.sim.record_every = 1;
    let e = simulate(&sc, &|| false).unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.field(), Some("record_every"), "{msg}");
    for needle in ["duration = 1000000 s", "dt = 0.001 s", "every 1 step", "296.0 GB", "FAHV_MAX_RECORD_BYTES"] {
        assert!(msg.contains(needle), "{needle:?} not in {msg}");
    }
    assert!(sc.validate().is_err());
}

/// The estimate is the record the loop reserves, and the limit can be changed at run time.
#[test]
fn the_estimate_is_exact_and_the_limit_adjustable() {
    let _turn = LIMIT.lock().unwrap();
    let mut sc = case1();
    sc.sim.duration = 0.5;
    sc.sim.record_every = 7;
    let (samples, bytes) = sc.recorded_samples().unwrap();
    let out = simulate(&sc, &|| false).unwrap();
    assert_eq!(out.record.time.len(), samples);
    assert_eq!(bytes, (samples * Record::CHANNELS * 8) as f64);
    assert_eq!(max_record_bytes().unwrap(), DEFAULT_MAX_RECORD_BYTES);
    set_max_record_bytes(Some(bytes as u64 - 1)).unwrap();
    let refused = simulate(&sc, &|| false).map(|_| ()).unwrap_err();
    set_max_record_bytes(Some(bytes as u64)).unwrap();
    let fits = simulate(&sc, &|| false).map(|_| ());
    // A batch holds its records together: two runs that fit one by one may not fit together.
    let batch = simulate_many(&[sc.clone(), sc.clone()], 2, &|| false);
    set_max_record_bytes(None).unwrap();
    assert_eq!(refused.field(), Some("record_every"));
    assert!(fits.is_ok());
    for r in batch {
        let e = r.map(|_| ()).unwrap_err();
        assert!(e.to_string().contains("the batch's 2 runs would record"), "{e}");
    }
    assert_eq!(simulate_many(&[sc.clone(), sc], 2, &|| false).iter().filter(|r| r.is_ok()).count(), 2);
    assert!(set_max_record_bytes(Some(0)).is_err());
}

/// Reaching gains of 1e308 make the sign law output inf: the run stops at once, blaming the
/// controller and naming the input, instead of reporting a non-finite plant state a step later;
/// the initial sample is kept.
#[test]
fn a_non_finite_controller_output_is_the_controllers_fault() {
    let _turn = LIMIT.lock().unwrap();
    let mut sc = case1();
    sc.sim.duration = 1.0;
    sc.controller.kind = ControllerKind::SmcSign;
    sc.controller.smc.k = [1e308, 1e308];
    let out = simulate(&sc, &|| false).unwrap();
    assert!(!out.success);
    assert!(out.message.starts_with("controller produced a non-finite phi_c at t = 0 s"), "{}", out.message);
    assert_eq!((out.t_end, out.steps, out.record.time.len()), (0.0, 0, 1));
    assert!(out.record.states.channel(0).iter().all(|v| v.is_finite()));
}

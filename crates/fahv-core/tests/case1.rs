//! The paper's Case 1 on parker2007, nominal and at the corners of the eq (4) uncertainty box.

use fahv_core::plant::{ix, Uncertainty};
use fahv_core::sim::{simulate, Scenario};
use fahv_core::trim::trim;
use fahv_core::Vehicle;

fn case1() -> Scenario {
    Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap()
}

#[test]
fn nominal_case1_tracks_and_ends_in_the_final_trim() {
    let sc = case1();
    let out = simulate(&sc, &|| false).unwrap();
    assert!(out.success, "{}", out.message);
    let m = out.metrics;
    assert!(m.max_abs_err_v_after <= 0.05, "V after 30 s: {}", m.max_abs_err_v_after);
    assert!(m.max_abs_err_h_after <= 1.0, "h after 30 s: {}", m.max_abs_err_h_after);
    assert!(m.final_abs_err_v <= 1e-3, "V last 10 s: {}", m.final_abs_err_v);
    assert!(m.final_abs_err_h <= 1e-2, "h last 10 s: {}", m.final_abs_err_h);
    // The final state is the open-loop trim at the commanded condition.
    let fin = trim(&sc.truth, 7810.0, 87000.0, &Uncertainty::default()).unwrap();
    let n = out.record.time.len() - 1;
    let a_end = out.record.states.channel(ix::ALPHA)[n];
    let de_end = out.record.inputs.channel(1)[n];
    let phi_end = out.record.inputs.channel(0)[n];
    assert!((a_end - fin.state[ix::ALPHA]).abs() < 1e-5, "alpha {a_end} vs trim {}", fin.state[ix::ALPHA]);
    assert!((de_end - fin.inputs[1]).abs() < 1e-4, "delta_e {de_end} vs trim {}", fin.inputs[1]);
    assert!((phi_end - fin.inputs[0]).abs() < 1e-4, "phi {phi_end} vs trim {}", fin.inputs[0]);
    assert!(out.record.states.channel(ix::GAMMA)[n].abs() < 1e-6);
}

#[test]
fn chattering_free_total_variation_does_not_grow_when_dt_is_halved() {
    let mut sc = case1();
    sc.sim.duration = 120.0;
    let a = simulate(&sc, &|| false).unwrap().metrics;
    sc.sim.dt /= 2.0;
    sc.sim.record_every *= 2;
    let b = simulate(&sc, &|| false).unwrap().metrics;
    for (x, y) in [(a.tv_phi_c, b.tv_phi_c), (a.tv_delta_e, b.tv_delta_e)] {
        assert!(y <= 1.05 * x, "TV grew from {x} to {y} when dt was halved");
    }
}

#[test]
fn uncertainty_corners_track() {
    let base = case1();
    for corner in 0..16u32 {
        let mult: [f64; 4] = std::array::from_fn(|i| if corner >> i & 1 == 1 { 1.1 } else { 0.9 });
        let mut sc = base.clone();
        sc.uncertainty = Uncertainty::from_array(mult);
        sc.sim.tracking_from = 100.0;
        let out = simulate(&sc, &|| false).unwrap();
        assert!(out.success, "{mult:?}: {}", out.message);
        let m = out.metrics;
        eprintln!(
            "{mult:?}: V after 100 s {:.2e}, h {:.2e}; last 10 s V {:.2e} h {:.2e}",
            m.max_abs_err_v_after, m.max_abs_err_h_after, m.final_abs_err_v, m.final_abs_err_h
        );
        assert!(m.max_abs_err_v_after <= 0.01, "{mult:?} V after 100 s: {}", m.max_abs_err_v_after);
        assert!(m.max_abs_err_h_after <= 2.0, "{mult:?} h after 100 s: {}", m.max_abs_err_h_after);
        assert!(m.final_abs_err_v <= 1e-3, "{mult:?} V last 10 s: {}", m.final_abs_err_v);
        assert!(m.final_abs_err_h <= 0.1, "{mult:?} h last 10 s: {}", m.final_abs_err_h);
    }
}

/// The extension hosm_red (docs/paper-deviations.md E1) on the rigid truth at the worst corner
/// of eq (4): the paper's law is still 3.75 ft off after 60 s there (docs/results.md); the
/// differentiators' correction of the lower derivatives brings it under 0.05 ft.
#[test]
fn hosm_red_rejects_the_model_error_below_the_top_of_the_chain() {
    use fahv_core::control::ControllerKind;
    let mut sc = case1();
    sc.sim.duration = 100.0;
    sc.uncertainty = Uncertainty { cl: 0.9, cd: 1.1, cm: 1.1, ct: 0.9 };
    let run = |kind| {
        let mut s = sc.clone();
        s.controller.kind = kind;
        let out = simulate(&s, &|| false).unwrap();
        assert!(out.success, "{kind:?}: {}", out.message);
        let (t, h, hd) = (&out.record.time, out.record.states.channel(ix::H), out.record.ref_h.channel(0));
        (0..t.len()).filter(|&k| t[k] >= 60.0).map(|k| (h[k] - hd[k]).abs()).fold(0.0, f64::max)
    };
    let (paper, red) = (run(ControllerKind::HosmSmdo), run(ControllerKind::HosmRed));
    assert!(paper > 1.0, "the paper's law at this corner: {paper} ft");
    assert!(red < 0.05, "hosm_red at this corner: {red} ft after 60 s (paper's law {paper} ft)");
}

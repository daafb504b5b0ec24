"""The Python simulation API on Case 1 (the bounds themselves are also tested in Rust)."""

import fahv
import matplotlib.figure
import numpy as np
import pytest

# The documented bounds are the rigid truth's (docs/results.md); the flexible default has its own tests.
RIGID = "parker2007"


@pytest.fixture(scope="module")
def case1():
    return fahv.simulate(fahv.scenarios.case1(RIGID))


def test_case1_result_shapes_and_tracking(case1):
    r = case1
    n = r.time.size
    assert r.success, r.message
    assert r.states.shape == (13, n) and r.inputs.shape == (2, n)
    assert r.time[0] == 0 and r.time[-1] == pytest.approx(300.0)
    assert set(r.references) >= {"V_d", "V_d_dot", "V_d_ddot", "V_d_dddot", "h_d", "h_d_ddddot"}
    assert set(r.sliding) == {"s1", "s1_dot", "s1_ddot", "s2", "s2_dot", "s2_ddot", "s2_dddot"}
    assert r.disturbance_estimate.shape == (2, n)
    m = r.metrics
    for key in ["max_abs_err_V", "max_abs_err_h", "rms_err_V", "rms_err_h", "final_abs_err_V", "final_abs_err_h",
                "tv_phi_c", "tv_delta_e", "settle_time_s1", "settle_time_s2", "max_abs_phi_c", "max_abs_delta_e"]:
        assert key in m
    assert m["max_abs_err_V_after"] <= 0.05 and m["max_abs_err_h_after"] <= 1.0
    assert m["final_abs_err_V"] <= 1e-3 and m["final_abs_err_h"] <= 1e-2
    # The recorded errors agree with the streaming metrics (recorded every 10th step).
    e = r.errors
    assert np.max(np.abs(e["e_h"][r.time >= 30])) <= m["max_abs_err_h_after"] * (1 + 1e-12)
    assert r.states[0, -1] == pytest.approx(7810.0, abs=1e-3)
    assert r.states[4, -1] == pytest.approx(87000.0, abs=1e-2)


def test_to_pandas_and_plots(case1):
    pytest.importorskip("pandas")
    df = case1.to_pandas()
    assert list(df.columns[:3]) == ["time", "V", "gamma"]
    assert len(df) == case1.time.size
    for fig in (case1.plot(), case1.plot_flight_states(), case1.plot_elastic(), case1.plot_sliding()):
        assert isinstance(fig, matplotlib.figure.Figure)


def test_deterministic_bitwise():
    sc = fahv.scenarios.case1(RIGID)
    sc.duration = 20.0
    a, b = fahv.simulate(sc), fahv.simulate(sc)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.inputs, b.inputs)


def test_the_run_takes_the_whole_steps_that_fit_in_its_duration():
    # 0.3125 s at 1 ms is 312.5 steps: the run stops at 0.312 s, not past its horizon
    # (a rounded step count ran to 0.313 s); a multiple of dt whose division rounds down
    # (0.7 / 1e-3 = 699.9999999999999) still runs all its steps.
    for duration, steps in [(0.3125, 312), (0.7, 700), (0.0004, 0)]:
        r = fahv.simulate(fahv.scenarios.case1(RIGID).copy(duration=duration, record_every=1))
        assert r.success, r.message
        assert r.time.size == steps + 1 and r.t_end == pytest.approx(steps * 1e-3, abs=1e-12)
        assert r.t_end <= duration + 1e-12  # k dt itself rounds


def test_scenario_is_editable_and_validated():
    sc = fahv.scenarios.case1(RIGID)
    assert (sc.vehicle, sc.dt, sc.duration, sc.controller) == ("parker2007", 1e-3, 300.0, "hosm_smdo")
    assert sc.uncertainty == {"C_L": 1.0, "C_D": 1.0, "C_M": 1.0, "C_T": 1.0}
    for change, match in [({"dt": 0.0}, "dt"), ({"dt": 0.5}, "dt"), ({"duration": -1.0}, "duration"),
                          ({"controller": "pid"}, "controller"), ({"vehicle": "x-15"}, "vehicle"),
                          ({"uncertainty": {"C_L": float("nan")}}, "uncertainty"), ({"record_every": 0}, "record_every")]:
        with pytest.raises(fahv.InvalidInputError, match=match):
            fahv.simulate(sc.copy(**change))


def test_domain_guard_stops_with_reason_and_keeps_data():
    sc = fahv.scenarios.case1(RIGID)
    sc.dh = 40000.0  # a step far beyond the envelope: the controller pitches past 10 deg
    sc.duration = 600.0
    r = fahv.simulate(sc)
    assert not r.success
    assert r.message.startswith("left the model's domain at t = ") and "alpha" in r.message
    assert 0 < r.t_end < 600 and r.time[-1] <= r.t_end and r.time.size > 10
    assert np.all(np.isfinite(r.states))


def test_actuator_limits_clamp_and_count_saturation():
    sc = fahv.scenarios.case1(RIGID)
    sc.duration = 60.0
    free = fahv.simulate(sc)
    assert free.metrics["saturation_events"] == 0 and free.metrics["max_abs_phi_c"] > 0.36
    wide = fahv.simulate(sc.copy(controller_options=fahv.ControllerOptions(limits={"phi_c": (0.0, 1.2), "delta_e": (-0.5, 0.5)})))
    np.testing.assert_array_equal(wide.inputs, free.inputs)  # limits that never bind change nothing
    assert wide.metrics["saturation_events"] == 0
    tight_limits = {"phi_c": (0.0, 0.35), "delta_e": (-0.5, 0.5)}
    tight = fahv.simulate(sc.copy(controller_options=fahv.ControllerOptions(limits=tight_limits)))
    assert tight.success, tight.message
    assert tight.inputs[0].max() <= 0.35 and tight.metrics["max_abs_phi_c"] <= 0.35
    assert tight.metrics["saturation_events"] > 0


def test_fourth_order_prefilter_starts_the_chains_at_rest():
    base = fahv.scenarios.case1(RIGID)
    base.duration = 120.0
    second = fahv.simulate(base)
    fourth = fahv.simulate(base.copy(prefilter={"omega": 0.06, "zeta": 0.95, "order": 4}))
    assert fourth.success, fourth.message
    # The paper's filter makes h_d'' jump to 7.2 ft/s^2 at t = 0; the cascade starts smoothly.
    assert second.references["h_d_ddot"][1] == pytest.approx(7.2, rel=1e-2)
    assert abs(fourth.references["h_d_ddot"][1]) < 0.01
    assert np.max(np.abs(fourth.sliding["s2"])) < 0.1 * np.max(np.abs(second.sliding["s2"]))
    assert fourth.metrics["final_abs_err_h"] < 1e-2


def test_elevator_lift_treatment_matters_as_documented():
    """docs/paper-deviations.md D9: dropping the elevator's lift from the design model leaves
    about 100 ft of altitude error after 30 s on parker2007; the filtered deflection 0.46 ft."""
    sc = fahv.scenarios.case1(RIGID)
    sc.duration = 60.0
    removed = fahv.simulate(sc.copy(controller_options=fahv.ControllerOptions(elevator_lift="removed")))
    filtered = fahv.simulate(sc)
    assert removed.metrics["max_abs_err_h_after"] > 50
    assert filtered.metrics["max_abs_err_h_after"] < 1


def test_levant_observer_gains_are_an_option():
    sc = fahv.scenarios.case1(RIGID)
    sc.duration = 60.0
    lev = fahv.simulate(sc.copy(controller_options=fahv.ControllerOptions(smdo_lambda=(2.0, 1.5, 1.1))))
    paper = fahv.simulate(sc)
    assert lev.success and not np.array_equal(lev.disturbance_estimate, paper.disturbance_estimate)
    assert lev.metrics["max_abs_err_h_after"] < 1

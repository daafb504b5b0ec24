"""The Python simulation API on Case 1 (the bounds themselves are also tested in Rust)."""

import matplotlib.figure
import numpy as np
import pytest

import fahv


@pytest.fixture(scope="module")
def case1():
    return fahv.simulate(fahv.scenarios.case1())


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
    sc = fahv.scenarios.case1()
    sc.duration = 20.0
    a, b = fahv.simulate(sc), fahv.simulate(sc)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.inputs, b.inputs)


def test_scenario_is_editable_and_validated():
    sc = fahv.scenarios.case1()
    assert (sc.vehicle, sc.dt, sc.duration, sc.controller) == ("parker2007", 1e-3, 300.0, "hosm_smdo")
    assert sc.uncertainty == {"C_L": 1.0, "C_D": 1.0, "C_M": 1.0, "C_T": 1.0}
    for change, match in [({"dt": 0.0}, "dt"), ({"dt": 0.5}, "dt"), ({"duration": -1.0}, "duration"),
                          ({"controller": "pid"}, "controller"), ({"vehicle": "x-15"}, "vehicle"),
                          ({"uncertainty": {"C_L": float("nan")}}, "uncertainty"), ({"record_every": 0}, "record_every")]:
        with pytest.raises(fahv.InvalidInputError, match=match):
            fahv.simulate(sc.copy(**change))


def test_domain_guard_stops_with_reason_and_keeps_data():
    sc = fahv.scenarios.case1()
    sc.dh = 40000.0  # a step far beyond the envelope: the controller pitches past 10 deg
    sc.duration = 600.0
    r = fahv.simulate(sc)
    assert not r.success
    assert r.message.startswith("left the model's domain at t = ") and "alpha" in r.message
    assert 0 < r.t_end < 600 and r.time[-1] <= r.t_end and r.time.size > 10
    assert np.all(np.isfinite(r.states))

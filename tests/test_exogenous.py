"""Commands, disturbances, the elevator actuator and the sensor model through the public API:
`Reference`, `Profile`, the scenario fields, the recorded channels, files, `Simulator`."""

import fahv
import numpy as np
import pytest
from fahv import Profile, Reference
from fahv import scenario_file as sf
from fahv.errors import InvalidInputError, UnknownNameError


def base(duration=5.0, **kw):
    return fahv.scenarios.case1("parker2007").copy(duration=duration, record_every=1, **kw)


def full(duration=5.0):
    """A scenario with every exogenous input on."""
    sc = base(duration)
    sc.reference = Reference.table([0, 2, 4], h=[85000, 85200, 85200])
    sc.disturbances = {"V": Profile.step(1.0, 0.5), "Q": Profile.pulse(2, 2.5, 1e-3),
                       "gust": Profile.random(3.0, 1.0, duration, seed=4)}
    sc.actuator = {"omega": 40.0, "rate_limit": 0.5}
    sc.sensor = {"delay": 0.005, "noise": {"h": 0.5, "Q": 1e-5}, "seed": 2}
    return sc


def test_the_default_records_no_exogenous_channels():
    r = fahv.simulate(base(1.0))
    assert r.exogenous == {} and r.measured is None
    assert np.array_equal(r.signal("h_measured"), r.states[4])


def test_a_polynomial_reference_function_is_the_reference():
    """Reference.function gives the reference at the samples exactly as the function did."""
    sc = base(3.0)
    v0, h0 = sc.V0, sc.h0

    def ref(t):
        z = np.zeros_like(t)
        return {"V_d": v0 + 0.5 * t**2, "V_d_dot": t, "V_d_ddot": 1.0 + z, "V_d_dddot": z, "V_d_ddddot": z,
                "h_d": h0 + 2.0 * t**3, "h_d_dot": 6.0 * t**2, "h_d_ddot": 12.0 * t, "h_d_dddot": 12.0 + z,
                "h_d_ddddot": z}

    sc.reference = Reference.function(ref)
    r = fahv.simulate(sc)
    assert r.success, r.message
    want = ref(r.time)
    for k in ("V_d", "V_d_dot", "h_d", "h_d_ddot", "h_d_dddot"):
        np.testing.assert_array_equal(r.references[k], want[k], err_msg=k)


def test_the_step_given_as_a_function_reproduces_the_step():
    """The paper's filtered step handed over as a reference function (its recorded values
    and derivatives at the samples) runs the same loop: only the error integrals' mid-step
    references come from the Taylor polynomial."""
    sc = base(5.0)
    want = fahv.simulate(sc)
    sc.reference = Reference.function(lambda t: {k: want.references[k] for k in fahv.reference.REFERENCE_KEYS})
    got = fahv.simulate(sc)
    assert np.max(np.abs(got.states[4] - want.states[4])) < 1e-6
    assert np.max(np.abs(got.states[0] - want.states[0])) < 1e-7


def test_a_reference_function_with_missing_keys_names_the_field():
    sc = base(1.0)
    sc.reference = Reference.function(lambda t: {"V_d": t, "h_d": t})
    with pytest.raises(InvalidInputError) as e:
        fahv.simulate(sc)
    assert e.value.field == "reference" and "h_d_dot" in str(e.value)


def test_table_commands_are_prefiltered_and_held():
    sc = base(400.0).copy(record_every=100)
    sc.reference = Reference.table([0, 50, 100], V=[7710, 7760, 7760], h=[85000, 86000, 86000])
    r = fahv.simulate(sc)
    assert r.success, r.message
    # Long after the last knot the prefiltered reference sits on the held command.
    assert abs(r.references["h_d"][-1] - 86000) < 1e-3 and abs(r.references["V_d"][-1] - 7760) < 1e-4
    assert abs(r.states[4][-1] - 86000) < 1.0


def test_recorded_disturbances_are_the_profiles():
    sc = full()
    r = fahv.simulate(sc)
    assert r.success, r.message
    for key, name in (("V", "d_V"), ("Q", "d_Q"), ("gust", "w_gust")):
        np.testing.assert_allclose(r.exogenous[name], sc.disturbances[key](r.time), rtol=1e-13, atol=1e-15,
                                   err_msg=name)
    assert not np.any(r.exogenous["d_gamma"])


def test_the_actuator_limits_what_the_plant_sees():
    r = fahv.simulate(full())
    applied = r.exogenous["delta_e_applied"]
    rate = np.abs(np.diff(applied)) / r.scenario.dt
    assert rate.max() <= 0.5 * (1 + 1e-9)
    assert not np.array_equal(applied, r.inputs[1])


def test_the_controller_sees_the_delayed_noisy_state():
    """A user controller receives exactly `result.measured`: the state 5 steps ago plus noise."""
    sc = full()
    seen = []
    u0 = sc.initial_condition()[1]

    def hold(t, x, ref):
        seen.append(np.array(x))
        return float(u0[0]), float(u0[1])

    sc.disturbances = {}
    r = fahv.simulate(sc, controller=hold)
    seen = np.array(seen).T
    np.testing.assert_array_equal(seen[:, : r.time.size], r.measured[:, : seen.shape[1]])
    noise = r.measured[4, 5:] - r.states[4, :-5]
    assert 0.4 < noise.std() < 0.6 and abs(noise.mean()) < 0.1
    np.testing.assert_array_equal(r.measured[0, 5:], r.states[0, :-5])


def test_simulator_steps_to_simulate_with_everything_on():
    sc = full(2.0)
    want = fahv.simulate(sc)
    sim = fahv.Simulator(sc)
    while sim.step():
        pass
    got = sim.result()
    np.testing.assert_array_equal(got.states, want.states)
    np.testing.assert_array_equal(got.measured, want.measured)


def test_the_scenario_file_keeps_every_exogenous_field():
    sc = full()
    text = sf.dumps(sc)
    back = sf.loads(text).scenario
    assert back.to_spec() == sc.to_spec()
    assert "[actuator]" in text and "[sensor]" in text and 'kind = "table"' in text


@pytest.mark.parametrize("change, field", [
    ({"actuator": {"omega": 5000.0}}, "dt"),
    ({"actuator": {"position": (0.2, -0.2)}}, "actuator.position"),
    ({"sensor": {"delay": 0.0005}}, "sensor.delay"),
    ({"disturbances": {"V": {"timepts": [0.0, 0.0], "values": [1.0, 2.0]}}}, "disturbances.V.timepts"),
    ({"reference": {"kind": "table", "timepts": [0.0, 1.0], "V": [1.0], "h": [1.0, 2.0]}}, "reference.V"),
])
def test_bad_exogenous_values_name_their_field(change, field):
    with pytest.raises(InvalidInputError) as e:
        fahv.simulate(base(1.0).copy(**change))
    assert e.value.field == field, str(e.value)


def test_an_unknown_sensor_state_lists_the_names():
    with pytest.raises(UnknownNameError) as e:
        fahv.simulate(base(1.0).copy(sensor={"noise": {"altitude": 1.0}}))
    assert e.value.field == "sensor.noise" and "alpha" in str(e.value)


def test_profiles_by_hand():
    p = Profile.pulse(1.0, 2.0, 3.0)
    np.testing.assert_array_equal(p([0.5, 1.5, 2.5]), [0.0, 3.0, 0.0])
    s = Profile.sine(2.0, 0.5, 4.0)
    t = np.linspace(0, 4, 101)
    assert np.max(np.abs(s(t) - 2.0 * np.sin(np.pi * t))) < 2.0 * (np.pi / 64) ** 2 / 2 * 1.01
    a, b = Profile.random(1.0, 2.0, 10.0, seed=3), Profile.random(1.0, 2.0, 10.0, seed=3)
    assert a == b and a != Profile.random(1.0, 2.0, 10.0, seed=4)
    assert len(a.timepts) == 41 and a.timepts[1] == 0.25


def test_monte_carlo_runs_draw_their_own_sensor_noise():
    sc = base(0.5).copy(record_every=1, sensor={"noise": {"h": 1.0}})
    from fahv.montecarlo import _run_scenario
    s0, s1 = (_run_scenario(sc, 0, i, 0.1, 1) for i in (0, 1))
    assert s0.sensor["seed"] != s1.sensor["seed"]
    assert _run_scenario(sc, 0, 0, 0.1, 1).sensor == s0.sensor


def test_plot_exogenous_has_its_panels():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    fig = fahv.simulate(full(1.0)).plot_exogenous()
    assert len(fig.axes) == 8
    assert all(a.get_ylabel() for a in fig.axes)


def test_the_record_estimate_counts_the_exogenous_channels():
    sc = base(1.0).copy(sensor={"delay": 0.002})
    res = fahv.simulate(sc)
    channels = fahv._core.RECORD_CHANNELS + len(fahv.result.EXOGENOUS_NAMES) + len(fahv.STATE_NAMES)
    assert sc.recorded_bytes() == res.time.size * channels * 8

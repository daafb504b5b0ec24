"""User controllers through `fahv.simulate(controller=...)`, step-wise runs through
`fahv.Simulator`, and the built-in laws as components (`fahv.controllers`)."""

import dataclasses

import fahv
import numpy as np
import pytest
from _support import same_run as same

V, H = fahv.STATE_NAMES.index("V"), fahv.STATE_NAMES.index("h")


def short(duration=0.3, **kw):
    return dataclasses.replace(fahv.scenarios.case1(), duration=duration, **kw)


def test_the_builtin_law_as_a_component_reproduces_the_builtin_run_bitwise():
    sc = short()
    a = fahv.simulate(sc)
    b = fahv.simulate(sc, controller=fahv.controllers.HosmSmdo(sc))
    assert b.success, b.message
    assert np.array_equal(a.states, b.states) and np.array_equal(a.inputs, b.inputs)
    # A user law has no sliding variables or estimates: recorded as NaN.
    assert np.isnan(b.disturbance_estimate).all()


def test_a_user_controller_sees_the_measured_state_and_the_reference_once_per_sample():
    sc = short(0.05)
    calls = []
    hosm = fahv.controllers.HosmSmdo(sc)

    def law(t, x, ref):
        calls.append((t, x.copy(), dict(ref)))
        return hosm.update(t, x, ref)

    res = fahv.simulate(sc, controller=law)
    assert len(calls) == 51 and res.time.size == 6  # every step; recorded every 10th
    t, x, ref = calls[10]
    assert t == pytest.approx(res.time[1]) and np.array_equal(x, res.states[:, 1])
    assert set(res.references) <= set(ref) and {"int_e_V", "int_e_h"} <= set(ref)
    assert ref["h_d_dot"] == res.references["h_d_dot"][1]


def test_simulator_stepped_to_the_end_is_simulate_bitwise_for_builtin_and_user_laws():
    sc = short()
    same(fahv.simulate(sc), _stepped(fahv.Simulator(sc)))
    a = fahv.simulate(sc, controller=fahv.controllers.HosmSmdo(sc))
    b = _stepped(fahv.Simulator(sc, controller=fahv.controllers.HosmSmdo(sc)))
    same(a, b)
    sim = fahv.Simulator(sc)
    assert sim.run() and sim.t == pytest.approx(0.3)
    same(fahv.simulate(sc), sim.result())


def _stepped(sim):
    n = 0
    while sim.step():
        n += 1
    assert n == round(sim.scenario.duration / sim.scenario.dt)
    assert not sim.step()
    return sim.result()


def test_continuing_a_finished_run_keeps_prefilter_observer_and_clock():
    long = fahv.simulate(short(0.4))
    sim = fahv.Simulator(short(0.2))
    sim.run()
    assert not sim.step()
    assert sim.run(0.4) and sim.t == pytest.approx(0.4)
    got = sim.result()
    assert np.array_equal(got.time, long.time) and np.array_equal(got.states, long.states)
    assert np.array_equal(got.disturbance_estimate, long.disturbance_estimate)


def test_step_with_u_overrides_the_controller_for_that_step_and_passes_the_limits():
    sc = short(0.01)
    sc.controller_options.limits = {"phi_c": [0.0, 0.2], "delta_e": [-0.1, 0.1]}
    sim = fahv.Simulator(sc)
    assert sim.step(u=(0.5, -0.5))
    res = sim.result()
    assert tuple(res.inputs[:, 0]) == (0.2, -0.1)
    r = sim.reference
    assert r["h_d"] == pytest.approx(sim.state[H], abs=1.0)


def test_limits_apply_to_user_outputs():
    sc = short(0.05)
    sc.controller_options.limits = {"phi_c": [0.0, 0.2], "delta_e": [-0.1, 0.1]}
    res = fahv.simulate(sc, controller=lambda t, x, ref: (1.0, -1.0))
    assert (res.inputs[0] == 0.2).all() and (res.inputs[1] == -0.1).all()
    assert res.metrics["saturation_events"] == 51  # every sample


def test_an_exception_in_the_controller_is_raised_and_a_non_finite_output_fails_the_run():
    sc = short(0.05)

    def boom(t, x, ref):
        if t > 0.02:
            raise ZeroDivisionError("my bug")
        return (0.1, 0.0)

    with pytest.raises(ZeroDivisionError, match="my bug"):
        fahv.simulate(sc, controller=boom)
    sim = fahv.Simulator(sc, controller=boom)
    with pytest.raises(ZeroDivisionError):
        sim.run()
    assert "Python controller raised" in sim.message
    res = fahv.simulate(sc, controller=lambda t, x, ref: (0.1, np.nan))
    assert not res.success and "non-finite" in res.message and "t = 0 s" in res.message
    with pytest.raises(fahv.InvalidInputError, match="two numbers"):
        fahv.simulate(sc, controller=lambda t, x, ref: None)
    with pytest.raises(fahv.InvalidInputError):
        fahv.simulate(sc, controller=42)

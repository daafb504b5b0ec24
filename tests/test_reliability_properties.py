"""Property-based tests (hypothesis) of the public API: whatever the input, the answer is a
result or a `fahv.FahvError` subclass, never another exception, a crash or a hang."""

from __future__ import annotations

import os

import fahv
import numpy as np
import pytest
from fahv import _core
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

PLANT = fahv.Plant("parker2007")
TRIM = fahv.trim("parker2007")
# Random search locally; a fixed search under CI so that a run there is reproducible.
_CI = bool(os.environ.get("CI"))
FAST = settings(max_examples=150, deadline=None, derandomize=_CI, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=40, deadline=None, derandomize=_CI, suppress_health_check=[HealthCheck.too_slow])

any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
shapes = st.one_of(st.just((13,)), st.just((2,)), hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=14))


def arrays(dtype=np.float64):
    return shapes.flatmap(lambda s: hnp.arrays(dtype, s, elements=any_float if dtype == np.float64 else None))


def state_like():
    """Right-shaped state or input vectors with any floats, or anything array-ish."""
    return st.one_of(
        hnp.arrays(np.float64, 13, elements=any_float),
        arrays(),
        arrays(np.int64),
        arrays(np.float32),
        st.lists(any_float, max_size=15),
        st.none(),
        st.text(max_size=5),
        any_float,
    )


def physical_state():
    """Finite states in a generous box around the flight envelope (V > 0)."""
    box = [(100.0, 2e4), (-1.5, 1.5), (-1.0, 1.0), (-5.0, 5.0), (0.0, 2e5), (0.0, 2.0), (-50.0, 50.0)] + [(-5.0, 5.0)] * 6
    return st.tuples(*[st.floats(lo, hi) for lo, hi in box]).map(np.array)


def outcome(call):
    """Run `call`: a value, or a FahvError (anything else fails the test)."""
    try:
        return call()
    except fahv.FahvError as e:
        assert str(e), "empty error message"
        return e


@FAST
@given(x=state_like(), u=state_like())
def test_plant_derivatives_and_forces_never_raise_foreign_errors(x, u):
    for fn in (PLANT.derivatives, PLANT.forces):
        r = outcome(lambda fn=fn: fn(x, u))
        if isinstance(r, fahv.FahvError):
            # derivatives also refuses finite states outside the envelope (DomainError).
            assert isinstance(r, (fahv.InvalidInputError, fahv.DomainError))
            assert "state" in str(r) or "inputs" in str(r)
        elif fn is PLANT.derivatives:
            assert r.shape == (13,) and r.dtype == np.float64


@FAST
@given(x=physical_state(), u=st.tuples(st.floats(0.0, 2.0), st.floats(-0.5, 0.5)))
def test_plant_is_finite_inside_a_physical_box(x, u):
    dx = PLANT.derivatives(x, u, check_domain=False)  # the box is wider than the envelope
    assert np.all(np.isfinite(dx)), dx
    f = PLANT.forces(x, u)
    assert all(np.isfinite(v) for v in f.values())


@FAST
@given(x=state_like(), u=state_like())
def test_core_functions_called_directly_never_raise_foreign_errors(x, u):
    v = fahv.vehicle("parker2007")._native
    for call in (lambda: _core.derivatives(v, x, u), lambda: _core.linearize(v, x, u),
                 lambda: _core.io_linearize(v, x), lambda: _core.decoupling(v, x, u),
                 lambda: _core.forces(v, x, u, u)):
        r = outcome(call)
        assert not isinstance(r, fahv.InternalError), r


@SLOW
@given(V=st.one_of(any_float, st.floats(5000.0, 11000.0)), h=st.one_of(any_float, st.floats(50000.0, 120000.0)))
def test_trim_gives_a_trim_or_a_fahv_error(V, h):
    r = outcome(lambda: fahv.trim("parker2007", V=V, h=h))
    if isinstance(r, fahv.FahvError):
        assert isinstance(r, (fahv.InvalidInputError, fahv.TrimError)), r
        assert "V" in str(r) or "h" in str(r)
    else:
        assert np.all(np.isfinite(r.state)) and np.all(np.isfinite(r.inputs))
        assert r.residual < 1e-6
        assert r.state[0] == V and r.state[4] == h


@FAST
@given(x=st.one_of(state_like(), physical_state()), de=st.one_of(st.none(), any_float, st.text(max_size=3)))
def test_io_linearization_gives_a_result_or_a_fahv_error(x, de):
    r = outcome(lambda: fahv.io_linearization("parker2007", x, frozen_delta_e=de))
    if not isinstance(r, fahv.FahvError):
        assert r.f.shape == (2,) and r.B.shape == (2, 2)


@FAST
@given(x=physical_state(), de=st.floats(-0.5, 0.5))
def test_io_linearization_is_finite_inside_a_physical_box(x, de):
    r = fahv.io_linearization("parker2007", x, frozen_delta_e=de)
    assert np.all(np.isfinite(r.f)) and np.all(np.isfinite(r.B))


def maybe(strategy):
    """A field value: usually a sensible one, sometimes garbage."""
    return st.one_of(strategy, any_float, st.integers(-3, 3), st.text(max_size=3), st.none())


scenario_fields = st.fixed_dictionaries(
    {},
    optional={
        "dt": maybe(st.sampled_from([1e-3, 2e-3, 5e-4, 1e-2, 0.02])),
        "duration": maybe(st.floats(0.05, 1.0)),
        "record_every": st.one_of(st.integers(-2, 500), st.floats(0, 10), st.text(max_size=2)),
        "dV": maybe(st.floats(-3000.0, 3000.0)),
        "dh": maybe(st.floats(-30000.0, 30000.0)),
        "V0": maybe(st.floats(6500.0, 9500.0)),
        "h0": maybe(st.floats(65000.0, 105000.0)),
        "controller": st.one_of(st.sampled_from(list(fahv.CONTROLLERS)), st.text(max_size=4), st.none()),
        "uncertainty": st.one_of(
            st.fixed_dictionaries({k: st.floats(0.5, 1.5) for k in ("C_L", "C_D", "C_M", "C_T")}),
            st.dictionaries(st.sampled_from(["C_L", "C_D", "C_M", "C_T", "C_X"]), any_float, max_size=3),
            st.lists(any_float, max_size=5),
        ),
        "prefilter": st.fixed_dictionaries(
            {}, optional={"omega": maybe(st.floats(0.01, 2.0)), "zeta": maybe(st.floats(0.3, 1.5)),
                          "order": st.one_of(st.sampled_from([2, 4]), st.integers(-1, 6))}),
        "vehicle": st.one_of(st.sampled_from(["parker2007", "fahv-derived"]), st.text(max_size=4)),
        "tracking_from": maybe(st.floats(0.0, 1.0)),
        "highpass_hz": maybe(st.floats(0.1, 5.0)),
        "initial_state": st.one_of(physical_state(), hnp.arrays(np.float64, 13, elements=any_float)),
    },
)
gains = st.fixed_dictionaries(
    {},
    optional={
        "gains_V": st.one_of(st.tuples(*[st.floats(0.01, 10.0)] * 3), st.lists(any_float, max_size=4)),
        "gains_h": st.one_of(st.tuples(*[st.floats(0.01, 10.0)] * 4), st.lists(any_float, max_size=5)),
        "p": maybe(st.floats(-0.3, 0.05)),
        "smdo_L": maybe(st.floats(0.1, 10.0)),
        "lambda_V": maybe(st.floats(0.1, 2.0)),
        "lift_tau": maybe(st.floats(0.1, 2.0)),
        "elevator_lift": st.sampled_from(["filtered", "removed", "other"]),
        "observer_step": st.sampled_from(["implicit", "explicit", "other"]),
        "law_step": st.sampled_from(["implicit", "explicit", "other"]),
        "limits": st.one_of(st.none(), st.fixed_dictionaries(
            {"phi_c": st.tuples(any_float, any_float), "delta_e": st.tuples(st.floats(-1, 0), st.floats(0, 1))})),
    },
)


@SLOW
@given(fields=scenario_fields, options=gains)
def test_simulate_gives_a_result_or_a_fahv_error(fields, options):
    fields = {"duration": 0.2, **fields}
    if "initial_state" in fields:
        fields["initial_inputs"] = TRIM.inputs
    sc = fahv.scenarios.case1().copy(**fields)
    sc.controller_options = fahv.ControllerOptions(**options)
    r = outcome(lambda: fahv.simulate(sc))
    event(type(r).__name__ if isinstance(r, fahv.FahvError) else f"result, success={r.success}")
    if isinstance(r, fahv.FahvError):
        assert isinstance(r, (fahv.InvalidInputError, fahv.TrimError, fahv.VehicleFileError)), repr(r)
        return
    assert isinstance(r, fahv.SimulationResult)
    assert r.message
    assert r.states.shape == (13, r.time.size)
    if r.time.size == 0:
        # A controller that fails at its very first update (a singular B inside the
        # envelope) leaves no sample. Anything later must.
        assert not r.success and r.t_end == 0.0 and "t = 0 s" in r.message, r.message
        return
    assert np.all(np.isfinite(r.states)), "non-finite samples must not be recorded"
    assert r.t_end <= sc.duration + 1e-9
    if r.success:
        assert r.t_end == pytest.approx(sc.duration, abs=sc.dt)
    else:
        assert r.time[-1] <= r.t_end + 1e-12


sensible_fields = st.fixed_dictionaries(
    {"duration": st.floats(0.05, 1.0)},
    optional={
        "dt": st.sampled_from([1e-3, 2e-3, 5e-4, 5e-3]),  # stable for both vehicles (fastest mode 113 rad/s)
        "record_every": st.integers(1, 500),
        "dV": st.floats(-3000.0, 3000.0),
        "dh": st.floats(-30000.0, 30000.0),
        "controller": st.sampled_from(list(fahv.CONTROLLERS)),
        "uncertainty": st.fixed_dictionaries({k: st.floats(0.5, 1.5) for k in ("C_L", "C_D", "C_M", "C_T")}),
        "prefilter": st.fixed_dictionaries({"omega": st.floats(0.01, 2.0), "zeta": st.floats(0.3, 1.5),
                                            "order": st.sampled_from([2, 4])}),
        "vehicle": st.sampled_from(["parker2007", "fahv-derived"]),
        "initial_state": physical_state(),
    },
)


@SLOW
@given(fields=sensible_fields)
def test_sensible_scenarios_run_and_stop_cleanly_when_they_diverge(fields):
    """Valid settings always give a result; a run that diverges says where and when."""
    if "initial_state" in fields:
        fields = {**fields, "initial_inputs": TRIM.inputs}
    sc = fahv.scenarios.case1().copy(**fields)
    r = fahv.simulate(sc)
    event(f"success={r.success}" + ("" if r.success else " " + r.message.split(" at t")[0]))
    assert r.states.shape == (13, r.time.size) and np.all(np.isfinite(r.states))
    if r.success:
        assert r.t_end == pytest.approx(sc.duration, abs=sc.dt) and r.message == "completed"
    else:
        assert "t = " in r.message
        assert any(w in r.message for w in ("V = ", "h = ", "alpha = ", "not finite", "controller failed")), r.message
        assert r.time.size >= 1 or r.t_end == 0.0

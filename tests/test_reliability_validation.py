"""Bad input at the Python boundary: every class of bad input raises a documented subclass of
`fahv.FahvError` whose message names the field (docs/reliability.md is the table of these
cases), and runs that leave the model's domain stop with success=False."""

from __future__ import annotations

import math

import fahv
import numpy as np
import pytest
from fahv import _core
from fahv.errors import InvalidInputError, TrimError, UnknownNameError, VehicleFileError

NAN, INF = float("nan"), float("inf")
TRIM = fahv.trim("parker2007")
X, U = TRIM.state, TRIM.inputs
PLANT = fahv.Plant("parker2007")
NATIVE_VEHICLE = fahv.vehicle("parker2007")._native
SHORT = fahv.scenarios.case1().copy(duration=0.05)


def with_(arr, i, v):
    a = np.array(arr, dtype=float)
    a[i] = v
    return a


# (label, call, exception class, text the message must contain)
PUBLIC_CASES = [
    ("state NaN", lambda: PLANT.derivatives(with_(X, 3, NAN), U), InvalidInputError, "state: element 3"),
    ("state inf", lambda: PLANT.forces(with_(X, 0, -INF), U), InvalidInputError, "state: element 0"),
    ("state short", lambda: PLANT.derivatives(X[:12], U), InvalidInputError, "state: expected shape (13,)"),
    ("state 2-D", lambda: PLANT.derivatives(X[None, :], U), InvalidInputError, "state: expected shape (13,)"),
    ("state scalar", lambda: PLANT.derivatives(1.0, U), InvalidInputError, "state"),
    ("state None", lambda: PLANT.derivatives(None, U), InvalidInputError, "state"),
    ("state text", lambda: PLANT.derivatives("abc", U), InvalidInputError, "state: not convertible"),
    ("state ragged", lambda: PLANT.derivatives([[1.0, 2.0], [3.0]], U), InvalidInputError, "state"),
    ("state complex", lambda: PLANT.derivatives(X + 1j, U), InvalidInputError, "state: complex"),
    ("inputs long", lambda: PLANT.derivatives(X, [0.1, 0.0, 0.0]), InvalidInputError, "inputs: expected shape (2,)"),
    ("inputs NaN", lambda: PLANT.forces(X, [NAN, 0.0]), InvalidInputError, "inputs: element 0"),
    ("uncertainty <= 0", lambda: fahv.Plant("parker2007", uncertainty={"C_L": 0.0}), InvalidInputError, "uncertainty"),
    ("uncertainty key", lambda: fahv.Plant("parker2007", uncertainty={"CL": 1.0}), InvalidInputError,
     "uncertainty: unknown keys"),
    ("uncertainty length", lambda: fahv.Plant("parker2007", uncertainty=[1.0] * 3), InvalidInputError, "uncertainty"),
    ("uncertainty NaN", lambda: fahv.linearize("parker2007", X, U, uncertainty=[1, 1, NAN, 1]), InvalidInputError, "uncertainty"),
    ("vehicle unknown", lambda: fahv.Plant("nope"), UnknownNameError, "vehicle: unknown vehicle 'nope'"),
    ("vehicle int", lambda: fahv.Plant(3), InvalidInputError, "vehicle"),
    ("vehicle None", lambda: fahv.trim(None), InvalidInputError, "vehicle"),
    ("vehicle missing file", lambda: fahv.vehicle("/nonexistent/v.toml"), VehicleFileError, "/nonexistent/v.toml"),
    ("vehicle is a folder", lambda: fahv.vehicle(fahv.vehicle.__globals__["VEHICLE_DIR"]), VehicleFileError, "cannot read"),
    ("vehicle toml bytes", lambda: fahv.Vehicle.from_toml(b"schema = 1"), InvalidInputError, "text"),
    ("trim V = 0", lambda: fahv.trim("parker2007", V=0.0), InvalidInputError, "V: must be > 0"),
    ("trim V < 0", lambda: fahv.trim("parker2007", V=-7710.0), InvalidInputError, "V: must be > 0"),
    ("trim V NaN", lambda: fahv.trim("parker2007", V=NAN), InvalidInputError, "V: must be finite"),
    ("trim h inf", lambda: fahv.trim("parker2007", h=INF), InvalidInputError, "h: must be finite"),
    ("trim V list", lambda: fahv.trim("parker2007", V=[7710.0]), InvalidInputError, "V: expected a number"),
    ("trim V text", lambda: fahv.trim("parker2007", V="fast"), InvalidInputError, "V: expected a number"),
    ("trim V huge", lambda: fahv.trim("parker2007", V=1e300), TrimError, "V = "),
    ("trim V tiny", lambda: fahv.trim("parker2007", V=1e-300), TrimError, "V = "),
    ("trim h far below", lambda: fahv.trim("parker2007", h=-1e6), TrimError, "h = "),
    ("linearize NaN", lambda: fahv.linearize("parker2007", X, [0.1, NAN]), InvalidInputError, "inputs: element 1"),
    ("iolin short", lambda: fahv.io_linearization("parker2007", X[:4]), InvalidInputError, "state"),
    ("iolin NaN", lambda: fahv.io_linearization("parker2007", with_(X, 4, NAN)), InvalidInputError, "state: element 4"),
    ("iolin delta_e NaN", lambda: fahv.io_linearization("parker2007", X, frozen_delta_e=NAN), InvalidInputError,
     "frozen_delta_e"),
    ("iolin delta_e text", lambda: fahv.io_linearization("parker2007", X, frozen_delta_e="up"), InvalidInputError,
     "frozen_delta_e"),
    ("output_derivatives u", lambda: fahv.io_linearization("parker2007", X).output_derivatives([1.0]), InvalidInputError,
     "u: expected shape (2,)"),
    ("scenario not a Scenario", lambda: fahv.simulate("case1"), InvalidInputError, "scenario"),
    ("scenario name", lambda: fahv.scenarios.get("case9"), UnknownNameError, "scenario: unknown scenario 'case9'"),
]


def sim(**changes):
    run = lambda: fahv.simulate(SHORT.copy(**changes))  # noqa: E731
    run.validate = lambda: SHORT.copy(**changes).validate()
    return run


def opts(**changes):
    return fahv.ControllerOptions(**changes)


SCENARIO_CASES = [
    ("dt 0", sim(dt=0.0), "dt: must be finite and > 0"),
    ("dt < 0", sim(dt=-1e-3), "dt: must be finite and > 0"),
    ("dt NaN", sim(dt=NAN), "dt: must be finite"),
    ("dt text", sim(dt="small"), "dt: wrong type"),
    ("dt None", sim(dt=None), "dt: wrong type"),
    ("dt unstable", sim(dt=0.05), "dt: 0.05 s is too large"),
    ("dt tiny (too many steps)", sim(dt=1e-12), "duration"),
    ("duration 0", sim(duration=0.0), "duration: must be finite and > 0"),
    ("duration inf", sim(duration=INF), "duration: must be finite"),
    ("duration 1e300", sim(duration=1e300), "duration"),
    ("record_every 0", sim(record_every=0), "record_every"),
    ("record_every float", sim(record_every=2.5), "record_every"),
    ("record_every text", sim(record_every="10"), "record_every"),
    ("record_every 2**70", sim(record_every=2**70), "record_every"),
    ("uncertainty < 0", sim(uncertainty={"C_M": -0.1}), "uncertainty"),
    ("uncertainty key", sim(uncertainty={"C_X": 1.0}), "uncertainty.C_X: wrong type or key (unknown field `C_X`"),
    ("uncertainty length", sim(uncertainty=[1.0] * 5), "uncertainty"),
    ("controller unknown", sim(controller="pid"), "controller: unknown name \"pid\""),
    ("controller None", sim(controller=None), "controller: wrong type"),
    ("vehicle unknown", sim(vehicle="x43"), "vehicle: unknown vehicle"),
    ("vehicle int", sim(vehicle=43), "vehicle"),
    ("design vehicle unknown", sim(design_vehicle="x43"), "design_vehicle: unknown vehicle"),
    ("prefilter order 3", sim(prefilter={"order": 3}), "prefilter.order"),
    ("prefilter omega < 0", sim(prefilter={"omega": -0.06}), "prefilter.omega"),
    ("prefilter zeta NaN", sim(prefilter={"zeta": NAN}), "prefilter.zeta"),
    ("gains_V length", sim(controller_options=opts(gains_V=(0.5, 0.5))), "gains_V"),
    ("gains_V <= 0", sim(controller_options=opts(gains_V=(0.5, -0.5, 5.0))), "gains_V"),
    ("gains_h NaN", sim(controller_options=opts(gains_h=(0.2, NAN, 0.5, 7.0))), "gains_h"),
    ("p >= 0", sim(controller_options=opts(p=0.1)), "p must lie in"),
    ("p <= -1/r", sim(controller_options=opts(p=-0.3)), "p must lie in"),
    ("lambda_h 0", sim(controller_options=opts(lambda_h=0.0)), "lambda_h"),
    ("smdo_L NaN", sim(controller_options=opts(smdo_L=NAN)), "smdo_L"),
    ("smdo_lambda < 0", sim(controller_options=opts(smdo_lambda=(1.5, -1.3, 1.1))), "smdo"),
    ("elevator_lift", sim(controller_options=opts(elevator_lift="frozen")), "elevator_lift"),
    ("observer_step", sim(controller_options=opts(observer_step="rk4")), "observer_step"),
    ("law_step", sim(controller_options=opts(law_step=None)), "law_step"),
    ("lift_tau 0", sim(controller_options=opts(lift_tau=0.0)), "lift_tau"),
    ("smc_k inf", sim(controller="smc_sat", controller_options=opts(smc_k=(INF, 0.5))), "smc_k"),
    ("limits NaN", sim(controller_options=opts(limits={"phi_c": (0.0, NAN), "delta_e": (-0.3, 0.3)})), "limits.phi_c"),
    ("limits lo > hi", sim(controller_options=opts(limits={"phi_c": (1.0, 0.0), "delta_e": (-0.3, 0.3)})), "limits.phi_c"),
    ("initial_state short", sim(initial_state=X[:5], initial_inputs=U), "initial_state: expected 13 elements"),
    ("initial_state NaN", sim(initial_state=with_(X, 0, NAN), initial_inputs=U), "initial_state: element 0"),
    ("initial_inputs missing", sim(initial_state=X), "initial_inputs: initial_state and initial_inputs go together"),
    ("initial_inputs inf", sim(initial_state=X, initial_inputs=[INF, 0.0]), "initial_inputs: element 0"),
    ("V0 NaN", sim(V0=NAN), "V0: must be finite"),
    ("h0 text", sim(h0="high"), "h0: wrong type"),
    ("dV inf", sim(dV=INF), "dV: must be finite"),
    ("dh NaN", sim(dh=NAN), "dh: must be finite"),
    ("tracking_from NaN", sim(tracking_from=NAN), "tracking_from"),
    ("final_window < 0", sim(final_window=-1.0), "final_window"),
    ("settle_eps 0", sim(settle_eps=0.0), "settle_eps"),
    ("highpass_hz inf", sim(highpass_hz=INF), "highpass_hz"),
]

# Malformed containers in a scenario (None, wrong types, incomplete dicts).
SCENARIO_GAPS = [
    ("uncertainty None", sim(uncertainty=None), "uncertainty"),
    ("prefilter None", sim(prefilter=None), "prefilter"),
    ("prefilter list", sim(prefilter=[0.06, 0.95, 2]), "prefilter"),
    ("controller_options None", sim(controller_options=None), "controller_options"),
    ("limits missing key", sim(controller_options=opts(limits={"phi_c": (0.0, 1.0)})), "limits"),
    ("limits text", sim(controller_options=opts(limits="none")), "limits"),
]


def _check(call, cls, text):
    with pytest.raises(fahv.FahvError) as info:
        call()
    assert isinstance(info.value, cls), f"{type(info.value).__name__}: {info.value}"
    assert text in str(info.value), str(info.value)


@pytest.mark.parametrize("label,call,cls,text", PUBLIC_CASES, ids=[c[0] for c in PUBLIC_CASES])
def test_public_api_rejects_bad_input(label, call, cls, text):
    _check(call, cls, text)


@pytest.mark.parametrize("label,call,text", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_simulate_rejects_bad_scenario_fields(label, call, text):
    _check(call, InvalidInputError, text)


@pytest.mark.parametrize(
    "label,call,text",
    SCENARIO_GAPS,
    ids=[c[0] for c in SCENARIO_GAPS],
)
def test_simulate_rejects_malformed_scenario_containers(label, call, text):
    _check(call, InvalidInputError, text)


@pytest.mark.parametrize("label,call,text", SCENARIO_GAPS, ids=[c[0] for c in SCENARIO_GAPS])
def test_unchecked_scenario_fields_still_fail_cleanly(label, call, text):
    """Until scenario.py checks them, they must at least fail before the core runs."""
    with pytest.raises((fahv.FahvError, TypeError, AttributeError, KeyError)):
        call()


# ---- fahv._core called directly ------------------------------------------------------------

NV = NATIVE_VEHICLE
CORE_CASES = [
    ("list instead of array", lambda: _core.derivatives(NV, list(X), U), "state: expected a 1-D float64 numpy array"),
    ("int64 array", lambda: _core.forces(NV, X.astype(np.int64), U), "dtype int64"),
    ("float32 array", lambda: _core.linearize(NV, X.astype(np.float32), U), "dtype float32"),
    ("2-D array", lambda: _core.derivatives(NV, X[None, :], U), "shape (1, 13)"),
    ("non-contiguous", lambda: _core.derivatives(NV, np.repeat(X, 2)[::2], U), "state: must be a contiguous"),
    ("wrong length", lambda: _core.derivatives(NV, X, np.zeros(3)), "inputs: expected 2 elements"),
    ("NaN element", lambda: _core.io_linearize(NV, with_(X, 2, NAN)), "state: element 2"),
    ("int instead of array", lambda: _core.decoupling(NV, 7), "state: expected a 1-D float64 numpy array"),
    ("vehicle is a str", lambda: _core.derivatives("parker2007", X, U), "vehicle: expected a fahv._core.Vehicle"),
    ("uncertainty list", lambda: _core.derivatives(NV, X, U, [1.0] * 4), "uncertainty"),
    ("uncertainty <= 0", lambda: _core.trim(NV, 7710.0, 85000.0, np.array([1.0, 1.0, 0.0, 1.0])), "uncertainty"),
    ("trim V text", lambda: _core.trim(NV, "7710", 85000.0), "V: expected a number"),
    ("trim V NaN", lambda: _core.trim(NV, NAN, 85000.0), "V: element 0 is not finite"),
    ("trim h inf", lambda: _core.trim(NV, 7710.0, INF), "h: element 0 is not finite"),
    ("frozen_delta_e text", lambda: _core.io_linearize(NV, X, "up"), "frozen_delta_e"),
    ("Vehicle text int", lambda: _core.Vehicle(1, "x.toml"), "text"),
    ("simulate list", lambda: _core.simulate([], NV), "scenario: must be a dict"),
    ("simulate unknown key", lambda: _core.simulate({"dtt": 1.0}, NV), "dtt: wrong type or key"),
    ("simulate truth not a vehicle", lambda: _core.simulate({}, "parker2007"), "vehicle: expected a fahv._core.Vehicle"),
    ("simulate_many element", lambda: _core.simulate_many([1], 1), "scenarios[0]"),
    ("simulate_many str", lambda: _core.simulate_many("abc", 1), "scenarios"),
    ("simulate_many workers < 0", lambda: _core.simulate_many([], -1), "workers"),
    ("simulate_many workers text", lambda: _core.simulate_many([], "2"), "workers"),
    ("hong p", lambda: _core.hong_virtual_controls([0.0] * 3, [0.5, 0.5, 5.0], 0.1), "p: p must lie"),
    ("hong length", lambda: _core.hong_virtual_controls([0.0] * 2, [0.5, 0.5, 5.0], -0.1), "z: expected 3 elements"),
    ("hong NaN", lambda: _core.hong_virtual_controls([NAN, 0.0, 0.0], [0.5, 0.5, 5.0], -0.1), "z: element 0"),
    ("smdo NaN", lambda: _core.smdo_rate([NAN, 0.0, 0.0], 0.0, 0.0, 0.0), "zeta: element 0"),
    ("smdo L < 0", lambda: _core.smdo_rate([0.0, 0.0, 0.0], 0.0, 0.0, 0.0, lipschitz=-3.0), "lipschitz"),
]


@pytest.mark.parametrize("label,call,text", CORE_CASES, ids=[c[0] for c in CORE_CASES])
def test_core_rejects_bad_arguments(label, call, text):
    _check(call, InvalidInputError, text)


def _spec(**changes):
    n = SHORT.to_spec()
    for path, v in changes.items():
        d = n
        keys = path.split("__")
        for k in keys[:-1]:
            d[k] = dict(d[k])
            d = d[k]
        d[keys[-1]] = v
    return n


# The core's own checks of a spec given as a dict: (label, changes, field).
SPEC_CASES = [
    ("dt NaN", dict(dt=NAN), "dt"),
    ("dt text", dict(dt="1e-3"), "dt"),
    ("record_every -1", dict(record_every=-1), "record_every"),
    ("highpass_hz < 0", dict(highpass_hz=-1.0), "highpass_hz"),
    ("settle_eps NaN", dict(settle_eps=NAN), "settle_eps"),
    ("initial_state length", dict(initial_state=[1.0, 2.0], initial_inputs=[0.1, 0.0]), "initial_state"),
    ("controller kind", dict(controller="lqr"), "controller"),
    ("elevator lift", dict(controller_options__elevator_lift="frozen"), "controller_options.elevator_lift"),
    ("observer_step", dict(controller_options__observer_step="rk4"), "controller_options.observer_step"),
    ("law_step", dict(controller_options__law_step=1), "controller_options.law_step"),
    ("gains_h element", dict(controller_options__gains_h=[0.2, "a", 0.5, 7.0]), "controller_options.gains_h"),
    ("limits lo > hi", dict(controller_options__limits={"phi_c": [1.0, 0.0], "delta_e": [-0.3, 0.3]}),
     "controller_options.limits.phi_c"),
    ("limits not a dict", dict(controller_options__limits=[0.0, 1.0]), "controller_options.limits"),
    ("prefilter order", dict(prefilter__order=3), "prefilter.order"),
    ("uncertainty 0", dict(uncertainty__C_T=0.0), "uncertainty.C_T"),
    ("unknown key", dict(prefilter__omgea=1.0), "prefilter.omgea"),
]


@pytest.mark.parametrize("label,changes,field", SPEC_CASES, ids=[c[0] for c in SPEC_CASES])
def test_core_simulate_rejects_bad_specs_naming_the_field(label, changes, field):
    with pytest.raises(InvalidInputError) as info:
        _core.simulate(_spec(**changes), NV)
    assert info.value.field == field and field in str(info.value), (info.value.field, str(info.value))
    # simulate_many returns the exception instance in place of the result of a rejected run.
    out = _core.simulate_many([(_spec(**changes), NV, None), (SHORT.to_spec(), NV, None)], 2)
    assert isinstance(out[0], InvalidInputError) and out[0].field == field, out[0]
    assert out[1]["success"]


@pytest.mark.parametrize("label,call,text", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_every_scenario_error_names_its_field(label, call, text):
    with pytest.raises(fahv.FahvError) as info:
        call()
    e = info.value
    assert e.field is not None and str(e).startswith(e.field.split(".")[0]), (e.field, str(e))


@pytest.mark.parametrize("label,call,text", SCENARIO_CASES + SCENARIO_GAPS,
                         ids=[c[0] for c in SCENARIO_CASES + SCENARIO_GAPS])
def test_validate_raises_what_simulate_raises(label, call, text):
    with pytest.raises(fahv.FahvError) as ran:
        call()
    with pytest.raises(fahv.FahvError) as checked:
        call.validate()
    a, b = ran.value, checked.value
    assert (type(a), str(a), a.field) == (type(b), str(b), b.field)


def test_a_bad_dt_names_the_field():
    with pytest.raises(fahv.FahvError) as info:
        fahv.simulate(fahv.scenarios.case1().copy(dt=-1.0))
    assert info.value.field == "dt"


def test_huge_worker_count_does_not_try_to_start_that_many_threads():
    out = _core.simulate_many([(SHORT.to_spec(), NV, None)], 10**6)
    assert len(out) == 1 and out[0]["success"]


# ---- vehicle files -------------------------------------------------------------------------

PARKER_TEXT = fahv.vehicle("parker2007").text


@pytest.mark.parametrize(
    "label,mutate,key",
    [
        ("not TOML", lambda t: "this is [not toml", ":1:"),
        ("empty", lambda t: "", "schema"),
        ("missing key", lambda t: t.replace("Iyy = {", "Izz = {"), "Izz"),
        ("NaN coefficient",
         lambda t: (t.replace("CM_0      = { value = 0.18979", "CM_0      = { value = nan", 1)
                    if "CM_0      = { value = 0.18979" in t else t.replace("value = 0.18979", "value = nan", 1)),
         "CM_0"),
        ("negative mass", lambda t: t.replace("m   = { value = 300.0", "m   = { value = -300.0"), "mass.m"),
        ("text for a number", lambda t: t.replace("value = 17.0,", 'value = "17",', 1), "S"),
        ("unknown tag", lambda t: t.replace('tag = "V3"', 'tag = "ZZ"', 1), ".tag"),
        ("thrust law", lambda t: t.replace('thrust_law = "parker"', 'thrust_law = "rocket"'), "thrust_law"),
        ("schema", lambda t: t.replace("schema = 1", "schema = 7"), "schema"),
        ("unknown key", lambda t: t.replace("[mass]\n", "[mass]\nmystery = 1\n"), "mystery"),
        ("envelope inverted",
         lambda t: t.replace("V_min", "V_tmp").replace("V_max", "V_min").replace("V_tmp", "V_max"), "envelope.V"),
    ],
)
def test_malformed_vehicle_files_name_file_and_key(tmp_path, label, mutate, key):
    text = mutate(PARKER_TEXT)
    assert text != PARKER_TEXT or label in ("not TOML", "empty")
    path = tmp_path / "bad-vehicle.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(VehicleFileError) as info:
        fahv.vehicle(path)
    msg = str(info.value)
    assert str(path) in msg and key in msg, msg
    with pytest.raises(VehicleFileError):
        fahv.Vehicle.from_toml(text, "inline.toml")


def test_vehicle_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(PARKER_TEXT.encode("utf-8").replace(b"# Rigid", b"# Rigid \xff\xfe"))
    with pytest.raises(VehicleFileError, match=r"latin1\.toml:\d+:\d+: not UTF-8") as info:
        fahv.vehicle(path)
    assert info.value.line == PARKER_TEXT[:PARKER_TEXT.index("# Rigid")].count("\n") + 1


# ---- envelope guard ------------------------------------------------------------------------

def _leaves(result, variable):
    assert not result.success
    assert variable in result.message and "t = " in result.message, result.message
    t_msg = float(result.message.split("t = ")[1].split(" s")[0])
    assert math.isclose(t_msg, result.t_end + result.scenario.dt, abs_tol=1.5e-3)
    # The data up to the stop are kept: the last sample is the last good time point.
    assert result.time.size >= 1 and result.states.shape == (13, result.time.size)
    assert result.time[-1] == pytest.approx(result.t_end)
    assert np.all(np.isfinite(result.states))
    assert np.all(np.diff(result.time) > 0)


def test_guard_stops_a_run_that_leaves_alpha_range_and_keeps_the_data():
    fast = {"omega": 1.0, "zeta": 0.9, "order": 2}
    r = fahv.simulate(SHORT.copy(dV=3000.0, duration=5.0, prefilter=fast, record_every=1))
    _leaves(r, "alpha")
    assert 0.05 < r.t_end < 5.0 and r.time.size > 10
    env = fahv.vehicle("parker2007").parameters()
    alpha = r.states[2]
    assert np.all((alpha > env["alpha_min"]) & (alpha < env["alpha_max"]))


@pytest.mark.parametrize(
    "index,value,variable",
    [(0, 5990.0, "V"), (0, 10050.0, "V"), (0, -100.0, "V"), (4, 59000.0, "h"), (4, 120000.0, "h"),
     (4, -10.0, "h"), (2, np.radians(11.0), "alpha"), (2, -np.radians(11.0), "alpha")],
)
def test_guard_stops_runs_started_outside_the_envelope(index, value, variable):
    r = fahv.simulate(SHORT.copy(initial_state=with_(X, index, value), initial_inputs=U))
    _leaves(r, variable)
    assert r.t_end <= r.scenario.dt


def test_guard_reports_a_non_finite_state():
    r = fahv.simulate(SHORT.copy(dh=1e300))
    _leaves(r, "not finite")


def test_guard_names_V_when_started_at_zero_speed():
    r = fahv.simulate(SHORT.copy(initial_state=with_(X, 0, 0.0), initial_inputs=U))
    assert not r.success and "V = " in r.message

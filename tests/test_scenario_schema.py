"""The scenario is defined once, in the core's schema (crates/fahv-core/src/schema): the Python
classes list exactly its fields with its defaults, and files, dicts and objects agree."""

import dataclasses

import fahv
import pytest
from fahv import _core


def _plain(v):
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def test_python_scenario_fields_and_defaults_are_the_schemas():
    core = _core.scenario_defaults()
    py = {f.name: getattr(fahv.Scenario(), f.name) for f in dataclasses.fields(fahv.Scenario)}
    assert list(py) == list(core)
    for k, v in py.items():
        if k != "controller_options":
            assert _plain(v) == _plain(core[k]), k
    opts = dataclasses.asdict(fahv.ControllerOptions())
    assert list(opts) == list(core["controller_options"])
    assert _plain(opts) == _plain(core["controller_options"])


def test_to_spec_is_complete_and_round_trips():
    sc = fahv.Scenario(uncertainty={"C_L": 0.9}, dispersions={"mass": 0.02})
    spec = sc.to_spec()
    assert spec["uncertainty"] == {"C_L": 0.9, "C_D": 1.0, "C_M": 1.0, "C_T": 1.0}
    assert spec["dispersions"] == {"V0": 0.0, "h0": 0.0, "mass": 0.02, "inertia": 0.0}
    assert _plain(_core.normalize_scenario(spec)) == _plain(spec)


@pytest.mark.parametrize("field,value", [("dt", -1.0), ("record_every", 0), ("duration", float("nan")),
                                         ("mass_scale", 0.0), ("settle_eps", 0.0)])
def test_errors_carry_the_field_as_an_attribute(field, value):
    with pytest.raises(fahv.InvalidInputError) as info:
        fahv.simulate(fahv.Scenario(**{field: value}))
    assert info.value.field == field
    assert info.value.file is None and info.value.line is None


def test_nested_fields_carry_their_dotted_path():
    sc = fahv.Scenario()
    sc.controller_options.gains_h = (0.2, 0.3, float("nan"), 7.0)
    with pytest.raises(fahv.InvalidInputError) as info:
        fahv.simulate(sc)
    assert info.value.field == "controller_options.gains_h"


def test_error_attributes_survive_pickling():
    import pickle

    e = fahv.ScenarioValueError("f.toml:3:1: dt: bad", field="dt", file="f.toml", line=3, column=1)
    back = pickle.loads(pickle.dumps(e))
    assert (type(back), str(back), back.field, back.file, back.line, back.column) == (
        type(e), str(e), "dt", "f.toml", 3, 1)


def test_mass_and_inertia_scaling_happens_in_the_core():
    a = fahv.simulate(fahv.scenarios.case1().copy(duration=2.0, mass_scale=1.1))
    b = fahv.simulate(fahv.scenarios.case1().copy(duration=2.0))
    assert a.success and b.success and (a.states != b.states).any()

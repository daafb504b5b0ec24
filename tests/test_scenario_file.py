"""Scenario files: every shipped file loads, round trips, and errors name the file, line and key."""

from pathlib import Path

import fahv
import numpy as np
import pytest
from fahv.scenario_file import ScenarioFileError, ScenarioValueError, dumps, load, loads

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def test_there_are_example_scenario_files():
    assert len(SCENARIOS) >= 3


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_shipped_scenario_file_loads_and_round_trips(path):
    sf = load(path)
    assert sf.scenario.name == path.stem
    again = loads(dumps(sf.scenario))
    assert again.scenario == sf.scenario


def test_case1_file_is_the_papers_case1():
    assert fahv.load_scenario(ROOT / "scenarios" / "case1.toml") == fahv.scenarios.case1()


def test_file_and_python_scenario_simulate_bitwise_equal(tmp_path):
    text = """name = "short"
dV = 50.0
dh = 1000.0
controller = "hosm"
duration = 15.0
[controller_options]
lambda_h = 0.6
[uncertainty]
C_D = 1.05
"""
    p = tmp_path / "short.toml"
    p.write_text(text)
    a = fahv.simulate(fahv.load_scenario(p))
    sc = fahv.Scenario(name="short", dV=50.0, dh=1000.0, controller="hosm", duration=15.0,
                       uncertainty={"C_L": 1.0, "C_D": 1.05, "C_M": 1.0, "C_T": 1.0})
    sc.controller_options.lambda_h = 0.6
    b = fahv.simulate(sc)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_equal(a.metrics, b.metrics)  # NaN-aware, still exact


def test_round_trip_keeps_every_field():
    sc = fahv.scenarios.case1().copy(name="rt", V0=7750.0, dh=-500.0, dt=5e-4, record_every=3, tracking_from=12.5,
                                     uncertainty={"C_L": 0.93, "C_D": 1.07, "C_M": 1.0, "C_T": 0.95},
                                     prefilter={"omega": 0.08, "zeta": 0.9, "order": 4})
    sc.controller_options.gains_h = (0.1, 0.2, 0.3, 4.0)
    sc.controller_options.limits = {"phi_c": (0.05, 1.2), "delta_e": (-0.3, 0.3)}
    sc.controller_options.elevator_lift = "removed"
    sc.controller_options.observer_step = "explicit"
    back = loads(dumps(sc)).scenario
    assert back == sc


def test_vehicle_path_is_relative_to_the_scenario_file(tmp_path):
    (tmp_path / "veh").mkdir()
    text = (ROOT / "python" / "fahv" / "vehicles" / "parker2007.toml").read_text().replace(
        'name = "parker2007"', 'name = "my-copy"')
    (tmp_path / "veh" / "mine.toml").write_text(text)
    (tmp_path / "s.toml").write_text('vehicle = "veh/mine.toml"\nduration = 5.0\n')
    sc = fahv.load_scenario(tmp_path / "s.toml")
    assert Path(sc.vehicle) == tmp_path / "veh" / "mine.toml"
    assert fahv.simulate(sc).success


BAD = [
    # (text, error class, line, field, text the message must contain)
    ('name = "x"\ndt = "fast"\n', ScenarioFileError, 2, "dt", "invalid type"),
    ('name = "x"\n\nduraton = 10.0\n', ScenarioFileError, 3, "duraton", "unknown field"),
    ('dt = 0.001\n[controller_options]\nlambda_V = 0.5\ngain_V = [1.0, 2.0, 3.0]\n', ScenarioFileError, 4,
     "controller_options.gain_V", "unknown field"),
    ('[controller_options]\ngains_h = [0.2, 0.3, 0.5]\n', ScenarioFileError, 2, "controller_options.gains_h", "length 3"),
    ('[controller_options]\nlimits = { phi_c = [0.0, 1.0], delta_e = ["a", 0.3] }\n', ScenarioFileError, 2,
     "controller_options.limits.delta_e", "invalid type"),
    ('[controller_options.limits]\nphi_c = [0.0, 1.0]\ndelta_e = 0.3\n', ScenarioFileError, 3,
     "controller_options.limits.delta_e", "invalid type"),
    ('[uncertainty]\nC_L = 1.0\nC_Q = 1.0\n', ScenarioFileError, 3, "uncertainty.C_Q", "unknown field"),
    ('record_every = 2.5\n', ScenarioFileError, 1, "record_every", "invalid type"),
    ('uncertainty = 3\n', ScenarioFileError, 1, "uncertainty", "invalid type"),
    ('name = "x"\ndt = = 1\n', ScenarioFileError, 2, None, "TOML syntax error"),
    ('name = "x"\n\n\ndt = -0.001\n', ScenarioValueError, 4, "dt", "must be finite and > 0"),
    ('controller = "pid"\n', ScenarioValueError, 1, "controller", "unknown name \"pid\""),
    ('# a comment\nvehicle = "x-15"\n', ScenarioValueError, 2, "vehicle", "unknown vehicle"),
    ('[prefilter]\nomega = 0.06\norder = 3\n', ScenarioValueError, 3, "prefilter.order", "must be 2 or 4"),
    ('[metrics]\nfinal_window = -1.0\n', ScenarioValueError, 2, "final_window", "must be finite and >= 0"),
    ('[compare]\ncontrollers = ["hosm", "lqr"]\n', ScenarioValueError, 2, "compare.controllers", "unknown controller \"lqr\""),
    ('[montecarlo]\nruns = 0\n', ScenarioValueError, 2, "montecarlo.runs", "must be >= 1"),
    ('[dispersions]\nmass = 1.5\n', ScenarioValueError, 2, "dispersions.mass", "[0, 1)"),
]


@pytest.mark.parametrize("text,cls,line,field,needle", BAD, ids=[f"{b[3]}-{b[4]}" for b in BAD])
def test_errors_carry_file_line_column_and_field(text, cls, line, field, needle):
    with pytest.raises(cls) as ei:
        loads(text, "my.toml")
    e, msg = ei.value, str(ei.value)
    assert (e.file, e.line, e.field) == ("my.toml", line, field), msg
    assert isinstance(e.column, int) and e.column >= 1, msg
    assert msg.startswith(f"my.toml:{line}:{e.column}: "), msg
    assert needle in msg, msg


def test_error_classes_are_fahv_errors():
    assert issubclass(ScenarioFileError, fahv.VehicleFileError)
    assert issubclass(ScenarioValueError, fahv.InvalidInputError)
    with pytest.raises(fahv.FahvError):
        load("/nonexistent/scenario.toml")


def test_non_utf8_file_is_a_scenario_file_error(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"dt = 0.001\n\xff\xfe\n")
    with pytest.raises(ScenarioFileError) as ei:
        load(p)
    assert ei.value.file == str(p)


def test_dispersions_and_truth_scales_round_trip_and_are_checked():
    sc = fahv.scenarios.case2()
    sc.mass_scale, sc.inertia_scale = 1.05, 0.97
    sc.dispersions = {"V0": 10.0, "mass": 0.02}
    text = fahv.scenario_file.dumps(sc)
    assert "[dispersions]" in text and "mass_scale = 1.05" in text
    assert fahv.scenario_file.loads(text).scenario.to_spec() == sc.to_spec()
    bad = text.replace("[dispersions]\n", "[dispersions]\nwind = 3.0\n")
    with pytest.raises(fahv.VehicleFileError, match=r"<string>:\d+:\d+: dispersions.wind: unknown field"):
        fahv.scenario_file.loads(bad)

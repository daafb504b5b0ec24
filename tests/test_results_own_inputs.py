"""Results own their inputs (issue 21, class 4): a SimulationResult, a Campaign and a Comparison
keep their own copy of the scenario that ran, so editing the caller's Scenario afterwards (or
what `.scenario` returned) never changes them or what they export."""

from __future__ import annotations

import pickle

import fahv
import pytest
from fahv.export import metadata, read_npz, to_npz


def edit(sc):
    """Change a field of every kind in place: plain, tuple-in-dataclass, dict."""
    sc.name = "edited"
    sc.dt = 0.0005
    sc.controller = "smc_sign"
    sc.controller_options.gains_h = (9.0, 9.0, 9.0, 9.0)
    sc.controller_options.smdo_L = 99.0
    sc.uncertainty["C_L"] = 1.05
    sc.prefilter["omega"] = 1.0
    sc.dispersions["V0"] = 50.0


def test_a_result_keeps_the_scenario_that_ran(tmp_path):
    sc = fahv.scenarios.case1().copy(duration=0.3)
    res = fahv.simulate(sc)
    before = metadata(res)
    edit(sc)
    assert res.scenario.name == "case1" and res.scenario.dt == 0.001 and res.scenario.controller == "hosm_smdo"
    assert res.scenario.controller_options.smdo_L == 3.0 and res.scenario.uncertainty["C_L"] == 1.0
    assert metadata(res) == before
    _, meta = read_npz(to_npz(res, tmp_path / "run.npz"))
    assert meta["scenario"] == before["scenario"]
    # What .scenario returns is a copy: editing it changes nothing either.
    got = res.scenario
    edit(got)
    assert metadata(res) == before and res.scenario.to_spec() == fahv.scenarios.case1().copy(duration=0.3).to_spec()
    # The copy reruns to the same numbers, and survives pickling.
    again = fahv.simulate(res.scenario)
    assert (again.states == res.states).all()
    assert pickle.loads(pickle.dumps(res)).scenario.to_spec() == res.scenario.to_spec()


def test_vehicles_are_shared_not_copied():
    v = fahv.vehicle("parker2007")
    res = fahv.simulate(fahv.scenarios.case1().copy(duration=0.1, vehicle=v))
    assert res.scenario.vehicle is v


def test_a_campaign_keeps_its_scenario():
    sc = fahv.scenarios.case2().copy(duration=2.0)
    camp = fahv.monte_carlo(sc, runs=2, progress=False)
    spec = camp.scenario.to_spec()
    edit(sc)
    sc.tracking_from = 1.0
    assert camp.scenario.to_spec() == spec
    fig = camp.plot_histograms(("max_abs_err_V_after",))
    assert "after 30 s" in fig.axes[0].get_title()
    camp.scenario.name = "also edited"
    assert camp.scenario.name == "case2"


def test_a_comparison_keeps_its_scenario():
    sc = fahv.scenarios.case3().copy(duration=0.3)
    cmp = fahv.compare(sc, controllers=("hosm", "smc_sat"))
    spec = cmp.scenario.to_spec()
    edit(sc)
    assert cmp.scenario.to_spec() == spec
    assert all(r.scenario.dt in (0.001, 0.0005) for r in cmp.results.values())


def test_a_scenario_edited_in_another_thread_during_a_run_does_not_reach_the_result():
    import threading

    sc = fahv.scenarios.case1().copy(duration=20.0)
    spec = sc.to_spec()
    t = threading.Timer(0.01, lambda: edit(sc))
    t.start()
    res = fahv.simulate(sc)
    t.join()
    assert res.scenario.to_spec() == spec


@pytest.mark.parametrize("make", [lambda: fahv.simulate(fahv.scenarios.case1().copy(duration=0.1))])
def test_the_scenario_field_is_still_a_dataclass_field(make):
    import dataclasses

    res = make()
    assert "scenario" in {f.name for f in dataclasses.fields(res)}
    assert dataclasses.replace(res, message="x").scenario.to_spec() == res.scenario.to_spec()

"""hosm_red (docs/paper-deviations.md E1) on the flexible truth, where the paper's law keeps
an altitude error of several feet at the corners of eq (4), and under measurement noise."""

import dataclasses
import itertools

import fahv
import numpy as np
import pytest

#: The flexible truth's worst corner for hosm_smdo (docs/controller-comparison.md).
CORNER = {"C_L": 0.9, "C_D": 0.9, "C_M": 0.9, "C_T": 1.1}


def with_chains(sc: fahv.Scenario, chains: str) -> fahv.Scenario:
    """`sc` flown by hosm_red with its chains from `chains` (E1): "accelerations" (the
    default) or "differentiators"."""
    return sc.copy(controller="hosm_red",
                   controller_options=dataclasses.replace(sc.controller_options, red_chains=chains))


def corner_run(controller: str, duration: float = 100.0, chains: str = "accelerations"):
    sc = fahv.scenarios.case1("parker2007-flex").copy(duration=duration, record_every=10, controller=controller,
                                                       uncertainty=dict(CORNER))
    return fahv.simulate(with_chains(sc, chains) if controller == "hosm_red" else sc)


def late_error(res, t0: float) -> float:
    keep = res.time >= t0
    return float(np.abs(res.errors["e_h"][keep]).max())


@pytest.mark.parametrize("chains", ["accelerations", "differentiators"])
def test_hosm_red_removes_the_flexible_truths_corner_error(chains):
    """From 60 s the paper's law is feet off at this corner; hosm_red, with either source of
    its chains, is within 0.05 ft (the issue's bound) and stays in the envelope."""
    paper, red = corner_run("hosm_smdo"), corner_run("hosm_red", chains=chains)
    assert paper.success and red.success, (paper.message, red.message)
    assert late_error(paper, 60.0) > 1.0
    assert late_error(red, 60.0) < 0.05, late_error(red, 60.0)


def test_measurement_noise_is_seeded_and_reaches_every_controller():
    """The same seed gives the same noisy run; the noise raises every law's control activity."""
    noise = {"noise": {"V": 0.1, "h": 1.0, "alpha": 1e-4, "gamma": 1e-4, "Q": 1e-4}, "seed": 1}
    for controller in ("hosm_smdo", "hosm_red", "smc_sat"):
        sc = fahv.scenarios.case1("parker2007").copy(duration=5.0, record_every=10, controller=controller,
                                                      chatter_from=1.0)
        ideal = fahv.simulate(sc)
        a, b = fahv.simulate(sc.copy(sensor=noise)), fahv.simulate(sc.copy(sensor=noise))
        np.testing.assert_array_equal(a.inputs, b.inputs)
        assert a.metrics["tv_delta_e"] > 10 * ideal.metrics["tv_delta_e"], controller


def period_two_amplitude(res, skip: float = 2.0) -> float:
    """The largest amplitude (rad) of delta_e's period-2 component over 1-s windows from `skip`
    s: the alternating mean of its second difference over the window, / 4 (for a + b t + c
    (-1)^k exactly c). The first samples are skipped: the step command's kink in delta_e at
    t = 0 is not an oscillation."""
    de = res.inputs[1]
    d2 = de[2:] - 2.0 * de[1:-1] + de[:-2]
    window = round(1.0 / res.scenario.dt)
    amp = np.abs(np.convolve(d2 * (-1.0) ** np.arange(d2.size), np.ones(window) / window, mode="valid")) / 4.0
    return float(amp[round(skip / res.scenario.dt):].max())


@pytest.mark.parametrize("truth", ["parker2007", "parker2007-flex"])
def test_no_period_two_oscillation_of_the_elevator(truth):
    """At every step recorded, hosm_red's delta_e has no period-2 component above 1e-7 rad,
    while the explicit evaluation of the paper's law, which alternates at every sample
    (docs/paper-deviations.md D22), has one above 1e-6 rad: the measure sees the oscillation.
    (Counting the increments that change sign does not: once the loop has converged they are
    1e-10 rad and change sign about every other step, for hosm_smdo too.)"""
    base = fahv.scenarios.case1(truth).copy(record_every=1)
    red = fahv.simulate(base.copy(controller="hosm_red"))
    explicit = fahv.simulate(base.copy(controller_options=dataclasses.replace(
        base.controller_options, law_step="explicit", observer_step="explicit")))
    assert red.success and explicit.success
    assert period_two_amplitude(red) < 1e-7, period_two_amplitude(red)
    assert period_two_amplitude(explicit) > 1e-6, period_two_amplitude(explicit)


CORNERS = [dict(zip(("C_L", "C_D", "C_M", "C_T"), c)) for c in itertools.product((0.9, 1.1), repeat=4)]


@pytest.mark.parametrize("truth", ["parker2007", "parker2007-flex"])
def test_hosm_red_meets_the_corner_bounds_of_issue_19(truth):
    """At all 16 corners of eq (4): from 30 s |e_V| <= 0.05 ft/s and |e_h| <= 2 ft, from 60 s
    0.005 ft/s and 0.05 ft (100-s runs; the worst errors occur before 100 s)."""
    sc = fahv.scenarios.case1(truth).copy(controller="hosm_red", duration=100.0, record_every=1000)
    df = fahv.sweep(sc, {"uncertainty": CORNERS, "tracking_from": [30.0, 60.0]}, workers=1, progress=False)
    assert df["success"].all()
    worst = df.groupby("tracking_from")[["max_abs_err_V_after", "max_abs_err_h_after"]].max()
    assert worst.loc[30.0, "max_abs_err_V_after"] <= 0.05, worst
    assert worst.loc[30.0, "max_abs_err_h_after"] <= 2.0, worst
    assert worst.loc[60.0, "max_abs_err_V_after"] <= 0.005, worst
    assert worst.loc[60.0, "max_abs_err_h_after"] <= 0.05, worst


@pytest.mark.parametrize("truth", ["parker2007", "parker2007-flex"])
def test_hosm_red_case1_is_as_smooth_as_the_papers_law(truth):
    """Case 1: within the 30-s and final bounds, the chains settle below 1e-3 and stay, and
    TV(delta_e) is within twice hosm_smdo's and changes by less than 20 % at dt / 2."""
    sc = fahv.scenarios.case1(truth).copy(controller="hosm_red", record_every=1000)
    red, half = fahv.simulate(sc), fahv.simulate(sc.copy(dt=sc.dt / 2, record_every=2000))
    paper = fahv.simulate(sc.copy(controller="hosm_smdo"))
    m = red.metrics
    assert red.success and half.success and paper.success
    assert m["max_abs_err_V_after"] <= 0.05 and m["max_abs_err_h_after"] <= 1.0, m
    assert m["final_abs_err_V"] <= 1e-3 and m["final_abs_err_h"] <= 1e-2, m
    assert np.isfinite(m["settle_time_s1"]) and np.isfinite(m["settle_time_s2"]), m
    assert m["tv_delta_e"] <= 2.0 * paper.metrics["tv_delta_e"], (m["tv_delta_e"], paper.metrics["tv_delta_e"])
    assert abs(half.metrics["tv_delta_e"] / m["tv_delta_e"] - 1.0) < 0.2

"""hosm_red (docs/paper-deviations.md E1) on the flexible truth, where the paper's law keeps
an altitude error of several feet at the corners of eq (4), and under measurement noise."""

import fahv
import numpy as np

#: The flexible truth's worst corner for hosm_smdo (docs/controller-comparison.md).
CORNER = {"C_L": 0.9, "C_D": 0.9, "C_M": 0.9, "C_T": 1.1}


def corner_run(controller: str, duration: float = 100.0):
    sc = fahv.scenarios.case1("parker2007-flex").copy(duration=duration, record_every=10, controller=controller,
                                                       uncertainty=dict(CORNER))
    return fahv.simulate(sc)


def late_error(res, t0: float) -> float:
    keep = res.time >= t0
    return float(np.abs(res.errors["e_h"][keep]).max())


def test_hosm_red_removes_the_flexible_truths_corner_error():
    """From 60 s the paper's law is feet off at this corner; hosm_red is within 0.05 ft (the
    issue's bound) and stays in the envelope."""
    paper, red = corner_run("hosm_smdo"), corner_run("hosm_red")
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


def test_no_period_two_oscillation_of_the_elevator():
    """At every step recorded, no 1-s window of hosm_red's delta_e alternates its increments
    more than a fifth of the time (a period-2 oscillation alternates at every step)."""
    r = fahv.simulate(fahv.scenarios.case1().copy(controller="hosm_red", record_every=1))
    d = np.diff(r.inputs[1])
    alternating = (d[1:] * d[:-1] < 0).astype(float)
    window = round(1.0 / r.scenario.dt)
    worst = np.convolve(alternating, np.ones(window) / window, mode="valid").max()
    assert worst < 0.2, worst

"""Case 3: the sign-function SMC chatters, the continuous HOSM does not (issue 5)."""

import fahv
import matplotlib.figure
import pytest
from fahv.compare import COMPARED

# The documented bounds are the rigid truth's (docs/results.md); the flexible default has its own tests.
RIGID = "parker2007"


@pytest.fixture(scope="module")
def comparison():
    return fahv.compare(fahv.scenarios.case3(RIGID))


def test_every_compared_controller_tracks(comparison):
    assert len(comparison.table) == 2 * len(COMPARED)
    for row in comparison.table:
        assert row["success"], row
        assert row["max_abs_err_V_after"] < 0.05, row
        assert row["max_abs_err_h_after"] < 1.0, row
        assert row["final_abs_err_V"] < 1e-3 and row["final_abs_err_h"] < 1e-2, row


def test_sign_smc_chatters_and_hosm_does_not(comparison):
    # Total variation of delta_e at dt = 1 ms: at least 10x larger for the sign law.
    assert comparison.ratio("tv_delta_e", "smc_sign", "hosm_smdo") >= 10
    assert comparison.ratio("tv_phi_c", "smc_sign", "hosm_smdo") >= 10
    # A sign law switches about every step: its TV grows when dt is halved ...
    assert comparison.dt_growth("tv_delta_e", "smc_sign") >= 1.5
    assert comparison.dt_growth("tv_phi_c", "smc_sign") >= 1.5
    # ... while the continuous law's does not depend on dt (issue 5: within 20 %).
    assert abs(comparison.dt_growth("tv_delta_e", "hosm_smdo") - 1) < 0.2
    assert abs(comparison.dt_growth("tv_phi_c", "hosm_smdo") - 1) < 0.2
    # The boundary layer removes the chattering.
    assert comparison.dt_growth("tv_delta_e", "smc_sat") <= 1.05


def test_hosm_tv_is_step_size_independent_under_uncertainty():
    sc = fahv.scenarios.case1(RIGID)
    sc.uncertainty = {"C_L": 0.9, "C_D": 1.1, "C_M": 0.9, "C_T": 1.1}
    c = fahv.compare(sc, controllers=("hosm_smdo",))
    assert abs(c.dt_growth("tv_delta_e", "hosm_smdo") - 1) < 0.2


def test_explicit_evaluation_shows_the_sampling_artefact():
    # D22: with the textbook explicit observer and law, delta_e alternates every sample in
    # the middle of Case 1, and its TV shrinks when dt is halved; the implicit default does not.
    sc = fahv.scenarios.case1(RIGID)
    sc.controller_options.observer_step = sc.controller_options.law_step = "explicit"
    explicit = fahv.compare(sc, controllers=("hosm_smdo", "hosm"))
    assert explicit.dt_growth("tv_delta_e", "hosm_smdo") < 0.85
    assert explicit.ratio("tv_delta_e", "hosm_smdo", "hosm") > 10
    implicit = fahv.compare(fahv.scenarios.case1(RIGID), controllers=("hosm_smdo", "hosm"))
    assert implicit.ratio("tv_delta_e", "hosm_smdo", "hosm") < 1.1


def test_table_and_figure(comparison):
    md = comparison.markdown_table()
    assert md.count("\n") == 2 * len(COMPARED) + 1 and "hosm_red" in md
    assert isinstance(comparison.plot(), matplotlib.figure.Figure)
    pytest.importorskip("pandas")
    assert len(comparison.to_pandas()) == 2 * len(COMPARED)
    with pytest.raises(fahv.UnknownNameError):
        fahv.compare(fahv.scenarios.case3(RIGID), controllers=("pid",))

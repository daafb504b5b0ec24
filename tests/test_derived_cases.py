"""The paper's Cases on fahv-derived (issue 7 item 4), and the generated tables of
docs/physics-model.md against a fresh run of tools/fit_derived.py's report code.

About 25 s: 23 closed-loop runs of 300 s at dt = 1 ms plus a few trims."""

import math
from pathlib import Path

import fahv
import numpy as np
import pytest
from _support import load_fit_script

ROOT = Path(__file__).resolve().parents[1]




F = load_fit_script()


@pytest.fixture(scope="module")
def runs():
    return F.run_cases()


@pytest.fixture(scope="module")
def case1(runs):
    return runs["Case 1, fahv-derived"]


def test_case1_on_fahv_derived_succeeds_and_meets_the_final_bounds(case1):
    assert case1.success, case1.message
    m = case1.metrics
    # issue 4, last 10 s: |V - V_d| <= 1e-3 ft/s, |h - h_d| <= 1e-2 ft (measured 1.3e-7, 1.1e-5)
    assert m["final_abs_err_V"] <= 1e-3
    assert m["final_abs_err_h"] <= 1e-2
    # it really flew the manoeuvre: the end state is the commanded one
    assert case1.states[0, -1] == pytest.approx(7810.0, abs=1e-3)
    assert case1.states[4, -1] == pytest.approx(87000.0, abs=1e-2)


def test_case1_elastic_states_converge_to_the_static_deflection_of_the_final_trim(case1):
    tf = fahv.trim("fahv-derived", 7810.0, 87000.0)
    eta = case1.states[[7, 9, 11]]
    eta_dot = case1.states[[8, 10, 12]]
    # the modes are excited (peak change of eta_1 during the manoeuvre ~0.04) ...
    assert np.max(np.abs(eta[0] - eta[0, 0])) > 1e-2
    assert np.all(np.abs(tf.eta - case1.states[[7, 9, 11], 0]) > 1e-4)   # start and end trims differ
    # ... and settle on the final trim's static deflection omega^2 eta = N(eta).
    # Tolerance 1e-6 ft slug^0.5 (2e-6 of eta_1): the elastic transient has decayed by
    # exp(-zeta omega_1 * 250 s) ~ 1e-48, so what remains is the static response to the
    # rigid-state residual at the end (|dV| ~ 1e-7 ft/s, |d alpha| ~ 1e-9 rad), of order
    # 1e-9; a static deflection without the N_eta feedback would be off by ~1e-2.
    i = np.searchsorted(case1.time, case1.time[-1] - 10.0)
    dev = np.max(np.abs(eta[:, i:] - tf.eta[:, None]), axis=1)
    assert np.all(dev < 1e-6), dev
    assert np.all(np.abs(eta_dot[:, -1]) < 1e-5)


def test_uncertainty_corners_and_case3_run(runs):
    corners = [r for k, r in runs.items() if k.startswith("corner")]
    assert len(corners) == 16 and all(r.success for r in corners)
    # the corners were really perturbed: their final trims differ from the nominal run
    d = [abs(r.inputs[1, -1] - runs["Case 1, fahv-derived"].inputs[1, -1]) for r in corners]
    assert min(d) > 1e-4
    assert runs["Case 3 (smc_sign), fahv-derived"].success


def test_doc_tables_are_the_generated_ones(runs):
    # docs/physics-model.md carries the trim, linearization and Cases tables as generated
    # blocks; regenerate them from the Rust plant (fahv.trim / linearize / simulate) and
    # compare text for text, so the doc cannot go stale.
    # The cases block ends with the step loop that produced it; on the other loop its
    # noise-floor digits differ (docs/paper-deviations.md D22), and it is not compared.
    blocks = F.tables(runs)
    other_loop = F.doc_block("cases").splitlines()[-1] != blocks["cases"].splitlines()[-1]
    for name, body in blocks.items():
        if name == "cases" and other_loop:
            continue
        assert F.doc_block(name) == body, (
            f"docs/physics-model.md block {name!r} is stale: run python tools/fit_derived.py --no-fit --write-doc"
        )
    if other_loop:
        pytest.skip(f"the cases table was generated on another step loop ({F.doc_block('cases').splitlines()[-1]})")


def test_doc_case1_numbers_match_the_run_within_1_percent(case1):
    # The two numbers quoted in the prose of docs/physics-model.md §5.
    assert case1.metrics["max_abs_err_V_after"] == pytest.approx(0.0677, rel=0.01)
    assert case1.metrics["max_abs_err_h_after"] == pytest.approx(3.02, rel=0.01)
    text = (ROOT / "docs" / "physics-model.md").read_text()
    assert "0.0677 ft/s" in text and "3.02 ft" in text


def test_generated_trim_of_the_doc_is_the_rust_trim():
    # independent of the table code: the headline row is fahv.trim at Mach 8, 85 kft
    t = fahv.trim("fahv-derived", F.v_mach8(), 85000.0)
    row = next(l for l in F.doc_block("trim").splitlines() if l.startswith("| **fahv-derived**"))
    cells = [c.strip() for c in row.split("|")]
    assert float(cells[3]) == pytest.approx(math.degrees(t.alpha), abs=1e-3)
    assert float(cells[4]) == pytest.approx(t.phi, abs=1e-3)
    assert float(cells[5]) == pytest.approx(math.degrees(t.delta_e), abs=1e-2)

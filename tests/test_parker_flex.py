"""The flexible truth plant parker2007-flex: the checked-in file is what
tools/fit_parker_flex.py produces, its rigid part is parker2007 unchanged, it trims with the
elastic equilibrium, flies Case 1, and the doc block quoting it is current."""

import math
from pathlib import Path

import fahv
import numpy as np
import pytest
from _support import load_script
from fahv._toml import tomllib
from fahv.physics import structure as st

ROOT = Path(__file__).resolve().parents[1]
FLEX = ROOT / "python" / "fahv" / "vehicles" / "parker2007-flex.toml"
PARKER = ROOT / "python" / "fahv" / "vehicles" / "parker2007.toml"


FP = load_script("fit_parker_flex.py")
#: coefficients that parker2007-flex adds or replaces; everything else is parker2007's
NEW = {("lift", "CL_eta"), ("drag", "CD_eta"), ("moment", "CM_eta"), ("thrust", "CT_eta"),
       ("modes", "omega"), ("modes", "zeta"), ("modes", "N_alpha2"), ("modes", "N_alpha"),
       ("modes", "N_de"), ("modes", "N_dc"), ("modes", "N_0"), ("modes", "N_eta")}


@pytest.fixture(scope="module")
def refit():
    # full re-run with the script's seed and sample count (about 12 s: 2 x 1200 evaluations)
    r = FP.run_fit(FP.N_SAMPLES, FP.SEED)
    return FP.to_toml(r), r


def _entries(doc):
    return {(sec, k): e for sec, tab in doc.items() if isinstance(tab, dict) and sec != "fit"
            for k, e in tab.items() if isinstance(e, dict) and "value" in e}


def test_checked_in_file_equals_a_fresh_fit(refit):
    text, _ = refit
    new, old = tomllib.loads(text), tomllib.loads(FLEX.read_text())
    a, b = _entries(old), _entries(new)
    assert a.keys() == b.keys()
    for k in a:
        # deterministic (fixed seed and design, lstsq); only BLAS summation order may differ
        va, vb = np.asarray(a[k]["value"], float), np.asarray(b[k]["value"], float)
        scale = max(1.0, float(np.max(np.abs(va))))
        assert np.allclose(va, vb, rtol=1e-6, atol=1e-9 * scale), k
        assert (a[k]["units"], a[k]["tag"], a[k]["source"]) == (b[k]["units"], b[k]["tag"], b[k]["source"]), k
    assert old["fit"]["n_samples"] == new["fit"]["n_samples"] == FP.N_SAMPLES
    assert old["fit"]["seed"] == FP.SEED


def test_rigid_part_is_parker2007_unchanged_and_new_terms_have_provenance():
    flex, par = tomllib.loads(FLEX.read_text()), tomllib.loads(PARKER.read_text())
    assert flex["name"] == "parker2007-flex" and flex["thrust_law"] == par["thrust_law"] == "parker"
    ef, ep = _entries(flex), _entries(par)
    assert ef.keys() == ep.keys()
    for k, e in ep.items():
        if k not in NEW:
            assert ef[k] == e, k                                  # value, units, tag and source
        else:
            assert np.shape(ef[k]["value"]) == np.shape(e["value"]), k
            assert ef[k]["units"] == e["units"] or k == ("modes", "omega"), k
    src = f"tools/fit_parker_flex.py to fahv.physics, canard removed (seed {FP.SEED}, {FP.N_SAMPLES} samples)"
    for k in NEW - {("modes", "omega"), ("modes", "zeta"), ("modes", "N_dc")}:
        assert ef[k]["tag"] == "C" and src in ef[k]["source"], k
    assert ef[("modes", "N_dc")]["value"] == [0.0, 0.0, 0.0] and ef[("modes", "N_dc")]["tag"] == "F"
    assert ef[("canard", "k_ec")]["value"] == 0.0                 # no canard: nothing is ganged
    assert "fahv.physics" in ef[("modes", "omega")]["source"]
    model = FP.physics_model()
    omega = model.v.modes.omega
    assert np.allclose(ef[("modes", "omega")]["value"], omega, rtol=_eigen_rounding(model.v), atol=0)
    for g in ("CL_eta", "CM_eta", "N1", "N2", "N3"):
        assert flex["fit"][g]["r2"] > 0.8, g


def _eigen_rounding(v) -> np.ndarray:
    """What a symmetric eigensolver can promise for the low modes of the free-free beam:
    |d lambda| <= eps ||A|| = eps lambda_max, so d omega / omega <= eps lambda_max /
    (2 lambda). The stiffest mode of the 100-element beam is 1e9 times the first elastic
    one, so the BLAS kernels of another processor (OpenBLAS picks them at run time) move
    omega by about 1e-9 relative (seen: 1.8e-9 on AMD Zen 3 against the file written on
    Intel); 1e-12 held only on the machine that wrote the file."""
    d = v.data["structure"]
    n = int(d["n_elem"]["value"])
    stiffest = st.vehicle_modes(v.mass_model, d["EI"]["value"], n_elem=n, n_modes=2 * (n + 1) - 2).omega[-1]
    return 0.5 * np.finfo(float).eps * stiffest ** 2 / v.modes.omega ** 2


def test_listed_and_in_the_provenance_doc():
    assert "parker2007-flex" in fahv.vehicles()
    assert "### Vehicle `parker2007-flex`" in (ROOT / "docs" / "model-provenance.md").read_text()


def test_couplings_reproduce_the_physics_increment_at_the_published_point():
    # the fitted plant against fahv.physics itself at Parker's published point: the static
    # deflection and the nose-up moment it adds (docs/physics-model.md, parker2007-flex)
    eta_p, inc, _ = FP.physics_static_increment()
    a = math.radians(FP.PUBLISHED["alpha_deg"])
    base = FP._plant_increment("parker2007", a)[1]
    r, f = FP._plant_increment("parker2007-flex", a)
    assert r["eta"] == pytest.approx(eta_p, abs=0.05)
    assert f[2] - base[2] == pytest.approx(inc[2], rel=0.05)        # moment, +1.3e4 lbf ft/ft
    assert f[0] - base[0] == pytest.approx(inc[0], abs=30.0)        # lift, about -100 lbf/ft
    assert f[2] - base[2] > 0 and f[0] - base[0] < 0                # the opposite of what the point needs


def test_trim_solves_the_elastic_equilibrium():
    t = fahv.trim("parker2007-flex", 7710.0, 85000.0)
    assert t.residual < 1e-9
    assert np.all(np.abs(t.eta) > 1e-3)
    f = fahv.Plant("parker2007-flex").forces(t.state, t.inputs)
    om2 = np.asarray(fahv.vehicle("parker2007-flex").parameters()["omega"]) ** 2
    assert np.array([f["N1"], f["N2"], f["N3"]]) == pytest.approx(om2 * t.eta, rel=1e-9)
    # the values quoted in docs/physics-model.md
    assert math.degrees(t.alpha) == pytest.approx(1.5134, abs=2e-3)
    assert math.degrees(t.delta_e) == pytest.approx(13.510, abs=5e-3)
    assert t.eta == pytest.approx([0.7597, 0.1246, -0.0409], abs=2e-3)


def test_case1_truth_flex_design_parker_runs_and_the_modes_move():
    sc = fahv.scenarios.case1().copy(vehicle="parker2007-flex", design_vehicle="parker2007", duration=60)
    r = fahv.simulate(sc)
    assert r.success, r.message
    eta = r.states[[7, 9, 11]]
    assert eta[:, 0] == pytest.approx(fahv.trim("parker2007-flex", 7710.0, 85000.0).eta, abs=1e-9)
    assert np.all(np.std(eta, axis=1) > 1e-4)


def test_doc_block_is_current():
    assert FP.FD.doc_block("flex") == FP.tables(), (
        "docs/physics-model.md block 'flex' is stale; run: "
        "PYTHONPATH=python python tools/fit_parker_flex.py --no-fit --write-doc")


def test_the_papers_setup_is_the_default():
    """Flexible truth, rigid design model (the paper's premise); the rigid truth one argument away."""
    for case in (fahv.scenarios.case1, fahv.scenarios.case2, fahv.scenarios.case3):
        sc = case()
        assert (sc.vehicle, sc.design_vehicle) == ("parker2007-flex", "parker2007")
        rigid = case("parker2007")
        assert (rigid.vehicle, rigid.design_vehicle) == ("parker2007", None)

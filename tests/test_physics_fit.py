"""The checked-in fahv-derived.toml is what tools/fit_derived.py produces, and it is sane."""

import math
from pathlib import Path

import fahv
import numpy as np
import pytest
import tomllib
from _support import load_fit_script

ROOT = Path(__file__).resolve().parents[1]
F = load_fit_script()
DERIVED = ROOT / "python" / "fahv" / "vehicles" / "fahv-derived.toml"
PARKER = ROOT / "python" / "fahv" / "vehicles" / "parker2007.toml"


@pytest.fixture(scope="module")
def refit():
    # Full re-run with the script's own seed and sample count (about 6 s).
    r = F.run_fit(F.N_SAMPLES, F.SEED)
    return tomllib.loads(F.to_toml(r)), r


def _values(doc):
    out = {}
    for sec, tab in doc.items():
        if isinstance(tab, dict):
            for k, e in tab.items():
                if isinstance(e, dict) and "value" in e:
                    out[f"{sec}.{k}"] = np.asarray(e["value"], dtype=float)
    return out


def test_checked_in_file_equals_a_fresh_fit(refit):
    # The fit is deterministic (fixed seed, fixed design, lstsq); the only admissible
    # differences are floating-point summation order in BLAS/LAPACK between machines,
    # far below 1e-6 relative for these well-conditioned (R^2 > 0.8) problems.
    new, _ = refit
    old = tomllib.loads(DERIVED.read_text())
    a, b = _values(old), _values(new)
    assert a.keys() == b.keys()
    for k in a:
        scale = max(1.0, float(np.max(np.abs(a[k]))))
        assert np.allclose(a[k], b[k], rtol=1e-6, atol=1e-9 * scale), k
    assert old["thrust_law"] == new["thrust_law"]
    assert old["fit"]["n_samples"] == new["fit"]["n_samples"] == F.N_SAMPLES


def test_schema_matches_parker2007():
    der = tomllib.loads(DERIVED.read_text())
    par = tomllib.loads(PARKER.read_text())
    for sec, tab in par.items():
        if isinstance(tab, dict):
            assert set(der[sec]) == set(tab), sec
            for k, e in der[sec].items():
                assert set(e) == {"value", "units", "tag", "source"}, (sec, k)
                assert np.shape(e["value"]) == np.shape(tab[k]["value"]), (sec, k)
        else:
            assert sec in der
    assert der["thrust_law"] in ("qbar", "parker")
    for k in ("lift", "drag", "thrust", "moment", "N1", "N2", "N3"):
        assert 0.0 < der["fit"][k]["r2"] <= 1.0


def test_fit_reproduces_the_physics_model_at_fresh_points(refit):
    # fahv's plant on the fitted file, canard locked (dc = 0, as in model.evaluate's default)
    _, r = refit
    locked = F.variant(F.CANARD_LOCKED, "fahv-derived-kec0")
    P = F.load_physics()
    model = P.TruthModel()
    rng = np.random.default_rng(12345)
    errs = []
    for _ in range(25):
        h = rng.uniform(82000, 93000)
        V = rng.uniform(7.3, 8.7) * P.gasdynamics.atmosphere(h).a
        a, de, phi = math.radians(rng.uniform(-1, 5)), math.radians(rng.uniform(-5, 15)), rng.uniform(0.1, 0.4)
        e = model.evaluate(V, h, a, phi=phi, de=de)
        f = F.curve_fit_forces(locked, V, h, a, de, phi)
        errs.append(((f["L"] - e.L) / (e.qbar * 17.0), (f["T"] - e.T)))
    errs = np.array(errs)
    # fresh-point errors are of the size of the reported residuals (not grossly larger)
    assert np.sqrt(np.mean(errs[:, 0] ** 2)) < 2.0 * r["fit"]["lift"][0]
    assert np.sqrt(np.mean(errs[:, 1] ** 2)) < 2.0 * r["fit"]["thrust"][0]


def test_derived_model_physics_signs_and_short_period():
    c = F.coefficients(DERIVED)
    assert c["CL_alpha"] > 0 and c["CL_de"] > 0 and c["CM_de"] < 0
    assert c["CM_alpha"] > 0                       # statically unstable, like Parker 2007
    assert c["CT_phi"][3] > 0                      # thrust rises with fuel
    assert 15.0 < c["omega"][0] < 30.0             # first bending mode in the ~20 rad/s class
    # rigid, elevator only (the canard hides the tail-lift zero: docs/physics-model.md 4.4)
    rigid_locked = F.variant({**F.RIGID_OVERRIDES, **F.CANARD_LOCKED}, "fahv-derived-rigid-kec0")
    t = fahv.trim(rigid_locked, F.v_mach8(), 85000.0)
    assert t.residual < 1e-9
    lin = fahv.linearize(rigid_locked, t.state, t.inputs)
    assert F.short_period(lin)[1] > 0.5            # unstable real short-period pole
    assert np.max(F.real_zeros(lin)) > 0.5         # non-minimum-phase elevator-to-altitude zero


def test_short_period_of_the_rigid_parker_set():
    # Parker et al. (2007)'s rigid set trimmed at Mach 8 of the 85 kft standard atmosphere:
    # one stable and one unstable real short-period pole of about 1.7 1/s (the parker2007 row
    # of docs/physics-model.md 4.4), the elevator-to-altitude zero in the right half plane.
    t = fahv.trim("parker2007", 7702.0808, 85000.0)
    lin = fahv.linearize("parker2007", t.state, t.inputs)
    sp = F.short_period(lin)
    assert sp[0] == pytest.approx(-1.76, abs=0.02) and sp[1] == pytest.approx(1.69, abs=0.02)
    assert np.max(F.real_zeros(lin)) == pytest.approx(3.50, abs=0.02)

"""Plant derivatives, forces, vehicle files and input validation."""

import math
import pickle

import fahv
import numpy as np
import pytest
from fahv._toml import tomllib
from fahv.vehicle import VEHICLE_DIR


def coef(doc, section, key):
    return doc[section][key]["value"]


def test_derivatives_match_hand_derivation():
    doc = tomllib.loads((VEHICLE_DIR / "parker2007.toml").read_text())
    c = lambda s, k: coef(doc, s, k)  # noqa: E731
    V, gam, al, Q, h, phi, phid = 7800.0, -0.01, 0.025, -0.001, 84000.0, 0.28, -0.05
    phic, de = 0.2, 0.19
    x = np.zeros(13)
    x[:7] = V, gam, al, Q, h, phi, phid
    x[9], x[10] = 0.05, 0.3
    rho = c("atmosphere", "rho0") * math.exp(-(h - c("atmosphere", "h0")) / c("atmosphere", "hs"))
    qbar = 0.5 * rho * V * V
    S, cbar, zT = c("geometry", "S"), c("geometry", "cbar"), c("geometry", "z_T")
    m, I, g = c("mass", "m"), c("mass", "Iyy"), c("mass", "g")
    CL = c("lift", "CL_alpha") * al + c("lift", "CL_de") * de + c("lift", "CL_0")
    CD = (c("drag", "CD_alpha2") * al**2 + c("drag", "CD_alpha") * al + c("drag", "CD_de2") * de**2
          + c("drag", "CD_de") * de + c("drag", "CD_0"))
    CM = c("moment", "CM_alpha2") * al**2 + c("moment", "CM_alpha") * al + c("moment", "CM_0") + c("moment", "CM_de") * de
    ctp, ct = c("thrust", "CT_phi"), c("thrust", "CT")
    T = sum((ctp[k] * phi + ct[k]) * al ** (3 - k) for k in range(4))
    L, D, M = qbar * S * CL, qbar * S * CD, zT * T + qbar * S * cbar * CM
    gdot = (L + T * math.sin(al)) / (m * V) - g * math.cos(gam) / V
    w2, z2 = c("modes", "omega")[1], c("modes", "zeta")[1]
    wn, zn = c("actuator", "omega_n"), c("actuator", "zeta_n")
    expect = [(T * math.cos(al) - D) / m - g * math.sin(gam), gdot, Q - gdot, M / I, V * math.sin(gam),
              phid, -2 * zn * wn * phid - wn**2 * (phi - phic), 0.0, 0.0, 0.3, -2 * z2 * w2 * 0.3 - w2**2 * 0.05, 0.0, 0.0]
    got = fahv.Plant("parker2007").derivatives(x, [phic, de])
    np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-14)
    f = fahv.Plant("parker2007").forces(x, [phic, de])
    assert set(f) == {"L", "D", "T", "M", "N1", "N2", "N3", "qbar"}
    assert f["qbar"] == pytest.approx(qbar, rel=1e-14)
    assert f["M"] == pytest.approx(M, rel=1e-12)


def test_vehicles_and_provenance():
    assert {"parker2007", "fahv-derived"} <= set(fahv.vehicles())
    v = fahv.vehicle("parker2007")
    coefs = v.coefficients()
    assert all(c.tag in {"V3", "V", "C", "B", "R", "F"} and c.source for c in coefs)
    by_key = {(c.section, c.key): c for c in coefs}
    assert by_key[("moment", "CM_0")].value == 0.18979
    assert by_key[("mass", "Iyy")].value == 5e5
    assert by_key[("modes", "omega")].tag == "R"  # marked unverified


def test_vehicle_pickles_and_round_trips():
    v = fahv.vehicle("parker2007")
    w = pickle.loads(pickle.dumps(v))
    x = fahv.trim(v).state
    np.testing.assert_array_equal(fahv.Plant(v).derivatives(x, [0.3, 0.2]), fahv.Plant(w).derivatives(x, [0.3, 0.2]))


def test_malformed_vehicle_files_name_file_and_key(tmp_path):
    text = (VEHICLE_DIR / "parker2007.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("CD_alpha2 =", "CD_alpha2x ="))
    with pytest.raises(fahv.VehicleFileError, match=r"bad\.toml:41:1: drag\.CD_alpha2x: unknown field"):
        fahv.vehicle(bad)
    bad.write_text(text.replace('g   = { value = 32.17,', 'g   = { value = "fast",'))
    with pytest.raises(fahv.VehicleFileError, match=r"bad\.toml"):
        fahv.vehicle(bad)
    bad.write_text(text.replace("Iyy = { value = 5.0e5", "Iyy = { value = 0.0"))
    with pytest.raises(fahv.VehicleFileError, match=r"mass\.Iyy"):
        fahv.vehicle(bad)
    bad.write_text("this is [not toml")
    with pytest.raises(fahv.VehicleFileError, match=r"bad\.toml"):
        fahv.vehicle(bad)
    with pytest.raises(fahv.UnknownNameError, match="parker2007"):
        fahv.vehicle("no-such-vehicle")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_are_rejected(bad):
    p = fahv.Plant("parker2007")
    x = fahv.trim("parker2007").state.copy()
    x[3] = bad
    with pytest.raises(fahv.InvalidInputError, match="state: element 3"):
        p.derivatives(x, [0.3, 0.2])
    with pytest.raises(fahv.InvalidInputError, match="inputs"):
        p.derivatives(fahv.trim("parker2007").state, [bad, 0.2])


def test_wrong_shapes_are_rejected():
    p = fahv.Plant("parker2007")
    with pytest.raises(fahv.InvalidInputError, match=r"state: expected shape \(13,\)"):
        p.derivatives(np.zeros(12), [0.3, 0.2])
    with pytest.raises(fahv.InvalidInputError, match="inputs"):
        p.derivatives(np.zeros(13), [[0.3, 0.2]])
    with pytest.raises(fahv.InvalidInputError, match="uncertainty"):
        fahv.Plant("parker2007", uncertainty={"C_X": 1.0})

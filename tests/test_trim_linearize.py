"""Level-flight trims of parker2007 against an independent solve; linearization against
finite differences."""

import fahv
import numpy as np
import pytest

# (V, h, alpha deg, phi, delta_e deg) from an independent fsolve of T cos(alpha) = D,
# L + T sin(alpha) = m g, M = 0 for the rigid Parker set (m = 300, g = 32.17, C_M^0 = +0.18979):
# the linearization point of source [B] (docs/model-provenance.md), the paper's Case 1 start and
# end (Table 1), and Mach 8 at 85 kft.
TABLE = [
    (7702.0808, 85000, 1.644, 0.268, 12.54),
    (7710.0, 85000, 1.639, 0.268, 12.53),
    (7810.0, 87000, 1.812, 0.265, 12.94),
    (7846.4, 85000, 1.554, 0.270, 12.33),
]


@pytest.mark.parametrize("V,h,alpha,phi,de", TABLE)
def test_parker_trims(V, h, alpha, phi, de):
    t = fahv.trim("parker2007", V=V, h=h)
    # The table is rounded to 3 decimals (alpha) and 2 (delta_e).
    assert np.degrees(t.alpha) == pytest.approx(alpha, abs=5e-4 + 1e-3)
    assert t.phi == pytest.approx(phi, abs=5e-4 + 1e-3)
    assert np.degrees(t.delta_e) == pytest.approx(de, abs=5e-3 + 1e-3)
    assert t.residual < 1e-9
    np.testing.assert_allclose(fahv.Plant("parker2007").derivatives(t.state, t.inputs), 0, atol=1e-9)
    assert t.state[1] == 0 and t.state[3] == 0


def test_trim_failure_is_clear():
    with pytest.raises(fahv.TrimError, match="no level-flight trim"):
        fahv.trim("parker2007", V=1000.0, h=85000.0)
    with pytest.raises(fahv.InvalidInputError, match="V"):
        fahv.trim("parker2007", V=-5.0)
    with pytest.raises(fahv.InvalidInputError, match="h"):
        fahv.trim("parker2007", h=float("nan"))


def test_linearization_matches_central_differences():
    t = fahv.trim("parker2007", 7702.0808, 85000)
    x = t.state.copy()
    x[1], x[3], x[7] = 0.01, 0.002, 0.1
    u = np.array([0.29, 0.2])
    lin = fahv.linearize("parker2007", x, u)
    p = fahv.Plant("parker2007")
    steps = np.r_[1.0, 1e-5, 1e-5, 1e-5, 1.0, np.full(8, 1e-5), 1e-5, 1e-5]
    for j in range(15):
        dx, du = np.zeros(13), np.zeros(2)
        (dx if j < 13 else du)[j if j < 13 else j - 13] = steps[j]
        fd = (p.derivatives(x + dx, u + du) - p.derivatives(x - dx, u - du)) / (2 * steps[j])
        col = lin.A[:, j] if j < 13 else lin.B[:, j - 13]
        np.testing.assert_allclose(col, fd, rtol=1e-6, atol=1e-9)
    assert lin.C.shape == (2, 13) and lin.C[0, 0] == 1 and lin.C[1, 4] == 1 and not lin.D.any()
    assert lin.output_names == ("V", "h")


def test_one_unstable_short_period_pole():
    t = fahv.trim("parker2007", 7702.0808, 85000)
    ev = fahv.linearize("parker2007", t.state, t.inputs).eigenvalues
    unstable = ev[ev.real > 1e-6]
    assert unstable.size == 1 and unstable[0].imag == 0
    assert unstable[0].real == pytest.approx(1.69, abs=0.02)


def test_to_control_state_space():
    control = pytest.importorskip("control")  # installed by .[test]; optional for users
    t = fahv.trim("parker2007")
    sys = fahv.linearize("parker2007", t.state, t.inputs).to_control()
    assert isinstance(sys, control.StateSpace)
    assert sys.nstates == 13 and sys.ninputs == 2 and sys.noutputs == 2
    assert list(sys.state_labels) == list(fahv.STATE_NAMES)

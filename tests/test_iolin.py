"""Input-output linearization from Python; Remark 1 (B nonsingular at trim)."""

import fahv
import numpy as np
import pytest


def test_f_plus_bu_vanishes_at_trim_with_frozen_elevator():
    t = fahv.trim("parker2007", 7710, 85000)
    io = fahv.io_linearization("parker2007", t.state, frozen_delta_e=t.delta_e)
    np.testing.assert_allclose(io.output_derivatives(t.inputs), 0, atol=1e-10)
    assert set(io.lower) == {"V_dot", "V_ddot", "h_dot", "h_ddot", "h_dddot"}
    assert io.f.shape == (2,) and io.B.shape == (2, 2)
    # Without the elevator's lift (variant a) the trim is not an equilibrium of the design model.
    io_a = fahv.io_linearization("parker2007", t.state)
    assert abs(io_a.output_derivatives(t.inputs)[1]) > 1e-3
    np.testing.assert_allclose(io_a.B, io.B, rtol=1e-14)


def test_lower_derivatives_match_the_plant():
    t = fahv.trim("parker2007", 7710, 85000)
    x = t.state.copy()
    x[1], x[3] = 0.01, 0.003
    io = fahv.io_linearization("parker2007", x, frozen_delta_e=0.2)
    dx = fahv.Plant("parker2007").derivatives(x, [0.0, 0.2])
    assert io.lower["V_dot"] == pytest.approx(dx[0], rel=1e-13)
    assert io.lower["h_dot"] == pytest.approx(dx[4], rel=1e-13)


def test_b_is_nonsingular_over_the_envelope():
    m = fahv.envelope_map("parker2007")
    assert m.trimmed.all()
    assert np.all(m.det < 0)  # one sign: no singular surface is crossed
    assert np.max(m.cond) < 100
    fig = m.plot()
    assert len(fig.axes) >= 2

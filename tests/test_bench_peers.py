"""The benchmark peers (benches/peers) reproduce fahv's closed loop: a correctness check,
not a timing test. The Numba check runs only where numba is installed (`fahv[bench]`)."""

from __future__ import annotations

import sys
from pathlib import Path

import fahv
import numpy as np
import pytest

PEERS = Path(__file__).resolve().parents[1] / "benches" / "peers"
sys.path.insert(0, str(PEERS))

import peer_common as common  # noqa: E402

TOL = 1e-6


@pytest.fixture(scope="module")
def ref2():
    return common.fahv_reference(2.0)


def test_generated_lie_derivatives_match_fahv_io_linearization():
    lie = common.lie_module().lie
    t = fahv.trim("parker2007", V=7710, h=85000)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = t.state.copy()
        x[:7] += rng.normal(size=7) * np.array([50, 0.01, 0.01, 0.005, 500, 0.05, 0.1])
        de = float(rng.uniform(-0.2, 0.3))
        io = fahv.io_linearization("parker2007", x, frozen_delta_e=de)
        V1, V2, fV, h1, h2, h3, fh, b11, b12, b21, b22 = lie(*x[:7], de)
        got = np.array([fV, fh, b11, b12, b21, b22, V1, V2, h1, h2, h3])
        want = np.array([*io.f, *io.B.ravel(), *(io.lower[k] for k in ("V_dot", "V_ddot", "h_dot", "h_ddot", "h_dddot"))])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_numpy_peer_reproduces_fahv(ref2):
    import numpy_rk4

    s, _ = common.case1_setup(duration=2.0)
    _, X, U = numpy_rk4.simulate(s)
    err = common.compare_trajectories(X, U, ref2.states, ref2.inputs)
    assert err < TOL, err
    # The states really moved: the check is not against a constant trajectory.
    assert np.ptp(X[3]) > 1e-5 and np.ptp(U[1]) > 1e-4


def test_comparison_detects_a_wrong_loop(ref2):
    # The same peer with a different lift time constant must fail the check.
    import numpy_rk4

    s, _ = common.case1_setup(duration=2.0)
    s.lift_tau = 0.5
    _, X, U = numpy_rk4.simulate(s)
    assert common.compare_trajectories(X, U, ref2.states, ref2.inputs) > TOL


def test_scipy_peer_reproduces_fahv():
    pytest.importorskip("scipy")
    import scipy_ivp

    s, _ = common.case1_setup(duration=0.3)
    _, X, U = scipy_ivp.simulate(s)
    ref = common.fahv_reference(0.3)
    assert common.compare_trajectories(X, U, ref.states, ref.inputs) < TOL


def test_numba_peer_reproduces_fahv(ref2):
    pytest.importorskip("numba")
    import numba_rk4

    s, _ = common.case1_setup(duration=2.0)
    _, X, U = numba_rk4.simulate(s, 1)
    assert common.compare_trajectories(X, U, ref2.states, ref2.inputs) < TOL


def test_generated_source_is_current():
    pytest.importorskip("sympy")
    import gen_lie

    assert gen_lie.source("parker2007") == (PEERS / "_lie_parker2007.py").read_text(encoding="utf-8")

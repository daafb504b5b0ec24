"""Euler-Bernoulli beam model of fahv.physics against analytic beam theory."""

import math

import numpy as np
import pytest
from fahv.physics import structure as st

L, M_LEN, EI = 100.0, 3.0, 2.4e8


def _uniform(bc="free", n=80, n_modes=3):
    return st.beam_modes(np.linspace(0, L, n + 1), M_LEN, EI, bc=bc, n_modes=n_modes)


def test_free_free_uniform_frequencies_match_analytic_betaL():
    b = _uniform()
    scale = math.sqrt(EI / (M_LEN * L ** 4))
    betaL = np.sqrt(b.omega / scale)
    assert betaL == pytest.approx([4.7300, 7.8532, 10.9956], abs=2e-4)
    # uniform free-free beam, omega_1 = 4.730^2 sqrt(EI / (m/L L^4)): EI = 2.40e8 at
    # m = 300 slug/ft, L = 100 ft gives omega_1 ~ 20 rad/s
    assert b.omega[0] == pytest.approx(20.0, abs=0.05)
    assert b.omega[1] / b.omega[0] == pytest.approx(2.757, abs=2e-3)
    # the two rigid-body modes have (numerically) zero frequency
    assert np.all(b.rigid_omega < 1e-2 * b.omega[0])


def test_cantilever_uniform_first_frequency():
    b = _uniform(bc="clamped-left", n_modes=2)
    betaL = np.sqrt(b.omega / math.sqrt(EI / (M_LEN * L ** 4)))
    assert betaL[0] == pytest.approx(1.8751, abs=1e-4)
    assert betaL[1] == pytest.approx(4.6941, abs=2e-4)


def test_mass_normalization_and_orthogonality_to_rigid_motion():
    b = _uniform(n=100)
    x = np.linspace(0, L, 4001)
    phi = b.phi(x)
    w = np.full(x.size, x[1] - x[0])
    w[0] = w[-1] = 0.5 * w[0]
    gram = (phi * M_LEN * w) @ phi.T
    assert gram == pytest.approx(np.eye(3), abs=1e-6)
    # free-free modes carry no net momentum or angular momentum (mean axes)
    # (trapezoid quadrature error only; scale of m|phi| integral ~ 30)
    assert np.all(np.abs(phi @ (M_LEN * w)) < 1e-4)
    assert np.all(np.abs(phi @ (M_LEN * w * (x - 50.0))) < 1e-2)
    # analytic uniform free-free mode 1: phi(0) = 2/sqrt(m L) for unit modal mass
    assert b.phi([0.0])[0, 0] == pytest.approx(2.0 / math.sqrt(M_LEN * L), rel=1e-6)
    # analytic shape cosh + cos - sigma (sinh + sin), betaL = 4.7300, sigma = 0.98250
    bx = 4.730040745 * x / L
    ana = np.cosh(bx) + np.cos(bx) - 0.982502215 * (np.sinh(bx) + np.sin(bx))
    ana *= (2.0 / math.sqrt(M_LEN * L)) / ana[0]
    assert np.max(np.abs(phi[0] - ana)) < 1e-4 * np.max(np.abs(ana))


def test_slope_is_derivative_of_shape():
    b = _uniform()
    x = np.linspace(1.0, 99.0, 50)
    h = 1e-4
    fd = (b.phi(x + h) - b.phi(x - h)) / (2 * h)
    assert b.dphi(x) == pytest.approx(fd, abs=1e-7)


def test_generalized_force_of_uniform_load_on_free_free_beam_is_zero():
    # a uniform load is rigid-body work: orthogonal to elastic modes (to FE accuracy)
    b = _uniform()
    xs = np.linspace(0.25, L - 0.25, 200)
    N = st.generalized_forces(b, xs, np.full(200, 0.5))
    assert np.all(np.abs(N) < 1e-3 * 0.5 * L * np.abs(b.phi([0.0])[:, 0]))
    # a point load at the nose excites mode i by F phi_i(0)
    N = st.generalized_forces(b, [], [], point_loads=[(0.0, 100.0)])
    assert pytest.approx(100.0 * b.phi([0.0])[:, 0]) == N


def test_vehicle_mass_model_totals():
    mm = st.MassModel(100.0, 1.0, [(10.0, 30.0, 100.0), (70.0, 90.0, 100.0)])
    b = st.vehicle_modes(mm, EI, n_elem=100)
    assert b.total_mass == pytest.approx(300.0)
    assert b.x_cg == pytest.approx(50.0)
    I_exp = 100.0 * L ** 2 / 12 + 2 * 100.0 * (30.0 ** 2 + 20.0 ** 2 / 12)
    assert b.I_cg == pytest.approx(I_exp, rel=1e-9)

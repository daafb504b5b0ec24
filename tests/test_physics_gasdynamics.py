"""Gas-dynamics relations of fahv.physics against textbook values (NACA 1135, US-1976)."""

import math

import pytest
from fahv.physics import gasdynamics as gd

rad = math.radians


def test_oblique_shock_check_values_at_mach_8():
    # theta-beta-M relation (NACA Report 1135) at M = 8, turn 7.715 deg
    # (tau1l + alpha at alpha = 1.5153 deg), weak branch, gamma = 1.4
    s = gd.oblique_shock(8.0, rad(7.715))
    assert math.degrees(s.beta) == pytest.approx(13.288, abs=2e-3)
    assert s.p_ratio == pytest.approx(3.778, abs=2e-3)
    assert s.T_ratio == pytest.approx(1.561, abs=2e-3)
    assert pytest.approx(6.262, abs=2e-3) == s.M2
    # upper surface at the same alpha: turn 1.485 deg
    s = gd.oblique_shock(8.0, rad(1.485))
    assert math.degrees(s.beta) == pytest.approx(8.142, abs=2e-3)
    assert s.p_ratio == pytest.approx(1.331, abs=2e-3)
    assert pytest.approx(7.651, abs=2e-3) == s.M2


def test_oblique_shock_naca1135_values():
    # NACA 1135 chart/table values: M=2, theta=10 deg -> beta = 39.31 deg, p2/p1 = 1.707, M2 = 1.641
    s = gd.oblique_shock(2.0, rad(10.0))
    assert math.degrees(s.beta) == pytest.approx(39.31, abs=0.01)
    assert s.p_ratio == pytest.approx(1.707, abs=2e-3)
    assert pytest.approx(1.641, abs=2e-3) == s.M2
    # M=3, theta=20 deg -> beta = 37.76 deg, p2/p1 = 3.771
    s = gd.oblique_shock(3.0, rad(20.0))
    assert math.degrees(s.beta) == pytest.approx(37.76, abs=0.01)
    assert s.p_ratio == pytest.approx(3.771, abs=3e-3)
    # maximum turning angle at M = 2 is 22.97 deg
    assert math.degrees(gd.max_turn_angle(2.0)) == pytest.approx(22.97, abs=0.01)
    with pytest.raises(gd.GasDynamicsError):
        gd.oblique_shock(2.0, rad(23.5))


def test_theta_beta_m_roundtrip_weak_branch():
    for M in (1.5, 2.5, 5.0, 8.0, 12.0):
        tmax = gd.max_turn_angle(M)
        for frac in (0.01, 0.3, 0.7, 0.99):
            th = frac * tmax
            b = gd.shock_angle(M, th)
            assert gd.theta_from_beta(M, b) == pytest.approx(th, abs=1e-11)
            assert math.asin(1 / M) < b <= gd._beta_max(M, gd.GAMMA) + 1e-12


def test_normal_shock_naca1135():
    s = gd.normal_shock(2.0)
    assert s.p_ratio == pytest.approx(4.5, rel=1e-12)
    assert s.rho_ratio == pytest.approx(2.6667, abs=1e-4)
    assert s.T_ratio == pytest.approx(1.6875, abs=1e-4)
    assert pytest.approx(0.57735, abs=1e-5) == s.M2
    assert s.p0_ratio == pytest.approx(0.72087, abs=1e-5)


def test_prandtl_meyer_and_inverse():
    assert math.degrees(gd.prandtl_meyer(2.0)) == pytest.approx(26.380, abs=1e-3)
    assert math.degrees(gd.prandtl_meyer(3.0)) == pytest.approx(49.757, abs=1e-3)
    assert math.degrees(gd.prandtl_meyer(1.0)) == 0.0
    assert math.degrees(gd.nu_max()) == pytest.approx(130.454, abs=1e-3)
    for M in (1.01, 1.5, 2.0, 4.0, 8.0, 20.0):
        assert gd.inverse_prandtl_meyer(gd.prandtl_meyer(M)) == pytest.approx(M, rel=1e-10)


def test_expansion_is_isentropic_and_reversible():
    t = gd.expansion(8.0, rad(5.0))
    assert t.M2 > 8.0 and t.p_ratio < 1.0
    back = gd.expansion(t.M2, -rad(5.0))
    assert pytest.approx(8.0, rel=1e-10) == back.M2
    assert t.p_ratio * back.p_ratio == pytest.approx(1.0, rel=1e-10)
    assert t.p_ratio == pytest.approx(t.T_ratio ** 3.5, rel=1e-12)


def test_isentropic_relations():
    assert gd.t0_over_t(2.0) == pytest.approx(1.8)
    assert gd.p0_over_p(2.0) == pytest.approx(7.8244, abs=1e-4)
    assert gd.area_ratio(2.0) == pytest.approx(1.6875, abs=1e-4)
    assert gd.mach_from_area_ratio(1.6875) == pytest.approx(2.0, abs=1e-5)
    assert gd.mach_from_area_ratio(1.6875, supersonic=False) == pytest.approx(0.3722, abs=1e-4)
    M2 = gd.isentropic_area_change(3.0, 0.5)
    assert gd.area_ratio(M2) == pytest.approx(0.5 * gd.area_ratio(3.0), rel=1e-10)
    with pytest.raises(gd.GasDynamicsError):
        gd.isentropic_area_change(1.2, 0.5)


def test_rayleigh_relations_naca1135():
    # NACA 1135 Rayleigh table, M = 2: T0/T0* = 0.7934, p/p* = 0.3636, T/T* = 0.5289
    assert gd.rayleigh_t0_ratio(2.0) == pytest.approx(0.79339, abs=1e-5)
    assert gd.rayleigh_p_ratio(2.0) == pytest.approx(0.36364, abs=1e-5)
    assert gd.rayleigh_t_ratio(2.0) == pytest.approx(0.52893, abs=1e-5)
    assert gd.rayleigh_t0_ratio(1.0) == pytest.approx(1.0)
    for M in (1.1, 2.0, 3.5, 6.0):
        assert gd.rayleigh_mach_supersonic(gd.rayleigh_t0_ratio(M)) == pytest.approx(M, rel=1e-10)


def test_rayleigh_heat_addition_and_choking():
    r = gd.rayleigh_heat_addition(3.0, 1.2)
    assert not r.choked and 1.0 < r.M2 < 3.0
    # momentum conservation p(1 + g M^2) constant across the combustor
    g = gd.GAMMA
    assert r.p_ratio * (1 + g * r.M2 ** 2) == pytest.approx(1 + g * 9.0, rel=1e-10)
    # T0 ratio reproduced from static T and M
    t0r = r.T_ratio * gd.t0_over_t(r.M2) / gd.t0_over_t(3.0)
    assert t0r == pytest.approx(1.2, rel=1e-9)
    lim = 1.0 / gd.rayleigh_t0_ratio(3.0)
    r = gd.rayleigh_heat_addition(3.0, lim * 1.1)
    assert r.choked and r.M2 == 1.0 and r.T0_ratio == pytest.approx(lim)
    with pytest.raises(gd.GasDynamicsError):
        gd.rayleigh_heat_addition(3.0, lim * 1.1, clip=False)


def test_us1976_atmosphere():
    # U.S. Standard Atmosphere, 1976, at 85 000 ft: T = 222.45 K, p = 2219 Pa, rho = 6.7434e-5 slug/ft3
    a = gd.atmosphere(85000.0)
    assert pytest.approx(222.45, abs=0.02) == a.T / 1.8
    assert a.p * 47.880259 == pytest.approx(2219.0, abs=1.0)
    assert a.rho == pytest.approx(6.7434e-5, rel=2e-4)
    assert a.a == pytest.approx(980.95, abs=0.05)
    # sea level and the 11 km tropopause (US-76 table values)
    T, p, rho, _a = gd.atmosphere_si(0.0)
    assert (T, p, rho) == pytest.approx((288.15, 101325.0, 1.2250), rel=1e-4)
    T, p, _rho, _a = gd.atmosphere_si(11019.1)   # geopotential 11 km
    assert pytest.approx(216.65, abs=0.01) == T and p == pytest.approx(22632.0, rel=2e-4)
    # 150 kft = 45.72 km: US-76 table T = 266.3 K, p ~ 140 Pa (interpolated: 45 km 149.1 Pa)
    T, p, _rho, _a = gd.atmosphere_si(45000.0)
    assert pytest.approx(264.16, abs=0.1) == T and p == pytest.approx(149.1, rel=5e-3)

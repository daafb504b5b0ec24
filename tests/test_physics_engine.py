"""Conservation checks of the quasi-1-D scramjet and sanity of the assembled model."""

import math

import numpy as np
import pytest
from fahv import physics as P

gd = P.gasdynamics
MODEL = P.TruthModel()
VEH = MODEL.v
V0, H0 = 7846.4, 85000.0


def _eval(alpha_deg=1.5, phi=0.3, de_deg=10.0, **kw):
    return MODEL.evaluate(V0, H0, math.radians(alpha_deg), phi=phi, de=math.radians(de_deg), **kw)


def test_vehicle_file_geometry_closes_and_cowl_lip_on_design_shock():
    # tau2 + tau1u equals the aftbody closure angle (docs/physics-model.md §1, Geometry)
    assert abs(math.degrees(VEH.closure_error)) < 0.01
    assert pytest.approx(100.0) == VEH.L
    # thrust line 8.36 ft below the c.g. (read z_T of the rigid fit)
    assert VEH.z_T == pytest.approx(8.36, abs=0.01)
    assert VEH.x_cg == pytest.approx(55.0, abs=0.05)
    # shock-on-lip at Mach 8, design alpha: freestream capture = entrance-plane flux
    a_d = VEH.data["geometry"]["design_alpha"]["value"]
    atm = gd.atmosphere(H0)
    e = MODEL.evaluate(8.0 * atm.a, H0, math.radians(a_d), phi=0.0).engine
    st_a = e.stations["a"]
    lip = np.array([VEH.x_lip, VEH.z_lip])
    d = np.array([math.cos(VEH.tau1l), -math.sin(VEH.tau1l)])
    h_plane = abs(lip[0] * d[1] - lip[1] * d[0])
    assert st_a.rho * st_a.u * h_plane == pytest.approx(e.mdot, rel=1e-9)
    n = np.array([-math.sin(math.radians(a_d)), math.cos(math.radians(a_d))])
    assert atm.rho * 8.0 * atm.a * (-(lip @ n)) == pytest.approx(e.mdot, rel=1e-6)


@pytest.mark.parametrize("alpha_deg,phi", [(-1.0, 0.1), (1.5, 0.3), (4.0, 0.5)])
def test_engine_mass_conservation(alpha_deg, phi):
    e = _eval(alpha_deg, phi).engine
    for k in ("a", "1", "2", "3", "e"):
        assert e.stations[k].mdot == pytest.approx(e.mdot, rel=1e-9), k
    # the captured mass never exceeds the freestream tube through the lip streamline
    atm = gd.atmosphere(H0)
    n = np.array([-math.sin(math.radians(alpha_deg)), math.cos(math.radians(alpha_deg))])
    h_cap = -(np.array([VEH.x_lip, VEH.z_lip]) @ n)
    # (1e-5: rounding of the SI->English unit factors of the atmosphere)
    assert e.mdot <= atm.rho * V0 * h_cap * (1 + 1e-5)
    assert e.mdot_fuel == pytest.approx(VEH.f_st * phi * e.mdot)


@pytest.mark.parametrize("phi", [0.0, 0.2, 0.5])
def test_combustor_energy_and_momentum_conservation(phi):
    e = _eval(1.5, phi).engine
    s2, s3 = e.stations["2"], e.stations["3"]
    cp = VEH.gamma * VEH.R / (VEH.gamma - 1)
    # total-enthalpy rise (from the static states) equals the heat released
    dH = e.mdot * cp * (s3.T * gd.t0_over_t(s3.M) - s2.T * gd.t0_over_t(s2.M))
    assert not e.choked
    assert dH == pytest.approx(VEH.eta_c * VEH.f_st * phi * e.mdot * VEH.H_f, rel=1e-9, abs=1e-6)
    # constant-area duct without friction: impulse p A + mdot u conserved
    assert s3.p * s3.A + e.mdot * s3.u == pytest.approx(s2.p * s2.A + e.mdot * s2.u, rel=1e-9)
    # adiabatic inlet, diffuser and nozzle conserve total temperature
    T0inf = e.stations["inf"].T0
    for k in ("a", "1", "2"):
        assert pytest.approx(T0inf, rel=1e-9) == e.stations[k].T0
    assert pytest.approx(s3.T0, rel=1e-9) == e.stations["e"].T0
    # entropy: total pressure never rises through shocks or heat addition
    p0 = [e.stations[k].p * gd.p0_over_p(e.stations[k].M) for k in ("inf", "a", "1", "2", "3")]
    assert all(b <= a * (1 + 1e-9) for a, b in zip(p0, p0[1:]))


def test_thermal_choking_is_detected_and_limits_heat():
    e = _eval(1.5, 3.0).engine
    assert e.choked
    assert pytest.approx(1.0) == e.stations["3"].M
    assert e.heat < e.heat_requested
    # more fuel past choking cannot add heat
    e2 = _eval(1.5, 4.0).engine
    assert e2.heat == pytest.approx(e.heat, rel=1e-9)


def test_thrust_rises_with_phi_and_rigid_model_is_smooth():
    T = [_eval(1.5, phi).T for phi in (0.0, 0.2, 0.4)]
    assert T[0] < T[1] < T[2]
    assert abs(T[0]) < 1000.0          # cold engine: roughly drag-neutral
    # lift rises with alpha, elevator: nose-down moment for trailing-edge-down deflection
    assert _eval(3.0).L > _eval(1.0).L
    assert _eval(de_deg=15.0).M < _eval(de_deg=5.0).M


def test_piston_theory_gives_pitch_damping_and_modal_damping():
    e0 = _eval()
    eq = _eval(Q=0.05)
    assert eq.M < e0.M                 # nose-up pitch rate -> nose-down (damping) moment
    for i in range(3):
        ed = np.zeros(3)
        ed[i] = 1.0
        assert _eval(eta_dot=ed).N[i] < e0.N[i]   # generalized force opposes modal velocity


def test_elastic_deflection_changes_inlet_and_thrust():
    e0 = _eval()
    eta = np.array([0.5, 0.0, 0.0])
    e1 = _eval(eta=eta)
    # bending mode 1 moves the nose relative to the inlet: ramp turn and capture change
    assert e1.engine.mdot != pytest.approx(e0.engine.mdot, rel=1e-4)
    assert pytest.approx(e0.T, rel=1e-4) != e1.T

"""Hand checks of fahv.physics's elastic loads, computed independently of its code path.

For a prescribed small modal deflection eta, the tests rebuild the deformed outline from
the mode shapes, solve the flow with their own theta-beta-M, Prandtl-Meyer and
Chavez-Schmidt formulas (written here, not imported), and compare with TruthModel.evaluate:

* modal normalization (integral m phi_i phi_j dx = delta_ij), orthogonality to the rigid
  translation and rotation (mean axes), Rayleigh quotient = omega_i^2;
* the deformed outline is w = sum phi_i eta_i at the load points, and N_i is the virtual
  work of every load on that displacement field, with the sign that deflects the structure
  in the direction of the load;
* forebody and upper surface: turning angles from the mode-shape slopes, shock and
  Prandtl-Meyer pressures, the lift and moment they change;
* the inlet: the forebody shock at the nose-to-inlet chord, and the momentum balance of the
  captured stream (forebody lift returned by the inlet's turning force);
* aftbody and nozzle: surface rotation under the Chavez-Schmidt pressure, exhaust direction;
* elevator and canard: incidence changed by the local beam slope.

Skin friction is switched off (pure pressure loads); Q = eta_dot = 0, so piston theory adds
nothing. The operating point is Parker et al. (2007)'s published one (docs/physics-model.md,
"The flexible truth plant parker2007-flex"), where the static elastic increments decide the
parker2007-flex question.
"""

import dataclasses
import math

import numpy as np
import pytest
from fahv import physics as P
from fahv.physics import structure

G = 1.4
VEH = dataclasses.replace(P.load_vehicle(), viscous=False)
MODEL = P.TruthModel(VEH)
MODES = VEH.modes
V0, H0 = 7702.0808, 85000.0
A0, DE0, PHI0 = math.radians(1.5153), math.radians(11.4635), 0.2514
ATM = P.gasdynamics.atmosphere(H0)
M0 = V0 / ATM.a
EPS = 0.01          # ft slug^0.5: w of a few hundredths of an inch


def _eval(eta=(0.0, 0.0, 0.0), model=MODEL, V=V0, h=H0, alpha=A0, **kw):
    kw = {"phi": PHI0, "de": DE0, "dc": 0.0, **kw}
    return model.evaluate(V, h, alpha, eta=np.asarray(eta, float), **kw)


def _unit(i, s=EPS):
    e = np.zeros(3)
    e[i] = s
    return e


def _w(x, eta):
    return np.asarray(eta) @ MODES.phi(x)


# --------------------------------------------------------------------------- own gas dynamics

def _theta(M, b):
    """theta-beta-M relation (NACA 1135 eq. 139)."""
    return math.atan(2.0 / math.tan(b) * (M * M * math.sin(b) ** 2 - 1.0)
                     / (M * M * (G + math.cos(2.0 * b)) + 2.0))


def _beta(M, th):
    """Weak-branch shock angle by bisection on [Mach angle, 45 deg] (theta rises there for M > 3)."""
    lo, hi = math.asin(1.0 / M) + 1e-15, math.radians(45.0)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _theta(M, mid) < th else (lo, mid)
    return 0.5 * (lo + hi)


def _shock(M, th):
    """(p2/p1, T2/T1, M2) of a weak oblique shock turning the flow by th > 0."""
    b = _beta(M, th)
    mn = (M * math.sin(b)) ** 2
    pr = 1.0 + 2.0 * G / (G + 1.0) * (mn - 1.0)
    rr = (G + 1.0) * mn / ((G - 1.0) * mn + 2.0)
    mn2 = (1.0 + 0.5 * (G - 1.0) * mn) / (G * mn - 0.5 * (G - 1.0))
    return pr, pr / rr, math.sqrt(mn2) / math.sin(b - th)


def _nu(M):
    k = math.sqrt((G + 1.0) / (G - 1.0))
    return k * math.atan(math.sqrt(M * M - 1.0) / k) - math.atan(math.sqrt(M * M - 1.0))


def _isentropic_turn(M, dth):
    """(p2/p1, T2/T1, M2) of a Prandtl-Meyer turn: dth > 0 expands, < 0 compresses."""
    target = _nu(M) + dth
    lo, hi = 1.0, 60.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _nu(mid) < target else (lo, mid)
    M2 = 0.5 * (lo + hi)
    tr = (1.0 + 0.5 * (G - 1.0) * M * M) / (1.0 + 0.5 * (G - 1.0) * M2 * M2)
    return tr ** (G / (G - 1.0)), tr, M2


def _turn(state, th, shock):
    M, p, T = state
    if th > 0 and shock:
        pr, tr, M2 = _shock(M, th)
    else:
        pr, tr, M2 = _isentropic_turn(M, -th)
    return M2, p * pr, T * tr


def _panel(x, z, side, alpha=A0):
    """Own shock-expansion solution on the chain of points (x, z): per-segment pressures and
    forces on the vehicle (Fx aft, Fz up), moment about the c.g. (nose up)."""
    s = 1.0 if side == "upper" else -1.0
    dx, dz = np.diff(x), np.diff(z)
    psi = np.arctan2(dz, dx)
    st, prev, p = (M0, ATM.p, ATM.T), alpha, []
    for k in range(len(dx)):
        st = _turn(st, s * (psi[k] - prev), shock=(k == 0))
        prev = psi[k]
        p.append(st[1])
    dp = np.array(p) - ATM.p
    Fx, Fz = s * dp * dz, -s * dp * dx       # -dp * (outward normal) * ds
    xm, zm = 0.5 * (x[1:] + x[:-1]), 0.5 * (z[1:] + z[:-1])
    Mc = np.sum((zm - VEH.z_cg) * Fx - (xm - VEH.x_cg) * Fz)
    return np.array(p), np.array([Fx.sum(), Fz.sum(), Mc])


def _totals(seg):
    Mc = np.sum((seg.zm - VEH.z_cg) * seg.Fx - (seg.xm - VEH.x_cg) * seg.Fz)
    return np.array([seg.Fx.sum(), seg.Fz.sum(), Mc])


def _edges(xm):
    """Segment end points of a uniform chain from its midpoints."""
    d = xm[1] - xm[0]
    return np.append(xm - 0.5 * d, xm[-1] + 0.5 * d)


def test_own_shock_solver_matches_the_textbook_check_value():
    # M = 8, turn 7.715 deg (NACA 1135; the value tests/test_physics_gasdynamics.py uses)
    pr, tr, M2 = _shock(8.0, math.radians(7.715))
    assert (pr, tr, M2) == pytest.approx((3.778, 1.561, 6.262), abs=2e-3)


# --------------------------------------------------------------------------- structure

def _gauss_integrals():
    """Integrals over the beam by 6-point Gauss-Legendre per element (exact for the cubic
    Hermite shapes and piecewise-constant mass): modal mass matrix, first moments, and the
    Rayleigh quotient integral of EI phi''^2."""
    x = MODES.x_nodes
    m_el = VEH.mass_model.element_mass(x)
    EI = VEH.data["structure"]["EI"]["value"]
    g, wg = np.polynomial.legendre.leggauss(6)
    gram, lin, rot, stiff, mass = np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros((3, 3)), 0.0
    for e in range(len(x) - 1):
        a, b = x[e], x[e + 1]
        xx, ww = 0.5 * (a + b) + 0.5 * (b - a) * g, 0.5 * (b - a) * wg
        ph = MODES.phi(xx)
        h = 1e-5 * (b - a)                       # curvature: the slope is quadratic in an element
        curv = (MODES.dphi(xx + h) - MODES.dphi(xx - h)) / (2 * h)
        gram += (ph * m_el[e] * ww) @ ph.T
        lin += ph @ (m_el[e] * ww)
        rot += ph @ (m_el[e] * ww * (xx - VEH.x_cg))
        stiff += (curv * EI * ww) @ curv.T
        mass += m_el[e] * (b - a)
    return gram, lin, rot, stiff, mass


def test_modes_are_mass_normalized_orthogonal_and_mean_axis():
    gram, lin, rot, stiff, mass = _gauss_integrals()
    assert mass == pytest.approx(300.0, rel=1e-12)
    assert gram == pytest.approx(np.eye(3), abs=1e-10)          # integral m phi_i phi_j dx = delta_ij
    # no net momentum or angular momentum about the c.g. (free-free modes, mean axes): so the
    # inertia loads of the rigid motion (and gravity) do no work on the modes
    scale = math.sqrt(mass)                                       # |integral m phi| <= sqrt(M)
    assert np.all(np.abs(lin) < 1e-6 * scale)
    assert np.all(np.abs(rot) < 1e-6 * scale * VEH.L)
    # the stiffness is consistent with the frequencies: integral EI phi''^2 = omega^2
    assert np.diag(stiff) == pytest.approx(MODES.omega ** 2, rel=1e-6)
    assert stiff - np.diag(np.diag(stiff)) == pytest.approx(np.zeros((3, 3)), abs=1e-6 * MODES.omega[-1] ** 2)
    # sign convention of structure.py: phi_i(nose) > 0 (w up)
    assert np.all(MODES.phi([0.0])[:, 0] > 0)


def test_deformed_outline_is_the_modal_deflection_at_the_load_points():
    # mode-shape evaluation point: each segment's midpoint moves by the mean of w at its ends
    eta = np.array([0.3, -0.1, 0.05])
    e0, e1 = _eval(), _eval(eta)
    for name in ("upper", "cowl", "aftbody"):
        s0, s1 = e0.surfaces[name], e1.surfaces[name]
        assert s1.xm == pytest.approx(s0.xm, abs=1e-12)
        xe = _edges(s0.xm)
        want = 0.5 * (_w(xe[1:], eta) + _w(xe[:-1], eta))
        assert s1.zm - s0.zm == pytest.approx(want, abs=1e-12), name
    for name, (xp, zp, *_f) in e1.plates.items():
        assert zp - e0.plates[name][1] == pytest.approx(float(_w([xp], eta)[0]), abs=1e-12)


def test_generalized_forces_are_the_virtual_work_of_all_loads():
    eta = np.array([0.4, 0.1, -0.03])
    e = _eval(eta)
    N = np.zeros(3)
    for s in e.surfaces.values():                  # upper, forebody, cowl, aftbody segments
        N += MODES.phi(s.xm) @ s.Fz
    for xp, _zp, _fx, fz in e.plates.values():     # elevator (and canard) at their pivots
        N += MODES.phi([xp])[:, 0] * fz
    for r, F in ((e.engine.r_a, e.engine.F_a), (e.engine.r_e, e.engine.F_e)):
        N += MODES.phi([r[0]])[:, 0] * F[1]        # engine: entrance and exit forces
    assert pytest.approx(N, rel=1e-12) == e.N
    # the work of the loads on a virtual deflection d_eta is N . d_eta: with the outline
    # moving by phi (previous test) an upward load where phi_i > 0 gives N_i > 0, and the
    # static response omega^2 eta = N then moves that point up, in the direction of the load
    for x_f in (0.0, 30.0, 85.0):
        n = structure.generalized_forces(MODES, [], [], point_loads=[(x_f, 100.0)])
        eta_s = n / MODES.omega ** 2
        assert float(_w([x_f], eta_s)[0]) > 0
        assert n @ eta_s > 0                       # positive work of the load on its own deflection


# --------------------------------------------------------------------------- forebody, upper surface

@pytest.mark.parametrize("i", [0, 1, 2])
def test_forebody_turning_angle_shock_and_loads(i):
    e0, e1 = _eval(), _eval(_unit(i))
    fb0, fb1 = e0.surfaces["forebody"], e1.surfaces["forebody"]
    # own deformed ramp on the panel's own x stations (its end, the entrance plane, moves a little)
    x = _edges(fb1.xm)
    z = -x * math.tan(VEH.tau1l) + _w(x, _unit(i))
    p_own, F_own = _panel(x, z, "lower")
    assert fb1.p == pytest.approx(p_own, rel=1e-9)
    x0 = _edges(fb0.xm)
    F0_own = _panel(x0, -x0 * math.tan(VEH.tau1l), "lower")[1]
    dF, dF_own = _totals(fb1) - _totals(fb0), F_own - F0_own
    assert dF == pytest.approx(dF_own, rel=1e-6, abs=1e-6)
    # first segment, linearized: its turn changes by -cos^2(tau1l) dw/dx of the chord, and the
    # pressure by p_inf d(p2/p1)/dtheta (central difference of the theta-beta-M relation)
    th0 = A0 + VEH.tau1l
    h = 1e-6
    dpi = (_shock(M0, th0 + h)[0] - _shock(M0, th0 - h)[0]) / (2 * h)
    dpsi0 = math.cos(VEH.tau1l) ** 2 * float(_w([x[1]], _unit(i))[0] - _w([0.0], _unit(i))[0]) / x[1]
    assert fb1.p[0] - fb0.p[0] == pytest.approx(ATM.p * dpi * (-dpsi0), rel=2e-3)
    # lift and moment change of the forebody in the stability axes
    ca, sa = math.cos(A0), math.sin(A0)
    assert dF[1] * ca - dF[0] * sa == pytest.approx(dF_own[1] * ca - dF_own[0] * sa, rel=1e-6)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_upper_surface_turning_angles_and_loads(i):
    x = np.linspace(0.0, VEH.L, VEH.n_seg + 1)
    z = x * math.tan(VEH.tau1u)
    s0, s1 = _eval().surfaces["upper"], _eval(_unit(i)).surfaces["upper"]
    p1, F1 = _panel(x, z + _w(x, _unit(i)), "upper")
    _p0, F0 = _panel(x, z, "upper")
    assert s1.p == pytest.approx(p1, rel=1e-9)
    assert _totals(s1) - _totals(s0) == pytest.approx(F1 - F0, rel=1e-6, abs=1e-6)


# --------------------------------------------------------------------------- inlet

@pytest.mark.parametrize("i", [0, 1, 2])
def test_inlet_shock_follows_the_deflected_ramp_chord(i):
    # the engine's forebody shock turns the stream by alpha + the angle of the deformed
    # nose-to-inlet chord; its post-shock pressure is station "a"
    eta = _unit(i)
    dz = -VEH.L_f * math.tan(VEH.tau1l) + float(_w([VEH.x_inlet], eta)[0] - _w([0.0], eta)[0])
    th = A0 - math.atan2(dz, VEH.L_f)
    pr, tr, M2 = _shock(M0, th)
    st = _eval(eta).engine.stations["a"]
    assert (st.p, st.T, st.M) == pytest.approx((ATM.p * pr, ATM.T * tr, M2), rel=1e-9)


def test_forebody_and_inlet_conserve_the_captured_streams_momentum():
    # Control volume: the captured stream tube from the freestream to the entrance plane.
    # With the forebody shock on the cowl lip (Mach 8, design alpha 1.5 deg) and no friction,
    # forebody force + entrance momentum flux F_a = mdot V (freestream direction), whatever
    # the ramp shape. So the forebody's extra lift from bending is returned by the inlet,
    # which turns the captured stream back to the duct axis: a conservation law, not an error.
    h = 85000.0
    atm = P.gasdynamics.atmosphere(h)
    V, a = 8.0 * atm.a, math.radians(VEH.data["geometry"]["design_alpha"]["value"])

    def resid(eta):
        e = _eval(eta, V=V, h=h, alpha=a, phi=0.0, de=0.0)
        Fa = np.asarray(e.engine.F_a)
        fz = e.surfaces["forebody"].Fz.sum()
        return np.array([e.surfaces["forebody"].Fx.sum() + Fa[0] - e.engine.mdot * V * math.cos(a),
                         fz + Fa[1] - e.engine.mdot * V * math.sin(a), fz])

    r0 = resid(np.zeros(3))
    assert np.all(np.abs(r0[:2]) < 1e-5 * 5.1 * V)      # ~1e-6 of the captured momentum (mdot ~ 5.1 slug/s)
    for i, tol in ((0, 0.02), (1, 0.02), (2, 0.25)):
        d = (resid(_unit(i, 1e-3)) - resid(_unit(i, -1e-3))) / 2e-3
        # first-order residual small against the forebody's own lift change (mode 3 bends
        # most near the entrance, where a one-state inlet is coarsest)
        assert abs(d[1]) < tol * abs(d[2]), (i, d)


# --------------------------------------------------------------------------- aftbody, nozzle

@pytest.mark.parametrize("i", [0, 1, 2])
def test_aftbody_rotation_under_chavez_schmidt_pressure(i):
    eta = _unit(i)
    e0, e1 = _eval(), _eval(eta)
    x = np.linspace(VEH.x_exit, VEH.L, VEH.n_seg + 1)
    z_rigid = VEH.z_b + (x - VEH.x_exit) * math.tan(VEH.aft_angle)

    def own(z, p_e):
        s = (0.5 * (x[1:] + x[:-1]) - VEH.x_exit) / VEH.L_a
        p = p_e / (1.0 + s * (p_e / ATM.p - 1.0))          # Chavez & Schmidt (1994)
        dp = p - ATM.p
        Fx, Fz = -dp * np.diff(z), dp * np.diff(x)          # lower surface
        xm, zm = 0.5 * (x[1:] + x[:-1]), 0.5 * (z[1:] + z[:-1])
        return np.array([Fx.sum(), Fz.sum(), np.sum((zm - VEH.z_cg) * Fx - (xm - VEH.x_cg) * Fz)])

    pe0, pe1 = e0.engine.stations["e"].p, e1.engine.stations["e"].p
    z1 = z_rigid + _w(x, eta)
    assert _totals(e1.surfaces["aftbody"]) == pytest.approx(own(z1, pe1), rel=1e-10)
    # at fixed exit pressure the outline's points move vertically, so the aftbody's projected
    # length and vertical force stay, and its axial force turns by the pressure-weighted
    # slope of w over the segments: dFx = -Fz * sum (p - p_inf) dw / sum (p - p_inf) dx.
    # Tail-up bending (mode 1: w' > 0 over the aftbody) gives thrust (dFx < 0).
    geo = own(z1, pe0) - own(z_rigid, pe0)
    Fz0 = own(z_rigid, pe0)[1]
    s_mid = (0.5 * (x[1:] + x[:-1]) - VEH.x_exit) / VEH.L_a
    dp = pe0 / (1.0 + s_mid * (pe0 / ATM.p - 1.0)) - ATM.p
    tilt = np.sum(dp * np.diff(_w(x, eta))) / np.sum(dp * np.diff(x))
    assert abs(geo[1]) < 1e-9 * abs(Fz0)
    assert geo[0] == pytest.approx(-Fz0 * tilt, rel=1e-9)
    if i == 0:
        assert tilt > 0 and geo[0] < 0
    # exhaust direction: the exit momentum leaves along the local duct slope w'(x_exit)
    Fe = e1.engine.F_e
    assert math.atan2(-Fe[1], -Fe[0]) == pytest.approx(float(eta @ MODES.dphi([VEH.x_exit])[:, 0]), abs=1e-12)


# --------------------------------------------------------------------------- control surfaces

def _plate(alpha, psi, chord):
    """Own two-face flat plate: windward shock, leeward Prandtl-Meyer expansion."""
    th = alpha - psi
    low = _turn((M0, ATM.p, ATM.T), th, True)[1]
    up = _turn((M0, ATM.p, ATM.T), -th, True)[1]
    dp = (low - up) * chord
    return -dp * math.sin(psi), dp * math.cos(psi)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_control_surface_incidence_follows_the_local_slope(i):
    eta = _unit(i, 0.2)
    model = P.TruthModel(VEH)                       # VEH keeps the fahv.physics canard
    e = _eval(eta, model=model)
    for name, x_p, c, dlt in (("elevator", VEH.x_elev, VEH.c_elev, DE0), ("canard", VEH.x_canard, VEH.c_canard, 0.0)):
        slope = float(eta @ MODES.dphi([x_p])[:, 0])
        # the plate is fixed to the body: its chord direction is -delta + w'(x_pivot), i.e. a
        # nose-up local section rotation (w' < 0) adds incidence
        fx, fz = _plate(A0, -dlt + slope, c)
        assert e.plates[name][2:] == pytest.approx((fx, fz), rel=1e-9), name
        # sign: body slope w' > 0 at the pivot lowers the surface's lift
        fz0 = _eval(model=model).plates[name][3]
        assert np.sign(fz - fz0) == -np.sign(slope)


# --------------------------------------------------------------------------- the static increment

def test_static_elastic_increment_at_the_published_point_is_nose_up():
    # fahv.physics as parker2007-flex uses it (skin friction on, canard removed) at Parker's
    # published point: the static deflection omega^2 eta = N(eta) adds a nose-up moment and
    # changes lift by about -1 % of the weight. A flexible explanation of the published point
    # would need about +852 lbf/ft and -9.6e3 lbf ft/ft (docs/physics-model.md): the moment
    # has the opposite sign, which no positive scaling of the couplings can change.
    model = P.TruthModel(dataclasses.replace(P.load_vehicle(), c_canard=0.0))
    e0 = _eval(model=model)
    eta = np.zeros(3)
    for _ in range(60):
        eta = _eval(eta, model=model).N / MODES.omega ** 2
    e1 = _eval(eta, model=model)
    assert eta == pytest.approx([0.698, 0.122, -0.0372], abs=2e-3)
    dL = (e1.L - e0.L) + (e1.T - e0.T) * math.sin(A0)
    assert -0.02 * 300 * 32.17 < dL < 0.0
    assert pytest.approx(1.33e4, rel=0.02) == e1.M - e0.M
    # nose-up bending (phi_1(nose) > 0) steepens the forebody ramp ...
    assert float(_w([VEH.x_inlet], eta)[0] - _w([0.0], eta)[0]) < 0
    # ... and tilts the aftbody and elevator tail-up
    assert float(eta @ MODES.dphi([VEH.x_elev])[:, 0]) > 0

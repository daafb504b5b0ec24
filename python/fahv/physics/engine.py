"""Quasi-1-D scramjet (after Chavez & Schmidt 1994 / Bolender & Doman).

Station chain:  infinity --(forebody shock)--> a (entrance plane at the cowl lip, flow
parallel to the ramp) --(cowl shock turning the flow parallel to the duct)--> 1
--(isentropic diffuser A2/A1 = A_d)--> 2 --(constant-area Rayleigh heat addition)--> 3
--(isentropic internal nozzle Ae/A3 = A_n)--> e (engine exit).

Mass capture: the smaller of the freestream tube between the nose and cowl-lip
streamlines (shock inside the lip) and the post-shock flow crossing the entrance plane
between ramp and lip (shock ahead of the lip: the rest spills).  At the design condition
the forebody shock sits on the lip and both are equal.

Force on the vehicle from the internal flow (momentum theorem on the duct control volume,
gauge pressures):  F = (mdot u_a + (p_a - p_inf) A_a) d_a - (mdot_e u_e + (p_e - p_inf) A_e) d_e
with d_a the ramp direction and d_e the duct direction at the exit.  The forebody ahead of
the entrance plane and the aftbody behind the exit are aerodynamic panels (no double count).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import gasdynamics as gd


@dataclass
class Station:
    M: float
    p: float     # lbf/ft^2
    T: float     # degR
    A: float     # ft^2 per ft span (flow area normal to the velocity)
    g: float = gd.GAMMA
    R: float = gd.R_AIR

    @property
    def u(self):
        return self.M * math.sqrt(self.g * self.R * self.T)

    @property
    def rho(self):
        return self.p / (self.R * self.T)

    @property
    def T0(self):
        return self.T * gd.t0_over_t(self.M, self.g)

    @property
    def mdot(self):
        return self.rho * self.u * self.A


@dataclass
class EngineResult:
    mdot: float               # air mass flow, slug/s per ft
    mdot_fuel: float
    stations: dict            # "inf", "a", "1", "2", "3", "e" -> Station
    heat: float               # heat actually released, ft lbf/s per ft
    heat_requested: float
    choked: bool
    spill: bool
    Fx: float                 # force on the vehicle, body x (aft), lbf/ft
    Fz: float
    M_cg: float               # nose-up moment about the c.g., lbf ft/ft
    thrust_axial: float       # -Fx
    r_a: tuple                # application points (entrance-plane centre, exit centre)
    r_e: tuple
    F_a: tuple = field(default=(0.0, 0.0))
    friction: float = 0.0     # internal wall shear force, lbf/ft (drag on the duct)
    F_e: tuple = field(default=(0.0, 0.0))


def scramjet(V: float, M_inf: float, p_inf: float, T_inf: float, alpha: float, phi: float,
             nose, ramp_end, lip, psi_exit: float, r_exit, cg, par,
             psi_inlet: float = 0.0) -> EngineResult:
    """Evaluate the engine.

    nose, ramp_end, lip, r_exit, cg: (x, z) points of the (deformed) geometry;
    psi_exit, psi_inlet: duct directions at exit and inlet (rad); par: object with gamma, R, H_f, f_st,
    eta_c, A_d, A_n.
    """
    g, R = par.gamma, par.R
    cp = g * R / (g - 1.0)
    nose = np.asarray(nose, float)
    d_r = np.asarray(ramp_end, float) - nose
    psi_r = math.atan2(d_r[1], d_r[0])
    d_r /= np.hypot(*d_r)
    lip = np.asarray(lip, float)

    inf = Station(M_inf, p_inf, T_inf, 1.0, g, R)
    # forebody shock (lower side: compressive turn alpha - psi_r)
    theta_f = alpha - psi_r
    sh = gd.turn_flow(M_inf, theta_f, g)
    Ma, pa, Ta = sh.M2, p_inf * sh.p_ratio, T_inf * sh.T_ratio
    rho_a = pa / (R * Ta)
    u_a = Ma * math.sqrt(g * R * Ta)

    # entrance plane: through the lip, normal to the ramp
    rel = lip - nose
    h_plane = abs(rel[0] * d_r[1] - rel[1] * d_r[0])
    top = nose + (rel @ d_r) * d_r
    # freestream capture height between the nose and lip streamlines
    n_free = np.array([-math.sin(alpha), math.cos(alpha)])
    h_cap = max(-(rel @ n_free), 0.0)
    m_free = inf.rho * V * h_cap
    m_plane = rho_a * u_a * h_plane
    spill = m_plane < m_free
    mdot = min(m_free, m_plane)
    A_a = mdot / (rho_a * u_a)
    st_a = Station(Ma, pa, Ta, A_a, g, R)

    # cowl shock: turn the flow from the ramp direction to the duct direction psi_inlet
    # (0 for the rigid vehicle, the local beam slope when deformed)
    theta_c = psi_inlet - psi_r
    c = gd.turn_flow(Ma, theta_c, g)
    M1, p1, T1 = c.M2, pa * c.p_ratio, Ta * c.T_ratio
    st1 = Station(M1, p1, T1, 1.0, g, R)
    st1.A = mdot / (st1.rho * st1.u)

    # isentropic diffuser
    try:
        M2 = gd.isentropic_area_change(M1, par.A_d, g)
    except gd.GasDynamicsError:
        M2 = 1.0      # unstart guard: diffuser chokes (outside the intended envelope)
    tr = gd.t0_over_t(M1, g) / gd.t0_over_t(M2, g)
    st2 = Station(M2, p1 * tr ** (g / (g - 1.0)), T1 * tr, st1.A * par.A_d, g, R)

    # Rayleigh combustor
    mf = par.f_st * phi * mdot
    q_req = par.eta_c * mf * par.H_f                     # ft lbf / s per ft (= slug ft^2/s^3)
    T0_ratio = 1.0 + q_req / (mdot * cp * st2.T0)
    ray = gd.rayleigh_heat_addition(M2, T0_ratio, g, clip=True) if M2 > 1.0 else \
        gd.RayleighResult(1.0, 1.0, 1.0, 1.0, True, 0.0)
    st3 = Station(ray.M2, st2.p * ray.p_ratio, st2.T * ray.T_ratio, st2.A, g, R)
    heat = mdot * cp * (st3.T0 - st2.T0)

    # internal nozzle
    Me = gd.isentropic_area_change(max(st3.M, 1.0 + 1e-12), par.A_n, g)
    tr = gd.t0_over_t(st3.M, g) / gd.t0_over_t(Me, g)
    ste = Station(Me, st3.p * tr ** (g / (g - 1.0)), st3.T * tr, st3.A * par.A_n, g, R)

    # internal skin friction (turbulent Eckert flat plate on both duct walls; the momentum
    # loss is applied as a force on the duct, not fed back into the 1-D flow)
    f_visc = 0.0
    L_n = getattr(par, "L_n", 20.0)
    if getattr(par, "viscous", False):
        from .aero import FlowState, eckert_shear
        seg = L_n / 4.0
        for k, s in enumerate((st1, st2, st3, ste)):
            f_visc += 2.0 * seg * eckert_shear(FlowState(s.M, s.p, s.T), (k + 0.5) * seg,
                                                par.T_wall, g, R)

    # momentum theorem
    d_e = np.array([math.cos(psi_exit), math.sin(psi_exit)])
    fa = (mdot * u_a + (pa - p_inf) * A_a) * d_r
    fe = -((mdot + mf) * ste.u + (ste.p - p_inf) * ste.A - f_visc) * d_e
    r_a = 0.5 * (lip + top)
    r_e = np.asarray(r_exit, float)
    cg = np.asarray(cg, float)

    def mom(r, f):
        return (r[1] - cg[1]) * f[0] - (r[0] - cg[0]) * f[1]

    Fx, Fz = fa[0] + fe[0], fa[1] + fe[1]
    return EngineResult(
        mdot=mdot, mdot_fuel=mf,
        stations={"inf": inf, "a": st_a, "1": st1, "2": st2, "3": st3, "e": ste},
        heat=heat, heat_requested=q_req, choked=ray.choked, spill=spill,
        Fx=Fx, Fz=Fz, M_cg=mom(r_a, fa) + mom(r_e, fe), thrust_axial=-Fx,
        r_a=tuple(r_a), r_e=tuple(r_e), F_a=tuple(fa), F_e=tuple(fe), friction=f_visc)


def entrance_top(nose, ramp_end, lip):
    """Point of the ramp where the entrance plane (through the lip, normal to the ramp) meets it."""
    nose = np.asarray(nose, float)
    d = np.asarray(ramp_end, float) - nose
    d /= np.hypot(*d)
    rel = np.asarray(lip, float) - nose
    return nose + (rel @ d) * d

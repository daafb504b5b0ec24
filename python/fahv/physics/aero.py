"""Panel aerodynamics: shock-expansion pressures, piston theory, Eckert skin friction.

A surface is a chain of straight segments, each with a direction angle psi (rad, from the
body x axis, positive trailing edge up) and a side ("upper": flow above the surface,
"lower": flow below).  With the freestream at angle of attack alpha, the compressive
turn of the first segment is theta = psi - alpha (upper) or alpha - psi (lower); further
segments turn the flow isentropically (Prandtl-Meyer) by the change of psi
(shock-expansion theory).

Forces are per foot of span, in body axes (Fx aft, Fz up), on the vehicle.  Moments are
nose-up positive about the c.g.: M = (z - z_cg) Fx - (x - x_cg) Fz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import gasdynamics as gd


@dataclass
class FlowState:
    M: float
    p: float      # lbf/ft^2
    T: float      # degR

    def a(self, g=gd.GAMMA, R=gd.R_AIR):
        return math.sqrt(g * R * self.T)


def turned(state: FlowState, theta: float, g: float, shock: bool = True) -> FlowState:
    """State after a compressive turn theta (>0: shock, or isentropic if not ``shock``),
    or an expansion (theta < 0)."""
    if abs(theta) < 1e-14:
        return state
    t = gd.turn_flow(state.M, theta, g, isentropic=not shock)
    return FlowState(t.M2, state.p * t.p_ratio, state.T * t.T_ratio)


def piston_pressure(p: float, a: float, vn: float, g: float, order: int = 1) -> float:
    """Local piston theory: p (1 + g r + g(g+1)/4 r^2 + g(g+1)/12 r^3), r = vn/a,
    vn = normal velocity of the surface into the fluid."""
    r = vn / a
    f = 1.0 + g * r
    if order >= 2:
        f += g * (g + 1.0) / 4.0 * r * r
    if order >= 3:
        f += g * (g + 1.0) / 12.0 * r ** 3
    return p * f


def sutherland_mu(T: float) -> float:
    """Viscosity of air, slug/(ft s), T in degR."""
    return 2.270e-8 * T ** 1.5 / (T + 198.6)


def eckert_shear(st: FlowState, x_run: float, T_wall: float, g: float, R: float) -> float:
    """Turbulent flat-plate wall shear (lbf/ft^2) by Eckert's reference temperature."""
    if x_run <= 0.0:
        return 0.0
    Ts = st.T * (1.0 + 0.032 * st.M ** 2 + 0.58 * (T_wall / st.T - 1.0))
    rho_s = st.p / (R * Ts)
    u = st.M * math.sqrt(g * R * st.T)
    Re = rho_s * u * x_run / sutherland_mu(Ts)
    cf = 0.0592 / Re ** 0.2
    return 0.5 * rho_s * u * u * cf


@dataclass
class SegmentLoads:
    """Per-segment results of one surface (arrays of equal length)."""
    xm: np.ndarray        # midpoint x
    zm: np.ndarray        # midpoint z
    p: np.ndarray         # pressure incl. piston correction
    Fx: np.ndarray
    Fz: np.ndarray


def surface_loads(pts: np.ndarray, side: str, free: FlowState, alpha: float, g: float,
                  R: float, vel=None, piston_order: int = 1, viscous: bool = True,
                  T_wall: float = 1500.0, pressures=None, a_local=None,
                  x_run0: float = 0.0) -> SegmentLoads:
    """Loads on a chain of segments through the points pts (n+1, 2), flow from pts[0].

    vel: callable (x, z) -> (vx, vz) surface velocity for piston theory (or None).
    pressures: optional array of imposed steady pressures per segment (then no
    shock-expansion solve; a_local gives the sound speed for piston theory and friction
    is skipped).
    """
    pts = np.asarray(pts, dtype=float)
    d = np.diff(pts, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 1], d[:, 0])
    n = len(ds)
    sgn = 1.0 if side == "upper" else -1.0
    # outward normal (into the fluid): upper (-sin, cos), lower (sin, -cos)
    nx, nz = -sgn * np.sin(psi), sgn * np.cos(psi)
    mid = 0.5 * (pts[1:] + pts[:-1])
    p_out = np.empty(n)
    Fx = np.empty(n)
    Fz = np.empty(n)
    st = free
    prev_psi = alpha   # direction of the freestream
    x_run = x_run0
    for k in range(n):
        if pressures is None:
            theta = sgn * (psi[k] - prev_psi)
            st = turned(st, theta, g, shock=(k == 0))
            prev_psi = psi[k]
            p_k, a_k = st.p, st.a(g, R)
        else:
            p_k, a_k = pressures[k], a_local
        if vel is not None:
            vx, vz = vel(mid[k, 0], mid[k, 1])
            vn = vx * nx[k] + vz * nz[k]
            p_k = piston_pressure(p_k, a_k, vn, g, piston_order)
        p_out[k] = p_k
        dp = (p_k - free.p) * ds[k]
        fx, fz = -dp * nx[k], -dp * nz[k]
        if viscous and pressures is None:
            x_run += 0.5 * ds[k]
            tau = eckert_shear(st, x_run, T_wall, g, R) * ds[k]
            x_run += 0.5 * ds[k]
            fx += tau * math.cos(psi[k])
            fz += tau * math.sin(psi[k])
        Fx[k] = fx
        Fz[k] = fz
    return SegmentLoads(mid[:, 0], mid[:, 1], p_out, Fx, Fz)


def flat_plate(free: FlowState, alpha: float, psi: float, chord: float, g: float, R: float,
               vn_up: float = 0.0, piston_order: int = 1, viscous: bool = True,
               T_wall: float = 1500.0):
    """Two-face flat plate of direction psi in the freestream: returns (Fx, Fz, p_low, p_up).

    vn_up: upward normal velocity of the plate (piston theory: raises the upper-face
    pressure, lowers the lower-face pressure)."""
    th = alpha - psi                       # compressive turn of the lower face
    low = turned(free, th, g, shock=True)
    up = turned(free, -th, g, shock=True)
    c = math.cos(psi)
    p_low = piston_pressure(low.p, low.a(g, R), -vn_up * c, g, piston_order)
    p_up = piston_pressure(up.p, up.a(g, R), vn_up * c, g, piston_order)
    dp = (p_low - p_up) * chord
    Fx, Fz = -dp * math.sin(psi), dp * math.cos(psi)
    if viscous:
        tau = (eckert_shear(low, chord / 2, T_wall, g, R) + eckert_shear(up, chord / 2, T_wall, g, R)) * chord
        Fx += tau * math.cos(psi)
        Fz += tau * math.sin(psi)
    return Fx, Fz, p_low, p_up


def chavez_schmidt_pressure(s_over_L: np.ndarray, p_e: float, p_inf: float) -> np.ndarray:
    """Aftbody pressure law p(s) = p_e / (1 + (s/L_a)(p_e/p_inf - 1))."""
    return p_e / (1.0 + np.asarray(s_over_L) * (p_e / p_inf - 1.0))

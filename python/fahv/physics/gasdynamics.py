"""Calorically perfect gas dynamics and the US-1976 standard atmosphere.

All functions work on scalars (floats).  Angles are in radians unless a name ends in
``_deg``.  Units for the atmosphere are English (ft, slug, lbf, degR), the units of the
rest of fahv.physics.

Relations are the textbook ones (NACA 1135; Anderson, *Modern Compressible Flow*):
oblique shock (theta-beta-M, weak branch), Prandtl-Meyer function and its inverse,
isentropic ratios and the area-Mach relation, Rayleigh flow (constant-area heat addition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

GAMMA = 1.4
R_AIR = 287.05287 / 0.3048 ** 2 / 1.8   # = 1716.56 ft lbf/(slug degR), the US-1976 value
CP_AIR = GAMMA * R_AIR / (GAMMA - 1.0)   # 6007.7 ft lbf/(slug degR)


class GasDynamicsError(ValueError):
    """Raised for a flow state that has no solution (detached shock, subsonic input...)."""


# --------------------------------------------------------------------------- isentropic

def t0_over_t(M: float, g: float = GAMMA) -> float:
    return 1.0 + 0.5 * (g - 1.0) * M * M


def p0_over_p(M: float, g: float = GAMMA) -> float:
    return t0_over_t(M, g) ** (g / (g - 1.0))


def rho0_over_rho(M: float, g: float = GAMMA) -> float:
    return t0_over_t(M, g) ** (1.0 / (g - 1.0))


def area_ratio(M: float, g: float = GAMMA) -> float:
    """A/A* of isentropic flow at Mach M."""
    e = (g + 1.0) / (2.0 * (g - 1.0))
    return (1.0 / M) * ((2.0 / (g + 1.0)) * t0_over_t(M, g)) ** e


def mach_from_area_ratio(ratio: float, supersonic: bool = True, g: float = GAMMA) -> float:
    """Invert A/A* = ratio (>= 1) on the chosen branch (bisection on log M)."""
    if ratio < 1.0 - 1e-12:
        raise GasDynamicsError(f"A/A* = {ratio} < 1 has no isentropic solution")
    if ratio <= 1.0:
        return 1.0
    if supersonic:
        lo, hi = 1.0, 2.0
        while area_ratio(hi, g) < ratio:
            hi *= 2.0
            if hi > 1e4:
                raise GasDynamicsError("area ratio too large")
    else:
        lo, hi = 1e-8, 1.0
    for _ in range(200):
        mid = math.sqrt(lo * hi) if lo > 0 else 0.5 * (lo + hi)
        f = area_ratio(mid, g) - ratio
        # area_ratio decreases with M on the subsonic branch, increases on the supersonic one
        if (f > 0) == supersonic:
            hi = mid
        else:
            lo = mid
        if hi / lo - 1.0 < 1e-14:
            break
    return 0.5 * (lo + hi)


def isentropic_area_change(M1: float, A2_over_A1: float, g: float = GAMMA) -> float:
    """Mach number after an isentropic (supersonic-branch) area change A2/A1.

    Raises GasDynamicsError if the contraction would need A2 < A* (the duct would choke).
    """
    ratio = area_ratio(M1, g) * A2_over_A1
    if ratio < 1.0:
        raise GasDynamicsError("isentropic contraction below the sonic area: duct unstarts")
    return mach_from_area_ratio(ratio, supersonic=M1 > 1.0, g=g)


# --------------------------------------------------------------------------- oblique shock

def theta_from_beta(M1: float, beta: float, g: float = GAMMA) -> float:
    """Flow turning angle theta for shock angle beta (theta-beta-M relation)."""
    s = math.sin(beta)
    num = 2.0 / math.tan(beta) * (M1 * M1 * s * s - 1.0)
    den = M1 * M1 * (g + math.cos(2.0 * beta)) + 2.0
    return math.atan(num / den)


def _beta_max(M1: float, g: float) -> float:
    """Shock angle of the maximum turning angle (closed form, Anderson eq. 4.17 equivalent)."""
    m2 = M1 * M1
    a = (g + 1.0) / 4.0 * m2 - 1.0
    b = (g + 1.0) * ((g + 1.0) / 16.0 * m2 * m2 + 0.5 * (g - 1.0) * m2 + 1.0)
    sin2 = (a + math.sqrt(b)) / (g * m2)
    return math.asin(math.sqrt(min(1.0, sin2)))


def max_turn_angle(M1: float, g: float = GAMMA) -> float:
    return theta_from_beta(M1, _beta_max(M1, g), g)


@dataclass(frozen=True)
class ShockState:
    beta: float      # shock angle from the upstream flow [rad]
    p_ratio: float   # p2/p1
    rho_ratio: float
    T_ratio: float
    M2: float
    p0_ratio: float  # total-pressure recovery p02/p01


def normal_shock(M1: float, g: float = GAMMA) -> ShockState:
    return oblique_shock_from_beta(M1, math.pi / 2.0, g)


def oblique_shock_from_beta(M1: float, beta: float, g: float = GAMMA) -> ShockState:
    Mn1 = M1 * math.sin(beta)
    if Mn1 < 1.0:
        raise GasDynamicsError("normal Mach number < 1: no shock")
    mn2 = Mn1 * Mn1
    pr = 1.0 + 2.0 * g / (g + 1.0) * (mn2 - 1.0)
    rr = (g + 1.0) * mn2 / ((g - 1.0) * mn2 + 2.0)
    tr = pr / rr
    Mn2 = math.sqrt((1.0 + 0.5 * (g - 1.0) * mn2) / (g * mn2 - 0.5 * (g - 1.0)))
    theta = theta_from_beta(M1, beta, g) if beta < math.pi / 2.0 else 0.0
    M2 = Mn2 / math.sin(beta - theta)
    p0r = pr * (p0_over_p(M2, g) / p0_over_p(M1, g))
    return ShockState(beta, pr, rr, tr, M2, p0r)


def shock_angle(M1: float, theta: float, g: float = GAMMA, tol: float = 1e-13) -> float:
    """Weak-branch shock angle beta for a compressive turn theta >= 0.

    Safeguarded Newton on f(beta) = theta(beta) - theta over the bracket
    [mu, beta_max] (mu = Mach angle), where f is monotone increasing.
    """
    if M1 <= 1.0:
        raise GasDynamicsError("oblique shock needs a supersonic upstream Mach number")
    mu = math.asin(1.0 / M1)
    if theta <= 0.0:
        return mu
    bmax = _beta_max(M1, g)
    if theta > theta_from_beta(M1, bmax, g):
        raise GasDynamicsError(
            f"turn {math.degrees(theta):.3f} deg exceeds the maximum "
            f"{math.degrees(theta_from_beta(M1, bmax, g)):.3f} deg at M={M1:.3f}: detached shock")
    lo, hi = mu, bmax
    b = min(max(mu + 1.2 * theta, mu + 1e-9), bmax)   # hypersonic-ish start
    h = 1e-7
    for _ in range(100):
        f = theta_from_beta(M1, b, g) - theta
        if f > 0:
            hi = b
        else:
            lo = b
        if abs(f) < tol or hi - lo < 1e-15:
            break
        df = (theta_from_beta(M1, b + h, g) - theta_from_beta(M1, b - h, g)) / (2 * h)
        bn = b - f / df if df > 0 else 0.5 * (lo + hi)
        if not (lo < bn < hi):
            bn = 0.5 * (lo + hi)
        b = bn
    return b


def oblique_shock(M1: float, theta: float, g: float = GAMMA) -> ShockState:
    """Weak oblique shock for a compressive flow turn theta (rad)."""
    return oblique_shock_from_beta(M1, shock_angle(M1, theta, g), g) if theta > 0 else \
        ShockState(math.asin(1.0 / M1), 1.0, 1.0, 1.0, M1, 1.0)


# --------------------------------------------------------------------------- Prandtl-Meyer

def prandtl_meyer(M: float, g: float = GAMMA) -> float:
    """Prandtl-Meyer function nu(M) in rad (M >= 1)."""
    if M < 1.0:
        raise GasDynamicsError("Prandtl-Meyer function needs M >= 1")
    k = math.sqrt((g + 1.0) / (g - 1.0))
    s = math.sqrt(M * M - 1.0)
    return k * math.atan(s / k) - math.atan(s)


def nu_max(g: float = GAMMA) -> float:
    return 0.5 * math.pi * (math.sqrt((g + 1.0) / (g - 1.0)) - 1.0)


def inverse_prandtl_meyer(nu: float, g: float = GAMMA, tol: float = 1e-13) -> float:
    """Mach number M with nu(M) = nu (safeguarded Newton on M, bracket [1, Mhi])."""
    if nu < 0.0:
        raise GasDynamicsError("nu < 0: compression beyond sonic conditions")
    if nu == 0.0:
        return 1.0
    if nu >= nu_max(g):
        raise GasDynamicsError("nu beyond nu_max: expansion to vacuum")
    lo, hi = 1.0, 2.0
    while prandtl_meyer(hi, g) < nu:
        lo, hi = hi, 2.0 * hi
        if hi > 1e7:
            raise GasDynamicsError("inverse Prandtl-Meyer did not bracket")
    M = 0.5 * (lo + hi)
    for _ in range(200):
        f = prandtl_meyer(M, g) - nu
        if f > 0:
            hi = M
        else:
            lo = M
        if abs(f) < tol:
            break
        # dnu/dM = sqrt(M^2-1) / (M (1 + (g-1)/2 M^2))
        d = math.sqrt(max(M * M - 1.0, 1e-300)) / (M * t0_over_t(M, g))
        Mn = M - f / d if d > 0 else 0.5 * (lo + hi)
        if not (lo < Mn < hi):
            Mn = 0.5 * (lo + hi)
        if abs(Mn - M) < 1e-15 * M:
            M = Mn
            break
        M = Mn
    return M


@dataclass(frozen=True)
class TurnState:
    """Flow state after a turn (shock or isentropic) relative to the upstream state."""
    M2: float
    p_ratio: float
    T_ratio: float
    rho_ratio: float
    p0_ratio: float
    kind: str           # "shock", "expansion", "isentropic-compression", "none"


def expansion(M1: float, dtheta: float, g: float = GAMMA) -> TurnState:
    """Isentropic (Prandtl-Meyer) turn: dtheta > 0 expands, dtheta < 0 compresses."""
    nu2 = prandtl_meyer(M1, g) + dtheta
    M2 = inverse_prandtl_meyer(nu2, g)
    tr = t0_over_t(M1, g) / t0_over_t(M2, g)
    pr = tr ** (g / (g - 1.0))
    kind = "expansion" if dtheta > 0 else ("isentropic-compression" if dtheta < 0 else "none")
    return TurnState(M2, pr, tr, pr / tr, 1.0, kind)


def turn_flow(M1: float, theta: float, g: float = GAMMA, isentropic: bool = False) -> TurnState:
    """Turn a supersonic stream by theta (rad): theta > 0 compressive (oblique shock,
    or isentropic Prandtl-Meyer compression if ``isentropic``), theta < 0 expansive."""
    if theta > 0.0 and not isentropic:
        s = oblique_shock(M1, theta, g)
        return TurnState(s.M2, s.p_ratio, s.T_ratio, s.rho_ratio, s.p0_ratio, "shock")
    return expansion(M1, -theta, g)


# --------------------------------------------------------------------------- Rayleigh flow

def rayleigh_t0_ratio(M: float, g: float = GAMMA) -> float:
    """T0/T0* of Rayleigh flow."""
    m2 = M * M
    return (g + 1.0) * m2 * (2.0 + (g - 1.0) * m2) / (1.0 + g * m2) ** 2


def rayleigh_p_ratio(M: float, g: float = GAMMA) -> float:
    """p/p* of Rayleigh flow."""
    return (1.0 + g) / (1.0 + g * M * M)


def rayleigh_t_ratio(M: float, g: float = GAMMA) -> float:
    """T/T* of Rayleigh flow."""
    return (M * rayleigh_p_ratio(M, g)) ** 2


def rayleigh_mach_supersonic(t0_ratio: float, g: float = GAMMA) -> float:
    """Supersonic-branch Mach number with T0/T0* = t0_ratio, in ((g^2-1)/g^2, 1]."""
    lim = (g * g - 1.0) / (g * g)
    if t0_ratio > 1.0:
        raise GasDynamicsError("T0/T0* > 1: thermally choked")
    if t0_ratio <= lim:
        raise GasDynamicsError("T0/T0* below the M->infinity limit")
    lo, hi = 1.0, 2.0
    while rayleigh_t0_ratio(hi, g) > t0_ratio:   # decreasing on M > 1
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if rayleigh_t0_ratio(mid, g) > t0_ratio:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-14 * hi:
            break
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class RayleighResult:
    M2: float
    p_ratio: float     # p2/p1
    T_ratio: float     # T2/T1
    T0_ratio: float    # T02/T01 actually achieved
    choked: bool       # True if the requested heat would exceed the choking limit
    q_fraction: float  # fraction of the requested heat that was added (1 unless choked)


def rayleigh_heat_addition(M1: float, T0_ratio: float, g: float = GAMMA,
                           clip: bool = True) -> RayleighResult:
    """Supersonic constant-area heat addition raising T0 by the factor T0_ratio (>= 1).

    If the requested T0 rise exceeds the thermal-choking limit, ``clip`` adds only the
    heat that brings the exit to M = 1 and reports ``choked=True``; otherwise raises.
    """
    if M1 <= 1.0:
        raise GasDynamicsError("supersonic combustor entry required")
    t0s1 = rayleigh_t0_ratio(M1, g)
    target = t0s1 * T0_ratio
    choked = target > 1.0
    if choked:
        if not clip:
            raise GasDynamicsError("combustor thermally chokes")
        M2 = 1.0
        achieved = 1.0 / t0s1
    else:
        M2 = rayleigh_mach_supersonic(target, g) if target < 1.0 else 1.0
        achieved = T0_ratio
    pr = rayleigh_p_ratio(M2, g) / rayleigh_p_ratio(M1, g)
    tr = rayleigh_t_ratio(M2, g) / rayleigh_t_ratio(M1, g)
    qfrac = 1.0 if T0_ratio <= 1.0 else (achieved - 1.0) / (T0_ratio - 1.0)
    return RayleighResult(M2, pr, tr, achieved, choked, qfrac)


# --------------------------------------------------------------------------- atmosphere

_FT = 0.3048
_R_EARTH = 6356766.0     # m, US-1976 effective radius for geopotential altitude
_G0 = 9.80665
_R_SI = 287.05287        # J/(kg K)
# (base geopotential altitude m, base temperature K, lapse rate K/m)
_LAYERS = [
    (0.0, 288.15, -0.0065),
    (11000.0, 216.65, 0.0),
    (20000.0, 216.65, 0.001),
    (32000.0, 228.65, 0.0028),
    (47000.0, 270.65, 0.0),
    (51000.0, 270.65, -0.0028),
    (71000.0, 214.65, -0.002),
    (84852.0, 186.946, 0.0),
]


def _layer_base_pressures():
    p = [101325.0]
    for i in range(len(_LAYERS) - 1):
        hb, Tb, L = _LAYERS[i]
        h1 = _LAYERS[i + 1][0]
        if L == 0.0:
            p.append(p[-1] * math.exp(-_G0 * (h1 - hb) / (_R_SI * Tb)))
        else:
            p.append(p[-1] * (Tb / (Tb + L * (h1 - hb))) ** (_G0 / (_R_SI * L)))
    return p


_PB = _layer_base_pressures()


@dataclass(frozen=True)
class AtmosphereState:
    T: float    # degR
    p: float    # lbf/ft^2
    rho: float  # slug/ft^3
    a: float    # ft/s


def _pressure_ratio(dH: float, Tb: float, T: float, L: float) -> float:
    """p / p_base at dH above the base of a layer with base temperature Tb and lapse rate L."""
    if L == 0.0:  # isothermal layer
        return math.exp(-_G0 * dH / (_R_SI * Tb))
    return (Tb / T) ** (_G0 / (_R_SI * L))


def atmosphere_si(h_m: float):
    """US-1976 (T [K], p [Pa], rho [kg/m^3], a [m/s]) at geometric altitude h_m (0-86 km)."""
    if not (-500.0 <= h_m <= 86000.0):
        raise GasDynamicsError("altitude outside the US-1976 lower atmosphere (0-86 km)")
    H = _R_EARTH * h_m / (_R_EARTH + h_m)
    i = len(_LAYERS) - 1
    while i > 0 and _LAYERS[i][0] > H:
        i -= 1
    hb, Tb, L = _LAYERS[i]
    T = Tb + L * (H - hb)
    p = _PB[i] * _pressure_ratio(H - hb, Tb, T, L)
    rho = p / (_R_SI * T)
    a = math.sqrt(GAMMA * _R_SI * T)
    return T, p, rho, a


def atmosphere(h_ft: float) -> AtmosphereState:
    """US-1976 standard atmosphere at geometric altitude h_ft, English units."""
    T, p, rho, a = atmosphere_si(h_ft * _FT)
    return AtmosphereState(T * 1.8, p / 47.880259, rho / 515.378818, a / _FT)

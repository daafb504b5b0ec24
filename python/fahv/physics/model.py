"""The assembled first-principles ("truth") model of the flexible vehicle.

``TruthModel.evaluate(V, h, alpha, Q, phi, de, dc, eta, eta_dot)`` returns lift, drag,
thrust, pitching moment and the generalized elastic forces N_1..N_3, per foot of span.

Decomposition (any split of the total force is exact as long as T acts along the body
axis and L, D take the rest):
* T = axial (-x) component of the internal engine force plus the aftbody (external
  nozzle) pressure force: everything that depends on the exhaust;
* L, D = components normal / parallel to the freestream of all other forces (and of the
  engine's and aftbody's z components);
* M = total nose-up moment about the c.g. (including the engine's);
* N_i = sum over all load elements of the normal load times phi_i at its position.

Elastic deformation w(x) = sum phi_i(x) eta_i moves every outline point vertically, which
changes the ramp angle (shock, capture, inlet state), the cowl lip, the aftbody angle,
duct directions and the control-surface incidences (by the local beam slope);
eta_dot and the pitch rate Q enter through first-order local piston theory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import gasdynamics as gd
from .aero import FlowState, chavez_schmidt_pressure, flat_plate, surface_loads
from .engine import entrance_top, scramjet
from .geometry import Vehicle, load_vehicle
from .structure import generalized_forces


@dataclass
class Evaluation:
    L: float
    D: float
    T: float
    M: float
    N: np.ndarray
    qbar: float
    mach: float
    Fx: float                 # total body-axis forces (aft, up)
    Fz: float
    engine: object
    surfaces: dict            # name -> SegmentLoads
    plates: dict              # name -> (x, z, Fx, Fz)


@dataclass
class _Motion:
    """The elastic deflection and the local velocity of the state being evaluated."""

    v: Vehicle
    Q: float
    eta: np.ndarray
    eta_dot: np.ndarray

    def w(self, x):
        """Deflection w(x) = sum phi_i(x) eta_i."""
        return self.eta @ self.v.modes.phi(x)

    def wp(self, x):
        """Beam slope w'(x)."""
        return self.eta @ self.v.modes.dphi(x)

    def wdot(self, x):
        return self.eta_dot @ self.v.modes.phi(x)

    def vel(self, x, z):
        """Velocity (x, z) of the point (x, z) from the pitch rate and the elastic motion."""
        v = self.v
        return self.Q * (z - v.z_cg), -self.Q * (x - v.x_cg) + float(self.wdot([x])[0])

    def deform(self, xs, zs):
        """The outline points (xs, zs) moved by the deflection."""
        xs = np.asarray(xs, float)
        return np.column_stack([xs, np.asarray(zs, float) + self.w(xs)])


@dataclass
class _EngineGeometry:
    """The deformed points of the inlet and nozzle that the scramjet model needs."""

    nose: np.ndarray
    ramp_end: np.ndarray
    lip: np.ndarray
    r_exit: np.ndarray
    top: np.ndarray           # top of the entrance plane


class TruthModel:
    def __init__(self, vehicle: Vehicle | None = None):
        self.v = vehicle if vehicle is not None else load_vehicle()

    # ------------------------------------------------------------------ helpers
    def deflection(self, x, eta):
        return np.asarray(eta, float) @ self.v.modes.phi(x)

    def slope(self, x, eta):
        return np.asarray(eta, float) @ self.v.modes.dphi(x)

    def evaluate(self, V, h, alpha, Q=0.0, phi=0.0, de=0.0, dc=0.0,
                 eta=(0.0, 0.0, 0.0), eta_dot=(0.0, 0.0, 0.0)) -> Evaluation:
        v = self.v
        motion = _Motion(v, Q, np.asarray(eta, float), np.asarray(eta_dot, float))
        atm = gd.atmosphere(h)
        M_inf = V / atm.a
        qbar = 0.5 * atm.rho * V * V
        free = FlowState(M_inf, atm.p, atm.T)
        kw = dict(g=v.gamma, R=v.R, vel=motion.vel, piston_order=v.piston_order, viscous=v.viscous,
                  T_wall=v.T_wall)

        geo = self._engine_geometry(motion)
        surfaces = self._forward_surfaces(motion, geo, free, alpha, kw)
        eng = scramjet(V, M_inf, atm.p, atm.T, alpha, phi, geo.nose, geo.ramp_end, geo.lip,
                       float(motion.wp([v.x_exit])[0]), geo.r_exit, np.array([v.x_cg, v.z_cg]), v,
                       psi_inlet=float(motion.wp([v.x_inlet])[0]))
        surfaces["aftbody"] = self._aftbody(motion, eng, atm, free, alpha, kw)
        plates = self._control_surfaces(motion, free, alpha, de, dc)

        Fx, Fz, Mc, N = self._totals(surfaces, plates, eng)
        T = -(eng.Fx + surfaces["aftbody"].Fx.sum())
        ax, az = Fx + T, Fz            # non-thrust force (T acts along -x)
        ca, sa = math.cos(alpha), math.sin(alpha)
        D = ax * ca + az * sa
        L = -ax * sa + az * ca
        return Evaluation(L=L, D=D, T=T, M=Mc, N=N, qbar=qbar, mach=M_inf, Fx=Fx, Fz=Fz,
                          engine=eng, surfaces=surfaces, plates=plates)

    # ------------------------------------------------------------------ pieces of evaluate
    def _engine_geometry(self, m: _Motion) -> _EngineGeometry:
        v = self.v
        nose = m.deform([0.0], [0.0])[0]
        ramp_end = m.deform([v.x_inlet], [v.z_b])[0]
        lip = m.deform([v.x_lip], [v.z_lip])[0]
        z_mid = 0.5 * (v.z_b + v.z_cowl)
        r_exit = m.deform([v.x_exit], [z_mid])[0]
        return _EngineGeometry(nose, ramp_end, lip, r_exit, entrance_top(nose, ramp_end, lip))

    def _forward_surfaces(self, m: _Motion, geo: _EngineGeometry, free, alpha, kw) -> dict:
        """Loads on the upper surface, the lower forebody and the cowl's outer side."""
        v, n = self.v, self.v.n_seg
        surfaces = {}
        # upper surface, nose -> tail
        xu = np.linspace(0.0, v.L, n + 1)
        surfaces["upper"] = surface_loads(m.deform(xu, v.z_upper(xu)), "upper", free, alpha, **kw)
        # lower forebody, nose -> entrance plane (the rest of the ramp is inside the duct)
        xl = np.linspace(0.0, geo.top[0], n + 1)
        surfaces["forebody"] = surface_loads(m.deform(xl, -xl * math.tan(v.tau1l)), "lower",
                                             free, alpha, **kw)
        # cowl outer surface (lower side), lip -> exit, in the undisturbed stream
        xc = np.linspace(v.x_lip, v.x_exit, 4)
        surfaces["cowl"] = surface_loads(m.deform(xc, np.full(4, v.z_cowl)), "lower", free, alpha,
                                         x_run0=v.x_lip, **kw)
        return surfaces

    def _aftbody(self, m: _Motion, eng, atm, free, alpha, kw):
        """The aftbody (external nozzle): Chavez-Schmidt decay from the exit pressure to
        p_inf at the tail."""
        v = self.v
        ste = eng.stations["e"]
        xa = np.linspace(v.x_exit, v.L, v.n_seg + 1)
        pa = m.deform(xa, v.z_lower(xa))
        s_mid = (0.5 * (xa[1:] + xa[:-1]) - v.x_exit) / v.L_a
        p_aft = chavez_schmidt_pressure(s_mid, ste.p, atm.p)
        return surface_loads(pa, "lower", free, alpha, pressures=p_aft,
                             a_local=math.sqrt(v.gamma * v.R * ste.T), **kw)

    def _control_surfaces(self, m: _Motion, free, alpha, de, dc) -> dict:
        """Elevator and canard as flat plates: name -> (x, z, Fx, Fz)."""
        v = self.v
        plates = {}
        for name, xp, zp, c, dlt in (("elevator", v.x_elev, v.z_elev, v.c_elev, de),
                                     ("canard", v.x_canard, v.z_canard, v.c_canard, dc)):
            if c <= 0.0:
                continue
            psi = -dlt + float(m.wp([xp])[0])
            vz = m.vel(xp, zp)[1]
            fx, fz, _, _ = flat_plate(free, alpha, psi, c, v.gamma, v.R, vn_up=vz,
                                      piston_order=v.piston_order, viscous=v.viscous,
                                      T_wall=v.T_wall)
            plates[name] = (xp, zp + float(m.w([xp])[0]), fx, fz)
        return plates

    def _totals(self, surfaces: dict, plates: dict, eng):
        """Body-axis force (Fx, Fz), moment about the c.g. and generalized forces N of all loads."""
        v = self.v

        def mom(x, z, fx, fz):
            return (z - v.z_cg) * fx - (x - v.x_cg) * fz

        Fx = Fz = Mc = 0.0
        xs_load, fz_load = [], []
        for s in surfaces.values():
            Fx += s.Fx.sum()
            Fz += s.Fz.sum()
            Mc += np.sum(mom(s.xm, s.zm, s.Fx, s.Fz))
            xs_load.append(s.xm)
            fz_load.append(s.Fz)
        point = []
        for (xp, zp, fx, fz) in plates.values():
            Fx += fx
            Fz += fz
            Mc += mom(xp, zp, fx, fz)
            point.append((xp, fz))
        Fx += eng.Fx
        Fz += eng.Fz
        Mc += eng.M_cg
        point.append((eng.r_a[0], eng.F_a[1]))
        point.append((eng.r_e[0], eng.F_e[1]))
        N = generalized_forces(v.modes, np.concatenate(xs_load), np.concatenate(fz_load), point)
        return Fx, Fz, Mc, N

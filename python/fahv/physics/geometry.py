"""2-D geometry, mass and structural data of the vehicle, read from a TOML vehicle file.

Nose at the origin, x aft along the body axis, z up, per foot of span.  The outline is
the one of Wang et al. (2014) Fig. 1 (docs/physics-model.md §1, Geometry):

* upper surface: straight, z = x tan(tau1u), 0 <= x <= L;
* lower forebody (compression ramp): z = -x tan(tau1l), 0 <= x <= L_f;
* engine: body side flat at z_b = -L_f tan(tau1l) for L_f <= x <= L_f + L_n, cowl h_i below;
* aftbody lower surface (external nozzle): straight from (L_f + L_n, z_b) to the tail.

Every number comes from the vehicle file with a provenance tag; derived quantities (cowl-lip
position, c.g., thrust-line offset, aftbody closure angle) are computed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._toml import tomllib
from . import gasdynamics as gd
from .structure import BeamModes, MassModel, vehicle_modes

DEFAULT_FILE = Path(__file__).resolve().parents[1] / "vehicles" / "bolender-physics.toml"
TAGS = ("read", "recalled", "inferred", "chosen")


def load_vehicle_file(path=None) -> dict:
    """Load the TOML file and check that every parameter carries value/units/tag/source."""
    path = Path(path) if path is not None else DEFAULT_FILE
    with open(path, "rb") as f:
        data = tomllib.load(f)
    for sec, table in data.items():
        if not isinstance(table, dict):
            continue
        for key, entry in table.items():
            if not (isinstance(entry, dict) and {"value", "units", "tag", "source"} <= set(entry)):
                raise ValueError(f"[{sec}].{key}: every parameter needs value, units, tag, source")
            if entry["tag"] not in TAGS:
                raise ValueError(f"[{sec}].{key}: unknown tag {entry['tag']!r}")
    return data


def _v(data, sec, key):
    e = data[sec][key]
    v = e["value"]
    if e["units"] == "deg":
        return math.radians(v)
    return v


@dataclass
class Vehicle:
    data: dict
    # outline
    L_f: float
    L_n: float
    L_a: float
    L: float
    tau1u: float
    tau1l: float
    tau2: float
    h_i: float
    z_b: float            # body side of the engine
    z_cowl: float
    x_inlet: float        # = L_f
    x_exit: float         # = L_f + L_n
    z_tail: float
    x_lip: float
    z_lip: float
    aft_angle: float      # aftbody lower-surface angle to the x axis (rigid)
    closure_error: float  # tau2 + tau1u - aft_angle (rad)
    # mass / structure
    mass_model: MassModel
    modes: BeamModes
    mass: float
    x_cg: float
    z_cg: float
    Iyy: float
    zeta: float
    # control surfaces (pivot positions in body coordinates)
    x_elev: float
    z_elev: float
    c_elev: float
    x_canard: float
    z_canard: float
    c_canard: float
    # reference
    S: float
    cbar: float
    z_T: float            # thrust-line (engine mid-height) distance below the c.g.
    # engine / aero parameters
    gamma: float
    R: float
    H_f: float
    f_st: float
    eta_c: float
    A_d: float
    A_n: float
    T_wall: float
    viscous: bool
    piston_order: int
    n_seg: int

    # ---- rigid outline helpers -------------------------------------------------------
    def z_upper(self, x):
        return np.asarray(x) * math.tan(self.tau1u)

    def z_lower(self, x):
        """Rigid lower outline (ramp, engine body side, aftbody)."""
        x = np.asarray(x, dtype=float)
        z = np.where(x <= self.x_inlet, -x * math.tan(self.tau1l), self.z_b)
        aft = x > self.x_exit
        return np.where(aft, self.z_b + (x - self.x_exit) * math.tan(self.aft_angle), z)


def load_vehicle(path=None) -> Vehicle:
    d = load_vehicle_file(path)
    L_f, L_n, L_a = (_v(d, "geometry", k) for k in ("L_f", "L_n", "L_a"))
    tau1u, tau1l, tau2 = (_v(d, "geometry", k) for k in ("tau1u", "tau1l", "tau2"))
    h_i = _v(d, "geometry", "h_i")
    L = L_f + L_n + L_a
    z_b = -L_f * math.tan(tau1l)
    z_cowl = z_b - h_i
    x_exit = L_f + L_n
    z_tail = L * math.tan(tau1u)
    aft_angle = math.atan2(z_tail - z_b, L_a)
    closure = tau2 + tau1u - aft_angle

    # cowl lip on the design-condition forebody shock, h_i below the body side
    g = _v(d, "engine", "gamma")
    Md, ad = _v(d, "geometry", "design_mach"), _v(d, "geometry", "design_alpha")
    beta = gd.shock_angle(Md, tau1l + ad, g)
    z_lip = z_cowl
    x_lip = -z_lip / math.tan(beta - ad)

    st = d["structure"]
    mm = MassModel(L, st["m_base"]["value"], [tuple(b) for b in st["blocks"]["value"]])
    modes = vehicle_modes(mm, st["EI"]["value"], n_elem=int(st["n_elem"]["value"]))
    z_cg = _v(d, "geometry", "z_cg")
    x_cg = modes.x_cg
    z_mid = 0.5 * (z_b + z_cowl)

    return Vehicle(
        data=d, L_f=L_f, L_n=L_n, L_a=L_a, L=L, tau1u=tau1u, tau1l=tau1l, tau2=tau2, h_i=h_i,
        z_b=z_b, z_cowl=z_cowl, x_inlet=L_f, x_exit=x_exit, z_tail=z_tail,
        x_lip=x_lip, z_lip=z_lip, aft_angle=aft_angle, closure_error=closure,
        mass_model=mm, modes=modes, mass=modes.total_mass, x_cg=x_cg, z_cg=z_cg,
        Iyy=modes.I_cg, zeta=st["zeta"]["value"],
        x_elev=x_cg + _v(d, "geometry", "x_elev"), z_elev=z_cg - _v(d, "geometry", "z_elev"),
        c_elev=_v(d, "geometry", "c_elev"),
        x_canard=x_cg - _v(d, "geometry", "x_canard"), z_canard=z_cg + _v(d, "geometry", "z_canard"),
        c_canard=_v(d, "geometry", "c_canard"),
        S=_v(d, "reference", "S"), cbar=_v(d, "reference", "cbar"), z_T=z_cg - z_mid,
        gamma=g, R=_v(d, "engine", "R"), H_f=_v(d, "engine", "H_f"), f_st=_v(d, "engine", "f_st"),
        eta_c=_v(d, "engine", "eta_c"), A_d=_v(d, "engine", "A_d"), A_n=_v(d, "engine", "A_n"),
        T_wall=_v(d, "aero", "T_wall"), viscous=bool(_v(d, "aero", "viscous")),
        piston_order=int(_v(d, "aero", "piston_order")), n_seg=int(_v(d, "aero", "n_seg")),
    )

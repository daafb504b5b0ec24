#!/usr/bin/env python3
"""Fit the control-oriented curve-fit model to the fahv.physics truth model.

Samples fahv.physics (pure Python + numpy) over a fixed-seed random design in the
operating envelope around Mach 7-9, 80-95 kft, fits the curve-fit form of
python/fahv/vehicles/parker2007.toml by linear least squares (numpy.linalg.lstsq) and
writes python/fahv/vehicles/fahv-derived.toml in the same schema, plus a [fit] table.
The fitted vehicle is then evaluated by fahv itself (fahv.trim, fahv.linearize,
fahv.Plant, fahv.simulate) for the validation tables of docs/physics-model.md.

    PYTHONPATH=python python tools/fit_derived.py                        # writes the vehicle file
    PYTHONPATH=python python tools/fit_derived.py --no-fit --validate    # prints trims and poles
    PYTHONPATH=python python tools/fit_derived.py --no-fit --write-doc   # the doc's tables, figures

It needs the compiled fahv (the extension in python/fahv, or an installed wheel).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import tomllib

ROOT = Path(__file__).resolve().parents[1]
VEH_DIR = ROOT / "python" / "fahv" / "vehicles"
OUT = VEH_DIR / "fahv-derived.toml"
SEED = 20260707
N_SAMPLES = 1200
G = 32.17

# sampled envelope: name -> (min, max); angles in deg, eta in ft slug^0.5
ENVELOPE = {
    "mach": (7.0, 9.0),
    "h": (80000.0, 95000.0),
    "alpha": (-2.0, 6.0),
    "de": (-10.0, 20.0),
    # canard: the plant gangs dc = k_ec*de (k_ec = -CL_de/CL_dc, about -2 for this fit), so
    # dc must cover k_ec*de for de in about [-5, 15] deg (trim and the Cases); with the
    # earlier +-10 deg the ganged trim (dc ~ -19 deg) was an extrapolation of the fit
    "dc": (-30.0, 10.0),
    "phi": (0.05, 0.45),
    "eta1": (-1.0, 1.0),
    "eta2": (-0.3, 0.3),
    "eta3": (-0.1, 0.1),
}


def load_physics():
    """The first-principles model (fahv.physics)."""
    from fahv import physics

    return physics


# ----------------------------------------------------------------------------- sampling

def design(n=N_SAMPLES, seed=SEED, envelope=None):
    """The fit's sample points: a Latin-hypercube design over `envelope` (default ENVELOPE;
    stratified in every variable) with a fixed seed; returns (keys, points)."""
    envelope = ENVELOPE if envelope is None else envelope
    rng = np.random.default_rng(seed)
    keys = list(envelope)
    lo = np.array([envelope[k][0] for k in keys])
    hi = np.array([envelope[k][1] for k in keys])
    u = (rng.permuted(np.tile(np.arange(n), (len(keys), 1)), axis=1).T
         + rng.random((n, len(keys)))) / n
    return keys, lo + u * (hi - lo)


def sample(n=N_SAMPLES, seed=SEED):
    P = load_physics()
    model = P.TruthModel()
    keys, X = design(n, seed)
    rows = []
    n_choked = 0
    for x in X:
        s = dict(zip(keys, x))
        a = P.gasdynamics.atmosphere(s["h"]).a
        V = s["mach"] * a
        eta = np.array([s["eta1"], s["eta2"], s["eta3"]])
        e = model.evaluate(V, s["h"], math.radians(s["alpha"]), Q=0.0, phi=s["phi"],
                           de=math.radians(s["de"]), dc=math.radians(s["dc"]), eta=eta)
        n_choked += bool(e.engine.choked)
        rows.append([V, s["h"], math.radians(s["alpha"]), math.radians(s["de"]),
                     math.radians(s["dc"]), s["phi"], *eta, e.qbar, e.L, e.D, e.T, e.M,
                     *e.N])
    cols = ["V", "h", "alpha", "de", "dc", "phi", "eta1", "eta2", "eta3", "qbar",
            "L", "D", "T", "M", "N1", "N2", "N3"]
    data = {c: np.array([r[i] for r in rows]) for i, c in enumerate(cols)}
    return model, data, n_choked


# ----------------------------------------------------------------------------- fitting

def _lstsq(A, y):
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ coef
    ss = float(np.sum((y - y.mean()) ** 2))
    return coef, float(np.sqrt(np.mean(r ** 2))), (1.0 - float(r @ r) / ss) if ss > 0 else 1.0


def fit(model, d, n_choked, seed=SEED):
    v = model.v
    S, c = v.S, v.cbar
    a, de, dc, phi = d["alpha"], d["de"], d["dc"], d["phi"]
    eta = np.column_stack([d["eta1"], d["eta2"], d["eta3"]])
    q = d["qbar"]
    one = np.ones_like(a)
    res = {"fit": {}}

    cl, rms, r2 = _lstsq(np.column_stack([a, de, dc, one, eta]), d["L"] / (q * S))
    res["lift"] = dict(CL_alpha=cl[0], CL_de=cl[1], CL_dc=cl[2], CL_0=cl[3], CL_eta=list(cl[4:7]))
    res["fit"]["lift"] = (rms, r2, "C_L")

    cd, rms, r2 = _lstsq(np.column_stack([a * a, a, de * de, de, dc * dc, dc, one, eta]),
                         d["D"] / (q * S))
    res["drag"] = dict(CD_alpha2=cd[0], CD_alpha=cd[1], CD_de2=cd[2], CD_de=cd[3],
                       CD_dc2=cd[4], CD_dc=cd[5], CD_0=cd[6], CD_eta=list(cd[7:10]))
    res["fit"]["drag"] = (rms, r2, "C_D")

    # thrust: both laws; qbar law T/qbar = sum_k (CT_phi[k] phi + CT[k]) alpha^k + CT_eta.eta
    basis = np.column_stack([phi * a ** 3, phi * a ** 2, phi * a, phi,
                             a ** 3, a ** 2, a, one, eta])
    ctq, _rms_T_over_q, r2_q = _lstsq(basis, d["T"] / q)
    Tq = q * (basis @ ctq)
    ctp, rms_p, r2_p = _lstsq(basis, d["T"])
    rms_q_lbf = float(np.sqrt(np.mean((d["T"] - Tq) ** 2)))
    law = "qbar" if rms_q_lbf <= rms_p else "parker"
    ct = ctq if law == "qbar" else ctp
    res["thrust_law"] = law
    res["thrust"] = dict(CT_phi=list(ct[0:4]), CT=list(ct[4:8]), CT_eta=list(ct[8:11]))
    T_fit = Tq if law == "qbar" else basis @ ctp
    r2_T = 1.0 - float(np.sum((d["T"] - T_fit) ** 2)) / float(np.sum((d["T"] - d["T"].mean()) ** 2))
    res["fit"]["thrust"] = (rms_q_lbf if law == "qbar" else rms_p, r2_T, "T [lbf/ft]")
    res["fit_thrust_alt"] = {"qbar_rms_lbf": rms_q_lbf, "qbar_r2_T_over_q": r2_q,
                             "parker_rms_lbf": rms_p, "parker_r2": r2_p}

    # moment: C_M = (M - z_T T)/(qbar S cbar); z_T fitted jointly as an effective arm
    Am = np.column_stack([a * a, a, one, de, dc, eta])
    y = d["M"] / (q * S * c)
    cm_j, rms_j, r2_j = _lstsq(np.column_stack([Am, d["T"] / (q * S * c)]), y)
    cm_g, rms_g, _r2_g = _lstsq(Am, y - v.z_T * d["T"] / (q * S * c))
    res["z_T_geometric"] = v.z_T
    resid_g = y - v.z_T * d["T"] / (q * S * c) - Am @ cm_g
    res["moment_alt"] = {"geometric_zT_rms": rms_g, "joint_rms": rms_j,
                         "geometric_zT_r2_total": 1 - np.sum(resid_g ** 2) / np.sum((y - y.mean()) ** 2),
                         "joint_r2_total": r2_j}
    use_joint = rms_j < rms_g
    cm = cm_j if use_joint else cm_g
    res["z_T"] = float(cm_j[-1]) if use_joint else v.z_T
    res["z_T_fitted"] = use_joint
    res["moment"] = dict(CM_alpha2=cm[0], CM_alpha=cm[1], CM_0=cm[2], CM_de=cm[3],
                         CM_dc=cm[4], CM_eta=list(cm[5:8]))
    r2_m = r2_j if use_joint else res["moment_alt"]["geometric_zT_r2_total"]
    res["fit"]["moment"] = (min(rms_j, rms_g), r2_m, "C_M total (M/(qbar S cbar))")

    modes = {k: [] for k in ("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0")}
    modes["N_eta"] = []
    for i in range(3):
        cn, rms, r2 = _lstsq(np.column_stack([a * a, a, de, dc, one, eta]), d[f"N{i+1}"] / q)
        for k, val in zip(("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0"), cn[:5]):
            modes[k].append(val)
        modes["N_eta"].append(list(cn[5:8]))
        res["fit"][f"N{i+1}"] = (rms, r2, f"N_{i+1}/qbar")
    res["modes"] = modes
    res["omega"] = list(v.modes.omega)
    res["zeta"] = [v.zeta] * 3

    # exponential atmosphere fitted to US-1976 density over the sampled altitudes
    P = load_physics()
    hs_grid = np.linspace(ENVELOPE["h"][0], ENVELOPE["h"][1], 31)
    lr = np.log([P.gasdynamics.atmosphere(h).rho for h in hs_grid])
    sl, ic = np.polyfit(hs_grid - 85000.0, lr, 1)
    res["atmosphere"] = dict(rho0=math.exp(ic), h0=85000.0, hs=-1.0 / sl)
    res["mass"] = dict(m=v.mass, Iyy=v.Iyy, g=G)
    res["geometry"] = dict(S=S, cbar=c)
    res["canard"] = dict(k_ec=-res["lift"]["CL_de"] / res["lift"]["CL_dc"])
    res["envelope"] = dict(V_min=float(d["V"].min()), V_max=float(d["V"].max()),
                           h_min=float(d["h"].min()), h_max=float(d["h"].max()),
                           alpha_min=float(a.min()), alpha_max=float(a.max()))
    res["n"] = len(a)
    res["seed"] = seed
    res["n_choked"] = n_choked
    return res


def run_fit(n=N_SAMPLES, seed=SEED):
    model, data, n_choked = sample(n, seed)
    return fit(model, data, n_choked, seed)


# ----------------------------------------------------------------------------- TOML

def _fmt(x):
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(y) for y in x) + "]"
    if isinstance(x, str):
        return '"' + x.replace('"', '\\"') + '"'
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def _entry(value, units, tag, source):
    return f"{{ value = {_fmt(value)}, units = {_fmt(units)}, tag = {_fmt(tag)}, source = {_fmt(source)} }}"


def _toml_head(r) -> list[str]:
    """Header comments, name, description and thrust law."""
    L = []
    w = L.append
    w("# Curve-fit model DERIVED by fahv from its own first-principles model (fahv.physics):")
    w("# generated by tools/fit_derived.py -- do not edit by hand; re-run the script.")
    w("# Same schema as parker2007.toml.  Tags: C = computed/fitted by fahv from fahv.physics,")
    w("# V3/V/R = as in parker2007.toml, F = fahv's own choice (reason in `source`).")
    w("# Model description, chosen parameters and validation: docs/physics-model.md.")
    w("")
    w("schema = 1")
    w('name = "fahv-derived"')
    w('description = "Flexible curve fit (3 elastic modes, canard) least-squares fitted to the fahv.physics '
      'shock-expansion / scramjet / free-free-beam model."')
    alt = r["fit_thrust_alt"]
    law_reason = ("T = qbar*(sum_k (CT_phi[k]*phi + CT[k])*alpha^k + CT_eta.eta): thrust scales with "
                  f"qbar across the sampled 80-95 kft band; RMS {alt['qbar_rms_lbf']:.1f} lbf/ft vs "
                  f"{alt['parker_rms_lbf']:.1f} for the unscaled Parker law")
    w(f'thrust_law = "{r["thrust_law"]}"   # {law_reason}')
    w("")
    return L


def _toml_mass_to_moment(r, src, parker) -> list[str]:
    """[mass], [geometry], [atmosphere], [lift], [drag], [moment]."""
    L = []
    w = L.append
    m = r["mass"]
    w("[mass]")
    w("m   = " + _entry(m["m"], "slug/ft", "V3",
                        "[A] ModelParams.m, [B], [C] (the rigid vehicle's 300 slug/ft); "
                        "the fahv.physics mass distribution is built to this total"))
    w("Iyy = " + _entry(m["Iyy"], "slug ft^2/ft", "F",
                        "pitch inertia of the chosen fahv.physics mass distribution (bolender-physics.toml "
                        "[structure]: shell + two hydrogen tanks + engine, c.g. at 55 ft); the read 5e5 would "
                        "need > 45 % of the mass at the two extreme ends"))
    w("g   = " + _entry(m["g"], "ft/s^2", "V", "[C] HFVParams.m (as parker2007.toml)"))
    w("")
    w("[geometry]")
    w("S    = " + _entry(r["geometry"]["S"], "ft^2/ft", "V3", "[A], [B], [C] (reference area of the fit)"))
    w("cbar = " + _entry(r["geometry"]["cbar"], "ft", "V3", "[A], [B], [C]"))
    if r["z_T_fitted"]:
        w("z_T  = " + _entry(r["z_T"], "ft", "C",
                             src + "; effective thrust moment arm fitted jointly with C_M (geometric engine-axis "
                             f"offset {r['z_T_geometric']:.3f} ft; the exhaust's aftbody lift moment depends on phi "
                             "and is carried by z_T*T)"))
    else:
        w("z_T  = " + _entry(r["z_T"], "ft", "C",
                             "engine mid-height line below the fahv.physics c.g. (computed from bolender-physics.toml)"))
    w("")
    at = r["atmosphere"]
    w("[atmosphere]")
    atm_src = "exponential fit of US-1976 density over 80-95 kft (tools/fit_derived.py)"
    w("rho0 = " + _entry(at["rho0"], "slug/ft^3", "C", atm_src))
    w("h0   = " + _entry(at["h0"], "ft", "C", "reference altitude of the exponential fit"))
    w("hs   = " + _entry(at["hs"], "ft", "C", atm_src))
    units = {"CL_alpha": "1/rad", "CL_de": "1/rad", "CL_dc": "1/rad", "CL_0": "-", "CL_eta": "1/(ft slug^0.5)",
             "CD_alpha2": "1/rad^2", "CD_alpha": "1/rad", "CD_de2": "1/rad^2", "CD_de": "1/rad",
             "CD_dc2": "1/rad^2", "CD_dc": "1/rad", "CD_0": "-", "CD_eta": "1/(ft slug^0.5)",
             "CM_alpha2": "1/rad^2", "CM_alpha": "1/rad", "CM_0": "-", "CM_de": "1/rad", "CM_dc": "1/rad",
             "CM_eta": "1/(ft slug^0.5)"}
    for sec in ("lift", "drag", "moment"):
        w("")
        w(f"[{sec}]")
        for k in parker[sec]:
            w(f"{k} = " + _entry(r[sec][k], units[k], "C", src))
    w("")
    return L


def _toml_thrust_to_envelope(r, src, parker) -> list[str]:
    """[thrust], [canard], [actuator], [modes], [envelope]."""
    L = []
    w = L.append
    w("[thrust]")
    qbar_law = " Thrust law qbar: T = qbar*(...), so units are ft^2/rad^k."
    w("# Coefficients of alpha^3, alpha^2, alpha^1, alpha^0." + (qbar_law if r["thrust_law"] == "qbar" else ""))
    tu = "ft^2/rad^k" if r["thrust_law"] == "qbar" else "lbf/ft/rad^k"
    tue = "ft^2/(ft slug^0.5)" if r["thrust_law"] == "qbar" else "lbf/ft/(ft slug^0.5)"
    w("CT_phi = " + _entry(r["thrust"]["CT_phi"], tu, "C", src))
    w("CT     = " + _entry(r["thrust"]["CT"], tu, "C", src))
    w("CT_eta = " + _entry(r["thrust"]["CT_eta"], tue, "C", src))
    w("")
    w("[canard]")
    w("k_ec = " + _entry(r["canard"]["k_ec"], "-", "C",
                         "-CL_de/CL_dc of this fit (elevator-canard interconnect with no net lift)"))
    w("")
    w("[actuator]")
    for k in ("zeta_n", "omega_n"):
        e = parker["actuator"][k]
        w(f"{k} = " + _entry(e["value"], e["units"], e["tag"],
                             e["source"] + " (copied from parker2007.toml; not part of the physics model)"))
    w("")
    w("[modes]")
    w("# eta_i'' = -2 zeta omega_i eta_i' - omega_i^2 eta_i + N_i,")
    w("# N_i = qbar * (N_alpha2 alpha^2 + N_alpha alpha + N_de de + N_dc dc + N_0 + sum_j N_eta[i][j] eta_j)")
    w("omega    = " + _entry(r["omega"], "rad/s", "C",
                             "free-free Euler-Bernoulli FE beam of fahv.physics (bolender-physics.toml [structure], "
                             "EI chosen for omega_1 ~ 21.9 rad/s)"))
    w("zeta     = " + _entry(r["zeta"], "-", "R",
                             "Bolender-Doman family as recalled (bolender-physics.toml [structure].zeta); unverified"))
    mu = {"N_alpha2": "slug^0.5/(ft^2 rad^2) per psf", "N_alpha": "per psf per rad", "N_de": "per psf per rad",
          "N_dc": "per psf per rad", "N_0": "per psf"}
    for k in ("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0"):
        w(f"{k} = " + _entry(r["modes"][k], mu[k], "C", src))
    w("N_eta    = " + _entry(r["modes"]["N_eta"], "per psf per (ft slug^0.5)", "C", src))
    w("")
    w("[envelope]")
    w("# The sampled ranges of the fit (Mach 7-9 at 80-95 kft).")
    envu = {"V_min": "ft/s", "V_max": "ft/s", "h_min": "ft", "h_max": "ft", "alpha_min": "rad", "alpha_max": "rad"}
    for k in parker["envelope"]:
        w(f"{k} = " + _entry(r["envelope"][k], envu[k], "C",
                             f"range sampled by tools/fit_derived.py ({r['n']} samples)"))
    w("")
    return L


def _toml_fit(r) -> list[str]:
    """[fit]: residuals per coefficient group, the alternatives, the sampled envelope."""
    alt = r["fit_thrust_alt"]
    L = []
    w = L.append
    w("[fit]")
    w("# Least-squares quality per coefficient group (on the fitted quantity named in `of`),")
    w("# and the sampled envelope (angles in deg, eta in ft slug^0.5; Q = 0, eta_dot = 0).")
    w(f"seed = {r['seed']}")
    w(f"n_samples = {r['n']}")
    w(f"n_thermally_choked = {r['n_choked']}")
    w('design = "Latin hypercube, numpy.random.default_rng(seed)"')
    for gname, (rms, r2, of) in r["fit"].items():
        w(f"{gname} = {{ rms = {_fmt(rms)}, r2 = {_fmt(r2)}, of = {_fmt(of)} }}")
    w(f"thrust_alternatives = {{ qbar_rms_lbf = {_fmt(alt['qbar_rms_lbf'])}, "
      f"parker_rms_lbf = {_fmt(alt['parker_rms_lbf'])} }}")
    ma = r["moment_alt"]
    w(f"moment_alternatives = {{ geometric_zT = {_fmt(r['z_T_geometric'])}, "
      f"geometric_zT_rms = {_fmt(ma['geometric_zT_rms'])}, joint_zT_rms = {_fmt(ma['joint_rms'])} }}")
    w("envelope = { " + ", ".join(f"{k} = {_fmt(list(vv))}" for k, vv in ENVELOPE.items()) + " }")
    return L


def to_toml(r) -> str:
    """The vehicle file (parker2007.toml's schema plus a [fit] table) of a fit result."""
    src = f"fitted by tools/fit_derived.py to fahv.physics (seed {r['seed']}, {r['n']} samples)"
    parker = tomllib.loads((VEH_DIR / "parker2007.toml").read_text())
    L = [*_toml_head(r), *_toml_mass_to_moment(r, src, parker), *_toml_thrust_to_envelope(r, src, parker),
         *_toml_fit(r)]
    return "\n".join(L) + "\n"


# ----------------------------------------------------------------------------- the fitted vehicle in fahv
#
# The curve-fit vehicle is evaluated by fahv itself: fahv.Plant (forces), fahv.trim and
# fahv.linearize, whose equations are the reference semantics of a vehicle file (canard ganged
# as dc = k_ec*de in lift, drag, moment and N_i; N_i = qbar*(...); M = z_T*T + qbar*S*cbar*C_M;
# thrust law of the file). A canard-locked (k_ec = 0) or rigid version of a vehicle is a
# variant of its file. The validation tables and the Cases table of docs/physics-model.md are
# generated from them; tests/test_derived_cases.py checks that the doc's blocks equal this output.

DOC = ROOT / "docs" / "physics-model.md"
FIG_DIR = ROOT / "docs" / "figures"
H8 = 85000.0
CASE_KEYS = ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h",
             "tv_delta_e")
BOUNDS = {"max_abs_err_V_after": 0.05, "max_abs_err_h_after": 1.0,
          "final_abs_err_V": 1e-3, "final_abs_err_h": 1e-2}        # issue 4 (HOSM issue)
_ZERO3 = [0.0, 0.0, 0.0]
#: Coefficient overrides that remove every elastic coupling (the controller's design model).
RIGID_OVERRIDES = {**{k: _ZERO3 for k in ("CL_eta", "CD_eta", "CM_eta", "CT_eta", "N_alpha2",
                                         "N_alpha", "N_de", "N_dc", "N_0")},
                   "N_eta": [_ZERO3, _ZERO3, _ZERO3]}
#: ... and the canard locked at dc = 0 (k_ec = 0).
CANARD_LOCKED = {"k_ec": 0.0}


def v_mach8():
    """Mach 8 at 85 kft in the US-1976 atmosphere of fahv.physics (the vehicle files have no
    speed of sound)."""
    return 8.0 * load_physics().gasdynamics.atmosphere(H8).a


def coefficients(vehicle=OUT) -> dict:
    """name -> value (lists as arrays) of every coefficient of a vehicle (name, path or
    fahv.Vehicle), as fahv reads them."""
    import fahv

    return {c.key: np.array(c.value) if isinstance(c.value, list) else c.value
            for c in fahv.vehicle(vehicle).coefficients()}


def variant(overrides, name, path=OUT):
    """A fahv.Vehicle from a vehicle file with some coefficient values replaced."""
    import re

    import fahv

    s = re.sub(r'^name = ".*"$', f'name = "{name}"', Path(path).read_text(), count=1, flags=re.M)
    for k, val in overrides.items():
        pat = re.compile(rf"^{re.escape(k)}\s*=\s*\{{ value = (.*?), units", re.M)
        found = list(pat.finditer(s))
        if len(found) != 1:
            raise KeyError(k)
        s = s[:found[0].start(1)] + _fmt(val) + s[found[0].end(1):]
    return fahv.Vehicle.from_toml(s, f"<{name}>")


def state(V, h, alpha, phi, eta=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The plant's 13-state vector at rest (gamma = Q = 0, no rates) for V, h, alpha, phi, eta."""
    x = np.zeros(13)
    x[[0, 2, 4, 5]] = V, alpha, h, phi
    x[[7, 9, 11]] = eta
    return x


def curve_fit_forces(vehicle, V, h, alpha, de, phi, eta=(0.0, 0.0, 0.0)) -> dict:
    """L, D, T, M, N1..N3, qbar of a vehicle file (fahv.Plant.forces)."""
    import fahv

    return fahv.Plant(vehicle).forces(state(V, h, alpha, phi, eta), [phi, de])


def truth_trim(V, h, k_ec, x0=(0.05, 0.1, 0.3)):
    """Rigid level-flight trim of the fahv.physics truth model itself, canard ganged
    dc = k_ec*de like the plant.

    fahv.trim does not apply here: it trims a curve-fit vehicle file in the Rust core, and
    fahv.physics is the first-principles model the file was fitted to. So this is its own
    Newton iteration, with a central-difference Jacobian, on the same level-flight equations
    (T cos(alpha) = D, L + T sin(alpha) = m g, M = 0)."""
    P = load_physics()
    model = P.TruthModel()
    m = model.v.mass

    def res(x):
        a, de, phi = x
        e = model.evaluate(V, h, a, Q=0.0, phi=phi, de=de, dc=k_ec * de, eta=np.zeros(3))
        return np.array([(e.T * math.cos(a) - e.D) / 1e3, (e.L + e.T * math.sin(a) - m * G) / 1e3,
                         e.M / 1e4]), e

    x = np.array(x0, float)
    for _ in range(30):
        f, _e = res(x)
        J = np.empty((3, 3))
        for j in range(3):
            dx = np.zeros(3)
            dx[j] = 1e-6
            J[:, j] = (res(x + dx)[0] - res(x - dx)[0]) / 2e-6
        step = np.linalg.solve(J, f)
        x = x - step
        if np.max(np.abs(step)) < 1e-10:
            break
    f, e = res(x)
    return x, e, float(np.max(np.abs(f)))


def real_zeros(lin, inp=1, out=1, limit=1e3):
    """Finite real transmission zeros of input `inp` -> output `out` of a fahv.Linearization
    (generalized eigenvalues of the Rosenbrock pencil), |z| < limit."""
    import scipy.linalg as sla
    A, b, c = lin.A, lin.B[:, inp], lin.C[out]
    n = A.shape[0]
    M = np.block([[A, b[:, None]], [c[None, :], np.zeros((1, 1))]])
    N = np.zeros((n + 1, n + 1))
    N[:n, :n] = np.eye(n)
    z = sla.eigvals(M, N)
    z = z[np.isfinite(z) & (np.abs(z) < limit) & (np.abs(z.imag) < 1e-9 * np.maximum(1.0, np.abs(z)))]
    return np.sort(z.real)


def short_period(lin):
    """The stable and the unstable real short-period pole (smallest and largest real eigenvalue)."""
    ev = lin.eigenvalues
    real = np.sort(ev[np.abs(ev.imag) < 1e-9].real)
    return real[0], real[-1]


# ----------------------------------------------------------------------------- doc tables

def _g(x, d=3):
    return f"{x:.{d}g}"


def _zeros_text(z):
    parts = []
    for v in z:
        parts.append(f"≈ 0 ({v:+.4f})" if abs(v) < 0.05 else (f"**{v:+.3f}**" if v > 0 else f"{v:+.3f}"))
    return ", ".join(parts) if parts else "none"


def trim_rows():
    """(label, fahv.Vehicle or name, V, h) of the trim/linearization tables."""
    V8 = v_mach8()
    return [
        ("parker2007 (rigid)", "parker2007", V8, H8),
        ("**fahv-derived** (canard ganged, flexible: the plant)", "fahv-derived", V8, H8),
        ("fahv-derived at the Case 1 start", "fahv-derived", 7710.0, 85000.0),
        ("fahv-derived at the Case 1 end", "fahv-derived", 7810.0, 87000.0),
        ("fahv-derived, elastic couplings removed (design model)", variant(RIGID_OVERRIDES, "fahv-derived-rigid"),
         V8, H8),
        ("fahv-derived, canard locked (k_ec = 0)", variant(CANARD_LOCKED, "fahv-derived-kec0"), V8, H8),
    ]


def trim_table():
    """The trim table (fahv.trim of each row, and the truth model's own trim) and the trims."""
    import fahv

    out = ["| model | V (ft/s), h (ft) | α (deg) | Φ | δe (deg) | δc (deg) | η (ft·slug^½) | L/D |",
           "|---|---|---|---|---|---|---|---|"]
    lins = []
    for label, veh, V, h in trim_rows():
        t = fahv.trim(veh, V, h)
        vv = fahv.vehicle(veh)
        kk = vv.parameters()["k_ec"]
        f = fahv.Plant(vv).forces(t.state, t.inputs)
        eta = t.eta
        etas = "–" if not np.any(eta) else "(" + ", ".join(f"{e:.3f}" for e in eta) + ")"
        out.append(f"| {label} | {V:.1f}, {h:.0f} | {math.degrees(t.alpha):.3f} | {t.phi:.3f} | "
                   f"{math.degrees(t.delta_e):.2f} | {math.degrees(kk * t.delta_e):.2f} | {etas} | "
                   f"{f['L'] / f['D']:.2f} |")
        lins.append((label, veh, t))
    k_ec = fahv.vehicle(OUT).parameters()["k_ec"]
    x, e, _ = truth_trim(v_mach8(), H8, k_ec)
    out.append(f"| fahv.physics truth model itself, rigid, δc = k_ec δe (numpy Newton) | {v_mach8():.1f}, {H8:.0f} | "
               f"{math.degrees(x[0]):.3f} | {x[2]:.3f} | {math.degrees(x[1]):.2f} | "
               f"{math.degrees(k_ec * x[1]):.2f} | – | {e.L / e.D:.2f} |")
    return "\n".join(out), lins


def linear_table(lins):
    """Short period, first elastic mode and zeros (fahv.linearize at each trim but Case 1's)."""
    import fahv

    out = ["| model (at the trim above) | short-period poles (1/s) | first elastic mode (1/s) | δe → h real zeros (1/s) |",
           "|---|---|---|---|"]
    for label, veh, t in lins:
        if "Case 1" in label:
            continue
        lin = fahv.linearize(veh, t.state, t.inputs)
        ev = lin.eigenvalues
        sp = short_period(lin)
        el = ev[(np.abs(ev.imag) > 15) & (np.abs(ev.imag) < 40)]
        el = el[el.imag > 0]
        elt = f"{el[0].real:.3f} ± {el[0].imag:.2f}j" if el.size else "–"
        out.append(f"| {label} | {sp[0]:+.3f}, **{sp[1]:+.3f}** | {elt} | {_zeros_text(real_zeros(lin))} |")
    return "\n".join(out)


def run_cases():
    """Case 1 (nominal, parker2007 for reference, the 16 corners of eq. 4) and Case 3 on
    fahv-derived; returns {label: SimulationResult}."""
    import itertools

    import fahv
    res = {"Case 1, parker2007 (reference)": fahv.simulate(fahv.scenarios.case1("parker2007")),
           "Case 1, fahv-derived": fahv.simulate(fahv.scenarios.case1("fahv-derived"))}
    for c in itertools.product((0.9, 1.1), repeat=4):
        sc = fahv.scenarios.case1("fahv-derived")
        sc.uncertainty = dict(zip(("C_L", "C_D", "C_M", "C_T"), c))
        res["corner " + ",".join(f"{x:g}" for x in c)] = fahv.simulate(sc)
    rigid = variant(RIGID_OVERRIDES, "fahv-derived-rigid")
    res["Case 1, fahv-derived, elastic couplings removed"] = fahv.simulate(fahv.scenarios.case1(rigid))
    res["Case 3 (smc_sign), fahv-derived"] = fahv.simulate(fahv.scenarios.case3("fahv-derived"))
    res["Case 3 (smc_sign), fahv-derived, elastic couplings removed"] = fahv.simulate(fahv.scenarios.case3(rigid))
    res["Case 3 (smc_sign), parker2007 (reference)"] = fahv.simulate(fahv.scenarios.case3("parker2007"))
    return res


def bounds_from(r):
    """First recorded time from which |V - V_d| <= 0.05 ft/s and |h - h_d| <= 1 ft hold to the end."""
    e = r.errors
    bad = (np.abs(e["e_V"]) > BOUNDS["max_abs_err_V_after"]) | (np.abs(e["e_h"]) > BOUNDS["max_abs_err_h_after"])
    if not bad.any():
        return float(r.time[0])
    i = int(np.nonzero(bad)[0][-1])
    return float(r.time[i + 1]) if i + 1 < r.time.size else math.inf


def cases_table(res):
    head = ("| run | success | max \\|e_V\\| from 30 s (ft/s) | max \\|e_h\\| from 30 s (ft) | "
            "final \\|e_V\\| (ft/s) | final \\|e_h\\| (ft) | tv δe (rad/s) | 0.05 ft/s & 1 ft hold from t = (s) |")
    out = [head, "|---|---|---|---|---|---|---|---|",
           "| issue 4 bound | – | 0.05 | 1 | 0.001 | 0.01 | – | 30 |"]

    def row(label, r):
        m = r.metrics
        cells = []
        for k in CASE_KEYS:
            txt = _g(m[k])
            cells.append(f"**{txt}**" if k in BOUNDS and m[k] > BOUNDS[k] else txt)
        return f"| {label} | {'yes' if r.success else 'no'} | " + " | ".join(cells) + f" | {bounds_from(r):.1f} |"

    corners = {k: v for k, v in res.items() if k.startswith("corner")}
    for k, r in res.items():
        if not k.startswith("corner"):
            out.append(row(k, r))
    # corners: the worst value of each metric over the 16 corners, and the corner it occurs at
    cells = []
    for k in CASE_KEYS:
        worst = max(corners, key=lambda c: corners[c].metrics[k])
        v = corners[worst].metrics[k]
        txt = f"{_g(v)} ({worst[7:]})"
        cells.append(f"**{txt}**" if k in BOUNDS and v > BOUNDS[k] else txt)
    ok = all(r.success for r in corners.values())
    tb = max(bounds_from(r) for r in corners.values())
    out.append(f"| 16 corners C_L,C_D,C_M,C_T ∈ {{0.9, 1.1}}: worst (at corner) | {'all' if ok else 'not all'} | "
               + " | ".join(cells) + f" | {tb:.1f} |")
    n_in = sum(all(r.metrics[k] <= b for k, b in BOUNDS.items()) for r in corners.values())
    out.append("")
    out.append(f"Corners inside all four bounds: {n_in} of 16.")
    out.append("")
    from fahv import _core
    out.append(f"{STEP_LOOP_NOTE}{_core.CPU_PATH}.")
    return "\n".join(out)


# The cases table's last line: the step loop that produced it. The x86-64-v3 and baseline
# loops differ in the roundings of their fused multiply-adds, which shows in the last digit
# of the errors at the noise floor (1e-8); tests/test_derived_cases.py compares the table
# only on the loop that made it.
STEP_LOOP_NOTE = "Step loop: "


def fit_table():
    d = tomllib.loads(OUT.read_text())["fit"]
    out = ["| group (fitted quantity) | RMS residual | R² |", "|---|---|---|"]
    for g in ("lift", "drag", "thrust", "moment", "N1", "N2", "N3"):
        out.append(f"| {d[g]['of']} | {d[g]['rms']:.4g} | {d[g]['r2']:.3f} |")
    return "\n".join(out)


def coeff_table():
    """Parker 2007's rigid coefficients next to the fitted ones; thrust at Mach 8, 85 kft."""
    der = coefficients(OUT)
    par = coefficients(VEH_DIR / "parker2007.toml")
    q = curve_fit_forces(OUT, v_mach8(), H8, 0.0, 0.0, 0.0)["qbar"]   # the file's exponential atmosphere
    out = ["| coefficient | Parker 2007 | fahv-derived | difference |", "|---|---|---|---|"]

    def pct(a, b):
        return f"{100.0 * (b - a) / abs(a):+.0f} %" if a != 0 else "–"
    for k in ("CL_alpha", "CL_de", "CL_dc", "CL_0", "CD_alpha2", "CD_alpha", "CD_de2", "CD_de",
              "CD_dc2", "CD_dc", "CD_0", "CM_alpha2", "CM_alpha", "CM_0", "CM_de", "CM_dc"):
        a, b = float(par[k]), float(der[k])
        out.append(f"| {k} | {_g(a, 5) if a else '0 (no canard)'} | {_g(b, 5)} | {pct(a, b)} |")
    out.append(f"| k_ec | 0 (no canard) | {_g(float(der['k_ec']), 4)} | – |")
    out.append(f"| z_T (ft) | {_g(par['z_T'], 3)} | {_g(der['z_T'], 4)} | {pct(par['z_T'], der['z_T'])} |")
    names = ("a^3", "a^2", "a", "1")
    for j in range(4):
        for lab, key in (("phi*", "CT_phi"), ("", "CT")):
            a, b = float(par[key][j]), float(der[key][j]) * q
            out.append(f"| thrust {lab}{names[j]} (lbf/ft at q̄ = {q:.0f} psf) | {_g(a, 5)} | {_g(b, 5)} | "
                       f"{pct(a, b)} |")
    return "\n".join(out)


def tables(res=None):
    """All generated blocks of docs/physics-model.md: name -> markdown text."""
    tt, lins = trim_table()
    res = run_cases() if res is None else res
    return {"fit": fit_table(), "coeffs": coeff_table(), "trim": tt, "linear": linear_table(lins),
            "cases": cases_table(res)}


def _block_re(name):
    import re
    return re.compile(rf"(<!-- generated: {name} .*?-->\n)(.*?)(\n<!-- end {name} -->)", re.S)


def doc_block(name, text=None):
    """The generated block `name` of docs/physics-model.md (None if absent)."""
    m = _block_re(name).search(DOC.read_text() if text is None else text)
    return m.group(2) if m else None


def write_doc(blocks):
    s = DOC.read_text()
    for name, body in blocks.items():
        m = _block_re(name).search(s)
        if not m:
            raise KeyError(f"no generated block {name!r} in {DOC}")
        s = s[:m.start(2)] + body + s[m.end(2):]
    DOC.write_text(s)


def figures(res):
    import matplotlib
    matplotlib.use("Agg")
    FIG_DIR.mkdir(parents=True, exist_ok=True)
    r = res["Case 1, fahv-derived"]
    for name, fig in (("derived-elastic.png", r.plot_elastic()), ("derived-tracking.png", r.plot())):
        fig.savefig(FIG_DIR / name, dpi=80)
        print("wrote", FIG_DIR / name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=N_SAMPLES)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--validate", action="store_true",
                    help="print the trim and linearization tables (fahv.trim, fahv.linearize; the vehicle "
                         "files in python/fahv/vehicles)")
    ap.add_argument("--no-fit", action="store_true", help="do not refit: use the existing vehicle file")
    ap.add_argument("--tables", action="store_true", help="print every generated table of docs/physics-model.md")
    ap.add_argument("--write-doc", action="store_true",
                    help="write the generated tables into docs/physics-model.md and the docs/figures/derived-*.png")
    args = ap.parse_args(argv)
    if not args.no_fit:
        r = run_fit(args.n, args.seed)
        args.out.write_text(to_toml(r))
        print(f"wrote {args.out} ({r['n']} samples, seed {r['seed']}, thrust law {r['thrust_law']}, "
              f"{r['n_choked']} choked)")
        for gname, (rms, r2, of) in r["fit"].items():
            print(f"  {gname:8s} rms {rms:.4g} ({of})  R^2 {r2:.5f}")
        print("  thrust alternatives", r["fit_thrust_alt"])
        print("  moment alternatives", r["moment_alt"], "z_T", r["z_T"])
    if args.tables or args.write_doc:
        res = run_cases()
        blocks = tables(res)
        for name, body in blocks.items():
            print(f"<!-- {name} -->\n{body}\n")
        if args.write_doc:
            write_doc(blocks)
            figures(res)
            print("wrote", DOC)
    if args.validate and not (args.tables or args.write_doc):
        trims, lins = trim_table()
        print(f"{trims}\n\n{linear_table(lins)}")


if __name__ == "__main__":
    main()

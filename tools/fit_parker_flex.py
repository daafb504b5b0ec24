#!/usr/bin/env python3
"""Build the flexible truth plant `parker2007-flex`: Parker et al. (2007)'s verified rigid
curve fit with elastic couplings fitted to fahv's first-principles model (fahv.physics).

    PYTHONPATH=python python tools/fit_parker_flex.py             # writes the vehicle file
    PYTHONPATH=python python tools/fit_parker_flex.py --no-fit --report     # the doc's tables
    PYTHONPATH=python python tools/fit_parker_flex.py --no-fit --write-doc  # ... into docs/physics-model.md

Every rigid coefficient of python/fahv/vehicles/parker2007.toml is copied unchanged (value,
units, tag, source). What is added, all from fahv.physics with the canard plate removed
(the Parker vehicle has none):

* CL_eta, CD_eta, CM_eta, CT_eta: least-squares slopes of the *elastic increments*
  X(eta) - X(eta = 0) of lift, drag, moment and thrust, each sample evaluated twice (at its
  eta and rigid), over the Latin-hypercube design of tools/fit_derived.py (same seed, same
  sample count, same ranges without the canard). Fitting the increments keeps the physics
  model's own rigid misfit (Mach dependence, RMS 0.03 in C_L) out of the elastic slopes,
  which a joint fit of the whole form would carry as noise; the rigid part is Parker's.
  Thrust law "parker" is in lbf/ft, so CT_eta is the fitted slope of dT/qbar times
  Parker's design dynamic pressure, 2000 psf (7702.0808 ft/s at 85 kft, the point where
  the linearization code uses the fit). C_M is fitted to (dM - z_T dT_fit)/(qbar S cbar)
  with Parker's z_T, so the plant's moment increment z_T*CT_eta.eta + qbar*S*cbar*CM_eta.eta
  is the least-squares fit of the physics moment increment.
* N_alpha2, N_alpha, N_de, N_0, N_eta: the generalized forces N_i/qbar fitted as in
  tools/fit_derived.py (no canard term: N_dc = 0).
* omega: the free-free beam of fahv.physics, whose mode shapes the couplings belong to
  (parker2007's 21.85, 53.49, 88.18 rad/s are recalled without a source); zeta = 0.02 as
  recalled in bolender-physics.toml.

The choice to keep these couplings unscaled (rather than scale them to Parker's published
operating point) and its evidence: docs/physics-model.md, "The flexible truth plant
parker2007-flex", and docs/paper-deviations.md. tests/test_parker_flex.py regenerates the
file in memory and compares it with the checked-in one.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import tomllib

ROOT = Path(__file__).resolve().parents[1]
VEH_DIR = ROOT / "python" / "fahv" / "vehicles"
PARKER = VEH_DIR / "parker2007.toml"
OUT = VEH_DIR / "parker2007-flex.toml"
SCRIPT = "tools/fit_parker_flex.py"


def _fit_derived():
    """tools/fit_derived.py as a module: its design, seed, sample count and helpers."""
    name = "fahv_fit_derived_script"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / "fit_derived.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


FD = _fit_derived()
SEED = FD.SEED
N_SAMPLES = FD.N_SAMPLES
#: fit_derived's envelope without the canard (the Parker vehicle has none)
ENVELOPE = {k: r for k, r in FD.ENVELOPE.items() if k != "dc"}
#: Parker's design point: the linearization point of the public code [B]
V_REF, H_REF = 7702.0808, 85000.0
ELASTIC_KEYS = ("CL_eta", "CD_eta", "CM_eta", "CT_eta")
MODE_KEYS = ("N_alpha2", "N_alpha", "N_de", "N_dc", "N_0", "N_eta")


def parker_doc() -> dict:
    return tomllib.loads(PARKER.read_text())


def qbar_ref() -> float:
    """Dynamic pressure of Parker's exponential atmosphere at (V_REF, H_REF): 2000.0 psf."""
    at = parker_doc()["atmosphere"]
    rho = at["rho0"]["value"] * math.exp(-(H_REF - at["h0"]["value"]) / at["hs"]["value"])
    return 0.5 * rho * V_REF ** 2


def physics_model():
    """fahv.physics with the canard plate removed (TruthModel skips plates of zero chord)."""
    P = FD.load_physics()
    return P.TruthModel(dataclasses.replace(P.load_vehicle(), c_canard=0.0))


# ----------------------------------------------------------------------------- sampling

def sample(n=N_SAMPLES, seed=SEED, model=None):
    """Latin-hypercube design of fit_derived (same construction), each point evaluated at
    its eta and at eta = 0; returns (model, data) with the increments dL, dD, dT, dM."""
    P = FD.load_physics()
    model = physics_model() if model is None else model
    keys, X = FD.design(n, seed, ENVELOPE)
    rows = []
    for x in X:
        s = dict(zip(keys, x))
        V = s["mach"] * P.gasdynamics.atmosphere(s["h"]).a
        eta = np.array([s["eta1"], s["eta2"], s["eta3"]])
        args = (V, s["h"], math.radians(s["alpha"]))
        kw = dict(Q=0.0, phi=s["phi"], de=math.radians(s["de"]), dc=0.0)
        e = model.evaluate(*args, eta=eta, **kw)
        e0 = model.evaluate(*args, eta=np.zeros(3), **kw)
        rows.append([V, s["h"], math.radians(s["alpha"]), math.radians(s["de"]), s["phi"], *eta, e.qbar,
                     e.L - e0.L, e.D - e0.D, e.T - e0.T, e.M - e0.M, *e.N])
    cols = ["V", "h", "alpha", "de", "phi", "eta1", "eta2", "eta3", "qbar", "dL", "dD", "dT", "dM",
            "N1", "N2", "N3"]
    return model, {c: np.array([r[i] for r in rows]) for i, c in enumerate(cols)}


# ----------------------------------------------------------------------------- fitting

def _r2(y, yfit):
    ss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum((y - yfit) ** 2)) / ss if ss > 0 else 1.0


def fit(d, seed=SEED):
    par = parker_doc()
    S, c = par["geometry"]["S"]["value"], par["geometry"]["cbar"]["value"]
    z_T = par["geometry"]["z_T"]["value"]
    q, q0 = d["qbar"], qbar_ref()
    eta = np.column_stack([d["eta1"], d["eta2"], d["eta3"]])
    res = {"fit": {}, "seed": seed, "n": len(q), "q_ref": q0}

    # elastic increments: no intercept (zero at eta = 0 by construction)
    for key, y, of in (("CL_eta", d["dL"] / (q * S), "dC_L"), ("CD_eta", d["dD"] / (q * S), "dC_D")):
        cf, rms, _ = FD._lstsq(eta, y)
        res[key] = list(cf)
        res["fit"][key] = (rms, _r2(y, eta @ cf), of)
    ct_q, _, _ = FD._lstsq(eta, d["dT"] / q)
    ct = ct_q * q0
    res["CT_eta"] = list(ct)
    dT_fit = eta @ ct
    res["fit"]["CT_eta"] = (float(np.sqrt(np.mean((d["dT"] - dT_fit) ** 2))), _r2(d["dT"], dT_fit),
                            "dT [lbf/ft] (CT_eta = fitted dT/qbar slope x 2000 psf)")
    y = (d["dM"] - z_T * dT_fit) / (q * S * c)
    cm, rms, _ = FD._lstsq(eta, y)
    res["CM_eta"] = list(cm)
    dM_fit = z_T * dT_fit + q * S * c * (eta @ cm)
    res["fit"]["CM_eta"] = (rms, _r2(d["dM"], dM_fit), "(dM - z_T dT_fit)/(qbar S cbar); R^2 of dM")

    # generalized forces: the full polynomial of the plant (no canard)
    a, de = d["alpha"], d["de"]
    A = np.column_stack([a * a, a, de, np.ones_like(a), eta])
    modes = {k: [] for k in MODE_KEYS}
    for i in range(3):
        cn, rms, r2 = FD._lstsq(A, d[f"N{i + 1}"] / q)
        for k, val in zip(("N_alpha2", "N_alpha", "N_de", "N_0"), cn[:4]):
            modes[k].append(float(val))
        modes["N_dc"].append(0.0)
        modes["N_eta"].append([float(x) for x in cn[4:7]])
        res["fit"][f"N{i + 1}"] = (rms, r2, f"N_{i + 1}/qbar")
    res["modes"] = modes
    v = physics_model().v
    res["omega"] = [float(w) for w in v.modes.omega]
    res["zeta"] = [float(v.zeta)] * 3
    return res


def run_fit(n=N_SAMPLES, seed=SEED):
    _, d = sample(n, seed)
    return fit(d, seed)


# ----------------------------------------------------------------------------- TOML

HEADER = """\
# Flexible truth plant: the rigid curve fit of Parker, Serrani, Yurkovich, Bolender & Doman
# (JGCD 30(3), 2007) with elastic couplings fitted to fahv's first-principles model.
# Generated by tools/fit_parker_flex.py -- do not edit by hand; re-run the script.
# Rigid coefficients: copied unchanged from parker2007.toml (same values, tags, sources):
#   [A] ModelParams.m of the course project adam-yarrow/ECEN5738-Project; [B] a symbolic
#   Jacobian-linearization script headed "abyvinod-vigsiv-PWA_JCC" (linearizes at
#   7702.0808 ft/s, 85 kft); [C] a function HFVParams(V, a, q, theta, be, T) (docs/model-provenance.md).
# Elastic couplings (tag C): fitted by tools/fit_parker_flex.py to fahv.physics (the
# shock-expansion / scramjet / free-free-beam model of docs/physics-model.md), canard removed.
# Why they are not scaled to Parker's published operating point: docs/physics-model.md,
# "The flexible truth plant parker2007-flex"; docs/paper-deviations.md."""


def _src(r, what):
    return (f"fitted by {SCRIPT} to fahv.physics, canard removed (seed {r['seed']}, {r['n']} samples): {what}")


def _copy(w, key, e):
    w(f"{key} = " + FD._entry(e["value"], e["units"], e["tag"], e["source"]))


def to_toml(r) -> str:
    par = parker_doc()
    L = [HEADER, "", "schema = 1", 'name = "parker2007-flex"',
         'description = "Parker et al. (2007) rigid curve fit with three elastic modes coupled into lift, drag, '
         'moment, thrust and the modal forces, fitted to fahv.physics (no canard)."',
         f'thrust_law = "{par["thrust_law"]}"   # as parker2007: T in lbf/ft, NOT scaled by qbar', ""]
    w = L.append
    elastic_src = {
        "CL_eta": _src(r, "slope of the elastic lift increment (L(eta) - L(0))/(qbar S)"),
        "CD_eta": _src(r, "slope of the elastic drag increment (D(eta) - D(0))/(qbar S)"),
        "CM_eta": _src(r, "slope of (M(eta) - M(0) - z_T CT_eta.eta)/(qbar S cbar), Parker's z_T = 8.36 ft"),
        "CT_eta": _src(r, f"slope of (T(eta) - T(0))/qbar times Parker's design qbar {r['q_ref']:.1f} psf "
                          "(7702.0808 ft/s, 85 kft): thrust law parker is in lbf/ft"),
    }
    for sec in ("mass", "geometry", "atmosphere", "lift", "drag", "moment", "thrust", "canard", "actuator"):
        w(f"[{sec}]")
        for k, e in par[sec].items():
            if k in ELASTIC_KEYS:
                w(f"{k} = " + FD._entry(r[k], e["units"], "C", elastic_src[k]))
            else:
                _copy(w, k, e)
        w("")
    m = par["modes"]
    w("[modes]")
    w("# eta_i'' = -2 zeta omega_i eta_i' - omega_i^2 eta_i + N_i,")
    w("# N_i = qbar * (N_alpha2 alpha^2 + N_alpha alpha + N_de de + N_dc dc + N_0 + sum_j N_eta[i][j] eta_j)")
    w("omega = " + FD._entry(r["omega"], "rad/s", "C",
                             "free-free Euler-Bernoulli FE beam of fahv.physics (bolender-physics.toml [structure]: "
                             "300 slug/ft, EI 2.56e8 lbf ft^2/ft), whose mass-normalized mode shapes the couplings "
                             "were fitted with; replaces parker2007's 21.85, 53.49, 88.18 (recalled, no source)"))
    w("zeta = " + FD._entry(r["zeta"], "-", "R",
                            "bolender-physics.toml [structure].zeta: 0.02 of the Bolender-Doman family as recalled "
                            "(the beam has no damping model); unverified"))
    for k in MODE_KEYS:
        if k == "N_dc":
            w(f"{k} = " + FD._entry(r["modes"][k], m[k]["units"], "F",
                                    "no canard on the Parker vehicle (the canard plate is removed from fahv.physics "
                                    "for this fit)"))
        else:
            w(f"{k} = " + FD._entry(r["modes"][k], m[k]["units"], "C",
                                    _src(r, "least squares of N_i/qbar on alpha^2, alpha, de, 1, eta")))
    w("")
    w("[envelope]")
    w("# parker2007's guard, unchanged. The elastic couplings were fitted over the narrower range of")
    w("# [fit].envelope (Mach 7-9, 80-95 kft, alpha -2..6 deg); outside it they extrapolate.")
    for k, e in par["envelope"].items():
        _copy(w, k, e)
    w("")
    w("[fit]")
    w("# Least-squares quality per group (rms on the fitted quantity named in `of`; r2 of the increment")
    w("# or of N_i/qbar), and the sampled envelope (angles in deg, eta in ft slug^0.5; Q = 0, eta_dot = 0).")
    w(f"seed = {r['seed']}")
    w(f"n_samples = {r['n']}")
    w('design = "Latin hypercube, numpy.random.default_rng(seed), as tools/fit_derived.py without the canard"')
    w('canard = "removed (c_canard = 0): the Parker vehicle has none"')
    w(f"q_ref_thrust = {FD._fmt(r['q_ref'])}")
    for g, (rms, r2, of) in r["fit"].items():
        w(f"{g} = {{ rms = {FD._fmt(rms)}, r2 = {FD._fmt(r2)}, of = {FD._fmt(of)} }}")
    w("envelope = { " + ", ".join(f"{k} = {FD._fmt(list(vv))}" for k, vv in ENVELOPE.items()) + " }")
    return "\n".join(L) + "\n"


# ----------------------------------------------------------------------------- report

#: Parker et al. (2007)'s nominal operating point as read in the public linearization code [B]
PUBLISHED = dict(V=7702.0808, h=85000.0, alpha_deg=1.5153, delta_e_deg=11.4635, phi=0.2514)


def static_deflection(vehicle, V, h, alpha, de, phi, eta0=(0.0, 0.0, 0.0)):
    """eta with omega_i^2 eta_i = N_i(eta) (N_eta feedback included) at fixed rigid states
    and inputs, by fixed-point iteration on the plant's own generalized forces."""
    import fahv

    pl = fahv.Plant(vehicle)
    om2 = np.asarray(fahv.vehicle(vehicle).parameters()["omega"], float) ** 2
    eta = np.asarray(eta0, float)
    for _ in range(200):
        f = pl.forces(FD.state(V, h, alpha, phi, eta), [phi, de])
        new = np.array([f["N1"], f["N2"], f["N3"]]) / om2
        if np.max(np.abs(new - eta)) < 1e-14:
            break
        eta = new
    return eta


def published_point_residuals(vehicle="parker2007-flex"):
    """The plant's rates at Parker's published point (gamma = Q = 0, modes at their static
    deflection for those inputs): dV/dt, dgamma/dt, dQ/dt, and eta."""
    import fahv

    p = PUBLISHED
    a, de = math.radians(p["alpha_deg"]), math.radians(p["delta_e_deg"])
    eta = static_deflection(vehicle, p["V"], p["h"], a, de, p["phi"])
    x = FD.state(p["V"], p["h"], a, p["phi"], eta)
    dx = fahv.Plant(vehicle).derivatives(x, [p["phi"], de])
    f = fahv.Plant(vehicle).forces(x, [p["phi"], de])
    return dict(eta=eta, Vdot=float(dx[0]), gammadot=float(dx[1]), Qdot=float(dx[3]), forces=f)


def physics_static_increment(model=None):
    """fahv.physics (canard removed) at the published point: the static deflection
    omega^2 eta = N(eta) and the loads it adds, in total and per mode (each mode alone at
    its static amplitude)."""
    p = PUBLISHED
    model = physics_model() if model is None else model
    a = math.radians(p["alpha_deg"])

    def ev(eta):
        return model.evaluate(p["V"], p["h"], a, phi=p["phi"], de=math.radians(p["delta_e_deg"]), dc=0.0,
                              eta=np.asarray(eta, float))

    def incr(e, e0):
        return np.array([e.L - e0.L + (e.T - e0.T) * math.sin(a),
                         (e.T - e0.T) * math.cos(a) - (e.D - e0.D), e.M - e0.M])

    e0 = ev(np.zeros(3))
    eta = np.zeros(3)
    for _ in range(200):
        new = ev(eta).N / model.v.modes.omega ** 2
        if np.max(np.abs(new - eta)) < 1e-13:
            break
        eta = new
    per_mode = [incr(ev(np.where(np.arange(3) == i, eta, 0.0)), e0) for i in range(3)]
    return eta, incr(ev(eta), e0), per_mode


def physics_load_breakdown(eta, model=None):
    """Change of lift (normal to the freestream) and of the moment about the c.g. of each
    load of fahv.physics (panels, plates, engine) between eta = 0 and eta at the published point."""
    p = PUBLISHED
    model = physics_model() if model is None else model
    v, a = model.v, math.radians(p["alpha_deg"])

    def loads(eta):
        e = model.evaluate(p["V"], p["h"], a, phi=p["phi"], de=math.radians(p["delta_e_deg"]), dc=0.0,
                           eta=np.asarray(eta, float))
        out = {}
        for k, sg in e.surfaces.items():
            out[k] = (sg.Fx.sum(), sg.Fz.sum(),
                      float(np.sum((sg.zm - v.z_cg) * sg.Fx - (sg.xm - v.x_cg) * sg.Fz)))
        for k, (xp, zp, fx, fz) in e.plates.items():
            out[k] = (fx, fz, (zp - v.z_cg) * fx - (xp - v.x_cg) * fz)
        out["engine (inlet turning, exhaust)"] = (e.engine.Fx, e.engine.Fz, e.engine.M_cg)
        return out

    l0, l1 = loads(np.zeros(3)), loads(eta)
    ca, sa = math.cos(a), math.sin(a)
    return {k: ((l1[k][1] - l0[k][1]) * ca - (l1[k][0] - l0[k][0]) * sa, l1[k][2] - l0[k][2]) for k in l0}


def _plant_increment(name, a):
    """(L + T sin a - m g, T cos a - D, M) of a vehicle at the published point."""
    r = published_point_residuals(name)
    f = r["forces"]
    return r, np.array([f["L"] + f["T"] * math.sin(a) - 300.0 * 32.17, f["T"] * math.cos(a) - f["D"], f["M"]])


def tables() -> str:
    """The generated block of docs/physics-model.md ("The flexible truth plant
    parker2007-flex"): trims, the published point applied to both vehicles, and the static
    elastic increments against what the published point would need."""
    import fahv

    p = PUBLISHED
    a = math.radians(p["alpha_deg"])

    def etas(e):
        return "–" if not np.any(e) else "(" + ", ".join(f"{x:.4f}" for x in e) + ")"

    out = ["| model | V (ft/s), h (ft) | α (deg) | δe (deg) | Φ | η (ft·slug^½) |", "|---|---|---|---|---|---|",
           f"| published point (Parker et al. 2007; public linearization code [B]) | {p['V']}, {p['h']:.0f} | "
           f"{p['alpha_deg']} | {p['delta_e_deg']} | {p['phi']} | – |"]
    for V, h in ((V_REF, H_REF), (7710.0, 85000.0), (7810.0, 87000.0)):
        for name in ("parker2007", "parker2007-flex"):
            t = fahv.trim(name, V, h)
            out.append(f"| {name} trim | {V:.10g}, {h:.0f} | {math.degrees(t.alpha):.4f} | {math.degrees(t.delta_e):.4f} | "
                       f"{t.phi:.4f} | {etas(t.eta)} |")
        if V == 7710.0:
            out.append("| paper Table 1, Case 1 start (Fiorentini 2009 vehicle, not Parker's) | 7710, 85000 | 1.7373 | "
                       "– | – | – |")
    out += ["", "Published point applied (γ = Q = 0, modes at their static deflection for these inputs; "
            "per foot of span, m g = 9651 lbf/ft):", "",
            "| vehicle | η (ft·slug^½) | L + T sin α − m g (lbf/ft) | T cos α − D (lbf/ft) | M (lbf·ft/ft) | "
            "dV/dt (ft/s²) | dγ/dt (1/s) | dQ/dt (rad/s²) |", "|---|---|---|---|---|---|---|---|"]
    base = None
    for name in ("parker2007", "parker2007-flex"):
        r, f = _plant_increment(name, a)
        base = f if base is None else base
        out.append(f"| {name} | {etas(r['eta'])} | {f[0]:+.1f} | {f[1]:+.1f} | {f[2]:+.0f} | {r['Vdot']:+.4f} | "
                   f"{r['gammadot']:+.3e} | {r['Qdot']:+.4f} |")
    eta, inc, per_mode = physics_static_increment()
    r, f = _plant_increment("parker2007-flex", a)
    out += ["", "Elastic increments at the published point (lbf/ft, lbf·ft/ft):", "",
            "| | η (ft·slug^½) | Δ(L + T sin α) | Δ(T cos α − D) | ΔM |", "|---|---|---|---|---|",
            f"| needed to trim parker2007 there | – | {-base[0]:+.1f} | {-base[1]:+.1f} | {-base[2]:+.0f} |",
            f"| fahv.physics, static deflection (canard removed) | {etas(eta)} | {inc[0]:+.1f} | {inc[1]:+.1f} | "
            f"{inc[2]:+.0f} |"]
    for i, d in enumerate(per_mode):
        out.append(f"| … mode {i + 1} alone (η_{i + 1} = {eta[i]:.4f}) | | {d[0]:+.1f} | {d[1]:+.1f} | {d[2]:+.0f} |")
    out.append(f"| parker2007-flex (the fitted couplings) | {etas(r['eta'])} | {f[0] - base[0]:+.1f} | "
               f"{f[1] - base[1]:+.1f} | {f[2] - base[2]:+.0f} |")
    out += ["", "fahv.physics's static increment load by load (force components normal to the freestream):", "",
            "| load | Δ lift (lbf/ft) | ΔM (lbf·ft/ft) |", "|---|---|---|"]
    for k, (dl, dm) in physics_load_breakdown(eta).items():
        out.append(f"| {k} | {dl:+.1f} | {dm:+.0f} |")
    return "\n".join(out)


def report():
    print(tables())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=N_SAMPLES)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--no-fit", action="store_true", help="do not refit: use the existing vehicle file")
    ap.add_argument("--report", action="store_true", help="print the generated tables of docs/physics-model.md")
    ap.add_argument("--write-doc", action="store_true",
                    help="write the generated block 'flex' of docs/physics-model.md")
    args = ap.parse_args(argv)
    if not args.no_fit:
        r = run_fit(args.n, args.seed)
        args.out.write_text(to_toml(r))
        print(f"wrote {args.out} ({r['n']} samples, seed {r['seed']})")
        for g, (rms, r2, of) in r["fit"].items():
            print(f"  {g:7s} rms {rms:.4g} ({of})  R^2 {r2:.5f}")
        for k in ELASTIC_KEYS:
            print(f"  {k} = {np.round(r[k], 6)}")
    if args.report:
        report()
    if args.write_doc:
        FD.write_doc({"flex": tables()})
        print("wrote", FD.DOC)


if __name__ == "__main__":
    main()

"""What every peer shares: the Case 1 set-up taken from fahv's scenario (same trim, gains,
commands, step), the vehicle coefficients, and the generated Lie derivatives.

The peers re-implement fahv's closed loop from its documented equations
(crates/fahv-core/src/{plant,iolin,control,sim,hosm,smdo,reference}.rs): the 13-state truth
plant, the second-order prefilter with exact reference derivatives, integral sliding
variables, Hong's homogeneous law with its top level implicit, the sliding-mode disturbance
observer with A in its input (implicit Euler), the elevator's lift in the design model frozen at a 1-s low-pass of
the commanded deflection, and RK4 with zero-order-hold control at dt.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import vehicle_params  # noqa: E402


def lie_module(vehicle: str = "parker2007"):
    """The generated module (`lie(...)`), generated with SymPy on first use."""
    name = f"_lie_{vehicle.replace('-', '_')}"
    if not (HERE / f"{name}.py").exists():
        import gen_lie

        (HERE / f"{name}.py").write_text(gen_lie.source(vehicle), encoding="utf-8")
    return importlib.import_module(name)


@dataclass
class Setup:
    """Everything a peer needs, as plain floats and arrays."""

    p: dict  # vehicle coefficients
    x0: np.ndarray  # 13 states
    u0: np.ndarray  # (phi_c, delta_e) at trim
    command: tuple  # (V_c, h_c)
    pf_omega: float
    pf_zeta: float
    lam: tuple  # (lambda_V, lambda_h)
    gains_v: tuple
    gains_h: tuple
    p_hom: float
    smdo_L: float
    smdo_lambda: tuple
    lift_tau: float
    dt: float
    duration: float

    @property
    def steps(self) -> int:
        return round(self.duration / self.dt)


def case1(explicit: bool = False):
    """fahv's Case 1 on the rigid parker2007; `explicit`: the observer and the whole of Hong's
    law evaluated explicitly (`observer_step = law_step = "explicit"`)."""
    import fahv

    sc = fahv.scenarios.case1("parker2007")
    if explicit:
        sc.controller_options = dataclasses.replace(sc.controller_options, observer_step="explicit",
                                                    law_step="explicit")
    return sc


def case1_setup(duration: float | None = None, dt: float | None = None, explicit: bool = False):
    """The Case 1 scenario as fahv runs it (`case1(explicit)`), plus that scenario."""
    sc = case1(explicit)
    if duration is not None:
        sc.duration = duration
    if dt is not None:
        sc.dt = dt
    n = sc.to_spec()
    c = n["controller_options"]
    step = "explicit" if explicit else "implicit"
    if (n["controller"] != "hosm_smdo" or c["elevator_lift"] != "filtered" or c["limits"] is not None
            or n["prefilter"]["order"] != 2 or c["observer_step"] != step or c["law_step"] != step):
        raise ValueError("the peers implement hosm_smdo with the filtered elevator lift, no limits, 2nd-order prefilter, "
                         "and the observer and top level of Hong's law both implicit or both explicit")
    if any(m != 1.0 for m in n["uncertainty"].values()) or n["mass_scale"] != 1.0 or n["inertia_scale"] != 1.0:
        raise ValueError("the peers implement the nominal plant")
    x0, u0 = sc.initial_condition()
    setup = Setup(
        p=vehicle_params.load(sc.vehicle if isinstance(sc.vehicle, str) else sc.vehicle.name),
        x0=np.array(x0, dtype=float),
        u0=np.array(u0, dtype=float),
        command=(float(x0[0]) + n["dV"], float(x0[4]) + n["dh"]),
        pf_omega=n["prefilter"]["omega"],
        pf_zeta=n["prefilter"]["zeta"],
        lam=(c["lambda_V"], c["lambda_h"]),
        gains_v=tuple(c["gains_V"]),
        gains_h=tuple(c["gains_h"]),
        p_hom=c["p"],
        smdo_L=c["smdo_L"],
        smdo_lambda=tuple(c["smdo_lambda"]),
        lift_tau=c["lift_tau"],
        dt=n["dt"],
        duration=n["duration"],
    )
    return setup, sc


def fahv_reference(duration: float, explicit: bool = False):
    """fahv's own Case 1 over `duration`, every step recorded: what each peer must reproduce."""
    import fahv

    sc = case1(explicit)
    sc.duration = duration
    sc.record_every = 1
    r = fahv.simulate(sc)
    if not r.success:
        raise RuntimeError(f"fahv's reference run failed: {r.message}")
    return r


def hong_exponents(r: int, p: float):
    """beta_k and the outer exponents of Hong's law for a chain of length r."""

    def q(k):
        return 1.0 + (k - 1.0) * p

    beta = [q(2) if k == 0 else (2.0 + p) / q(k + 1) - 1.0 for k in range(r)]
    outer = [(q(k + 1) + p) / (q(k + 1) * beta[k]) for k in range(r)]
    return beta, outer


# The sampled laws below are shared by the NumPy peer (plain Python) and the Numba peer
# (register_jitable compiles them into its loop); without numba they are plain functions.
try:
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - the NumPy and SciPy peers run without numba
    def register_jitable(fn):
        return fn


@register_jitable
def spow(x, k):
    if x == 0.0:
        return 0.0
    return math.copysign(abs(x) ** k, x)


@register_jitable
def hong_implicit(z, gains, beta, outer, dt, roots):
    """Hong's law with its top level implicit: w = -l [[z_r + dt w]^b - [w_(r-1)]^b]^e,
    solved for u = -w / l with the same iteration as fahv's (linearly implicit start, or
    the linear extrapolation of the last two roots when it lies in the bracket; Halley
    steps; stop at the rounding floor or after a step below 1e-6 |u|). `roots` (two
    floats, 0 where there is none) carries the last two roots from sample to sample."""
    prev = 0.0
    r = len(gains)
    for k in range(r - 1):
        b = beta[k]
        prev = -gains[k] * spow(spow(z[k], b) - spow(prev, b), outer[k])
    l, b, e = gains[r - 1], beta[r - 1], outer[r - 1]
    zr, c = z[r - 1], spow(prev, b)
    zb = spow(zr, b)
    d = zb - c
    ue = spow(d, e)  # the explicit value brackets the root with 0
    if ue == 0.0:
        roots[0], roots[1] = 0.0, 0.0
        return 0.0
    lo, hi = min(0.0, ue), max(0.0, ue)
    kt = dt * l / zr
    u = ue / (1.0 + e * (ue / d) * zb * b * kt)
    predicted = 2.0 * roots[0] - roots[1]
    if roots[1] != 0.0 and lo < predicted < hi:
        u = predicted
    for _ in range(60):
        x = zr - dt * l * u
        pu, px = spow(u, 1.0 / e), spow(x, b)
        f = pu + c - px
        if abs(f) <= 4 * 2.220446049250313e-16 * (abs(pu) + abs(c) + abs(px)):
            break
        if f > 0.0:
            hi = u
        else:
            lo = u
        du = abs(pu) / abs(u) / e
        dx = dt * l * b * abs(px) / abs(x)
        d2 = du * (1.0 / e - 1.0) / u - dx * (b - 1.0) * kt * zr / x
        df = du + dx
        step = 2.0 * f * df / (2.0 * df * df - f * d2)
        if not (math.isfinite(step) and step * f * df > 0.0):
            step = f / df
        if abs(step) <= 1e-6 * abs(u):
            u -= step
            break
        new = u - step
        u = new if (lo < new < hi) else 0.5 * (lo + hi)
        if lo == hi:
            break
    roots[1], roots[0] = roots[0], u
    return -l * u


@register_jitable
def hong_explicit(z, gains, beta, outer):
    """Hong's law evaluated explicitly: w_(k+1) = -l_k [[z_k]^b_k - [w_k]^b_k]^e_k, w_0 = 0."""
    prev = 0.0
    for k in range(len(gains)):
        b = beta[k]
        prev = -gains[k] * spow(spow(z[k], b) - spow(prev, b), outer[k])
    return prev


@register_jitable
def smdo_explicit(z0, z1, z2, s, a, u, dt, k0, k1, k2):
    """Observer state after one explicit Euler step from sample s (a, u held over the
    interval), in the recursive form with k0, k1, k2 = lambda_0 L^(1/3), lambda_1 L^(1/2),
    lambda_2 L."""
    v0 = -k0 * spow(z0 - s, 2.0 / 3.0) + z1
    v1 = -k1 * spow(z1 - v0, 0.5) + z2
    sgn = 0.0 if z2 == v1 else math.copysign(1.0, z2 - v1)
    return z0 + dt * (v0 + a + u), z1 + dt * v1, z2 - dt * k2 * sgn


@register_jitable
def cubic_root(a, b, c):
    """Positive root of y^3 + a y^2 + b y = c (a, b > 0, c > 0): Newton from above."""
    y = min(c ** (1.0 / 3.0), math.sqrt(c / a), c / b)
    for _ in range(100):
        f = ((y + a) * y + b) * y - c
        df = (3.0 * y + 2.0 * a) * y + b
        if not (f > 0.0 and df > 0.0):
            break
        new = y - f / df
        if not new < y:
            break
        y = max(new, 0.0)
    return y


@register_jitable
def smdo_implicit(z0, z1, z2, s, a, u, dt, c0, c1, c2):
    """Observer state after the interval that ended with sample s (a, u held over it),
    by implicit Euler with the set-valued sign; c0, c1, c2 are the non-recursive gains
    lambda_0 L^(1/3), lambda_1 L^(1/2) c0^(1/2), lambda_2 L."""
    r = z0 - s + dt * (z1 + a + u) + dt * dt * z2
    dead = dt * dt * dt * c2
    if abs(r) <= dead:
        y, sgn = 0.0, r / dead
    else:
        y, sgn = cubic_root(dt * c0, dt * dt * c1, abs(r) - dead), math.copysign(1.0, r)
    z2 = z2 - dt * c2 * sgn
    return s + y * y * y * sgn, z1 + dt * (-c1 * y * sgn + z2), z2


def compare_trajectories(peer_states, peer_inputs, ref_states, ref_inputs):
    """Largest error of a peer against fahv, relative to each signal's largest magnitude
    over the run (signals that stay exactly zero in fahv must stay zero in the peer)."""
    worst = 0.0
    for a, b in ((peer_states, ref_states), (peer_inputs, ref_inputs)):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            raise ValueError(f"shape {a.shape} vs {b.shape}")
        for ra, rb in zip(a, b):
            scale = np.max(np.abs(rb))
            err = np.max(np.abs(ra - rb))
            worst = max(worst, err / scale if scale > 0 else (0.0 if err == 0 else np.inf))
    return worst

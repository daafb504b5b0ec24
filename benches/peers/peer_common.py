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

import importlib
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
        return int(round(self.duration / self.dt))


def case1_setup(duration: float | None = None, dt: float | None = None):
    """The Case 1 scenario as fahv runs it (fahv.scenarios.case1()), plus that scenario."""
    import fahv

    sc = fahv.scenarios.case1()
    if duration is not None:
        sc.duration = duration
    if dt is not None:
        sc.dt = dt
    n = sc.to_native()
    c = n["controller"]
    if (c["kind"] != "hosm_smdo" or c["lift"] != "filtered" or c["limits"] is not None or n["prefilter"]["order"] != 2
            or c["observer_step"] != "implicit" or c["law_step"] != "implicit"):
        raise ValueError("the peers implement hosm_smdo with the filtered elevator lift, no limits, 2nd-order prefilter, "
                         "implicit observer and top level of Hong's law")
    if any(m != 1.0 for m in n["uncertainty"]):
        raise ValueError("the peers implement the nominal plant")
    setup = Setup(
        p=vehicle_params.load(sc.vehicle if isinstance(sc.vehicle, str) else sc.vehicle.name),
        x0=np.array(n["initial_state"], dtype=float),
        u0=np.array(n["initial_inputs"], dtype=float),
        command=tuple(n["command"]),
        pf_omega=n["prefilter"]["omega"],
        pf_zeta=n["prefilter"]["zeta"],
        lam=tuple(c["lambda"]),
        gains_v=tuple(c["gains_V"]),
        gains_h=tuple(c["gains_h"]),
        p_hom=c["p"],
        smdo_L=c["smdo_L"],
        smdo_lambda=tuple(c["smdo_lambda"]),
        lift_tau=c["lift_tau"],
        dt=n["sim"]["dt"],
        duration=n["sim"]["duration"],
    )
    return setup, sc


def fahv_reference(duration: float):
    """fahv's own Case 1 over `duration`, every step recorded: what each peer must reproduce."""
    import fahv

    sc = fahv.scenarios.case1()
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

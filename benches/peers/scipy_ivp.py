"""Peer (a): the same closed loop with `scipy.integrate.solve_ivp` between samples: the
control is computed at each sample (as in fahv and the other peers) and held while
solve_ivp (DOP853, rtol 1e-11) integrates the plant, prefilters and error integrals over
[t_k, t_k + dt]. A sampled-data loop is how a SciPy user runs a digital controller."""

from __future__ import annotations

import numpy as np
import numpy_rk4
from peer_common import Setup


def make_step(rtol: float = 1e-11):
    from scipy.integrate import solve_ivp

    # Absolute tolerances per component: angles and rates ~1e-14, V and h and the
    # integrals ~1e-9 (their magnitudes are 1e4 to 1e5).
    atol = np.full(23, 1e-14)
    atol[[0, 4, 13, 14, 15, 17, 18, 19, 21, 22]] = 1e-9

    def step(rate, a, u, dt, wf, cf, cmd):
        sol = solve_ivp(lambda t, y: rate(y, u, wf, cf, cmd), (0.0, dt), a, method="DOP853",
                        rtol=rtol, atol=atol, first_step=dt)
        if not sol.success:
            raise RuntimeError(sol.message)
        return sol.y[:, -1]

    return step


def simulate(s: Setup, record: bool = True):
    return numpy_rk4.simulate(s, record=record, step=make_step())

"""Exact input-output linearization of the design model (paper eqs 2-3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np

from . import _core
from ._validate import number, vector
from .errors import TrimError
from .trim import trim
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle


@dataclass(frozen=True)
class IOLinearization:
    """V''' = f[0] + B[0] @ u, h'''' = f[1] + B[1] @ u, with u = (phi_c, delta_e)."""

    f: np.ndarray
    B: np.ndarray
    lower: dict

    def output_derivatives(self, u: Any) -> np.ndarray:
        return self.f + self.B @ vector(u, 2, "u")


def io_linearization(vehicle: Union[str, Vehicle], state: Any, frozen_delta_e: Optional[float] = None) -> IOLinearization:
    """f, B and the lower derivatives at the 13-element plant state (elastic states ignored).

    Parameters
    ----------
    vehicle : str or Vehicle
        A vehicle name or a loaded `Vehicle`.
    state : array_like, shape (13,)
        The plant state.
    frozen_delta_e : float, optional
        None drops the elevator's lift and drag from the design model (variant a); a
        number keeps them at that deflection (variant b).

    Returns
    -------
    IOLinearization
        f, B (V''' = f[0] + B[0] u, h'''' = f[1] + B[1] u) and the lower derivatives.
    """
    veh = load_vehicle(vehicle)
    x = vector(state, 13, "state")
    if frozen_delta_e is not None:
        frozen_delta_e = number(frozen_delta_e, "frozen_delta_e")
    f, B, lower = _core.io_linearize(veh._native, x, frozen_delta_e)
    return IOLinearization(f, B, dict(lower))


@dataclass(frozen=True)
class EnvelopeMap:
    V: np.ndarray
    h: np.ndarray
    det: np.ndarray
    cond: np.ndarray
    trimmed: np.ndarray

    def plot(self):
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        for ax, data, title in ((axes[0], np.log10(np.abs(self.det)), r"$\log_{10}|\det B|$"),
                                (axes[1], np.log10(self.cond), r"$\log_{10}\,\mathrm{cond}(B)$")):
            m = ax.pcolormesh(self.V, self.h / 1000, data.T, shading="auto")
            fig.colorbar(m, ax=ax)
            ax.set_xlabel("V [ft/s]")
            ax.set_ylabel("h [kft]")
            ax.set_title(title)
        fig.suptitle("Decoupling matrix B at level-flight trim (Remark 1 check)")
        return fig


def envelope_map(vehicle: Union[str, Vehicle], V: Sequence[float] = np.linspace(7000, 9000, 21),
                 h: Sequence[float] = np.linspace(75000, 95000, 21)) -> EnvelopeMap:
    """det B and cond B at level-flight trim over a (V, h) grid (Remark 1 of the paper).

    B does not depend on how the elevator's lift is treated: that lift does not vary with
    alpha or phi, the only states through which the inputs reach V'' and h'''.

    Parameters
    ----------
    vehicle : str or Vehicle
        A vehicle name or a loaded `Vehicle`.
    V, h : sequence of float
        The grid's speeds (ft/s) and altitudes (ft).

    Returns
    -------
    EnvelopeMap
        det B and cond B on the grid.
    """
    veh = load_vehicle(vehicle)
    V, h = np.asarray(V, float), np.asarray(h, float)
    det = np.full((V.size, h.size), np.nan)
    cond = np.full_like(det, np.nan)
    ok = np.zeros(det.shape, bool)
    for i, v in enumerate(V):
        for j, hh in enumerate(h):
            try:
                t = trim(veh, v, hh)
            except TrimError:
                continue
            B = _core.decoupling(veh._native, t.state, None)
            det[i, j] = np.linalg.det(B)
            cond[i, j] = np.linalg.cond(B)
            ok[i, j] = True
    return EnvelopeMap(V, h, det, cond, ok)

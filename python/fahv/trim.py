"""Level-flight trim (gamma = 0, Q = 0, all derivatives zero, modes at static deflection)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

from . import _core
from ._validate import number
from .plant import INPUT_NAMES, STATE_NAMES, Uncertainty, uncertainty_array
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle


@dataclass(frozen=True)
class Trim:
    vehicle: str
    V: float
    h: float
    state: np.ndarray
    inputs: np.ndarray
    residual: float
    iterations: int

    @property
    def alpha(self) -> float:
        return float(self.state[2])

    @property
    def phi(self) -> float:
        return float(self.inputs[0])

    @property
    def delta_e(self) -> float:
        return float(self.inputs[1])

    @property
    def eta(self) -> np.ndarray:
        return self.state[[7, 9, 11]]

    def as_dict(self) -> dict:
        d = {n: float(v) for n, v in zip(STATE_NAMES, self.state)}
        d.update({n: float(v) for n, v in zip(INPUT_NAMES, self.inputs)})
        d["residual"] = self.residual
        return d

    def __str__(self) -> str:
        return (
            f"trim of {self.vehicle} at V = {self.V} ft/s, h = {self.h} ft: "
            f"alpha = {np.degrees(self.alpha):.4f} deg, phi = {self.phi:.5f}, "
            f"delta_e = {np.degrees(self.delta_e):.4f} deg, residual = {self.residual:.1e}"
        )


def trim(vehicle: Union[str, Vehicle], V: float = 7710.0, h: float = 85000.0, uncertainty: Uncertainty = None) -> Trim:
    """Level-flight trim: alpha, phi, delta_e (and eta) by Newton with the exact Jacobian.

    Parameters
    ----------
    vehicle : str or Vehicle
        A vehicle name (see `fahv.vehicles`) or a loaded `Vehicle`.
    V : float
        Speed (ft/s, > 0).
    h : float
        Altitude (ft).
    uncertainty : mapping or sequence of float, optional
        Multipliers on C_L, C_D, C_M, C_T.

    Returns
    -------
    Trim
        The 13-element state, the inputs, the residual and the Newton iterations.

    Raises
    ------
    TrimError
        When no trim is found.
    InvalidInputError
        For malformed or non-finite numbers.

    Examples
    --------
    >>> import fahv
    >>> t = fahv.trim("parker2007", 7710.0, 85000.0)
    >>> t.residual < 1e-9
    True
    """
    veh = load_vehicle(vehicle)
    V, h = number(V, "V", positive=True), number(h, "h")
    state, inputs, residual, it = _core.trim(veh._native, V, h, uncertainty_array(uncertainty))
    return Trim(veh.name, V, h, state, inputs, residual, it)

"""The full (truth) plant: 13 states, 2 inputs, curve-fit forces."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Optional, Union

import numpy as np

from . import _core
from ._validate import vector
from .errors import InvalidInputError
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle

STATE_NAMES: tuple[str, ...] = tuple(_core.STATE_NAMES)
INPUT_NAMES: tuple[str, ...] = tuple(_core.INPUT_NAMES)
STATE_UNITS: tuple[str, ...] = (
    "ft/s", "rad", "rad", "rad/s", "ft", "-", "1/s",
    "ft slug^0.5", "ft slug^0.5/s", "ft slug^0.5", "ft slug^0.5/s", "ft slug^0.5", "ft slug^0.5/s",
)
UNCERTAINTY_KEYS: tuple[str, ...] = ("C_L", "C_D", "C_M", "C_T")

Uncertainty = Union[None, Mapping[str, float], Sequence[float], np.ndarray]


def uncertainty_array(unc: Uncertainty) -> Optional[np.ndarray]:
    """Multipliers on (C_L, C_D, C_M, C_T) from a dict (missing keys = 1) or a sequence."""
    if unc is None:
        return None
    if isinstance(unc, Mapping):
        unknown = set(unc) - set(UNCERTAINTY_KEYS)
        if unknown:
            raise InvalidInputError(f"uncertainty: unknown keys {sorted(unknown)}; expected {UNCERTAINTY_KEYS}",
                                    field="uncertainty")
        unc = [unc.get(k, 1.0) for k in UNCERTAINTY_KEYS]
    arr = vector(unc, 4, "uncertainty")
    if np.any(arr <= 0):
        raise InvalidInputError(f"uncertainty: multipliers must be > 0, got {arr.tolist()}", field="uncertainty")
    return arr


class Plant:
    """Derivatives and forces of the full plant of a vehicle.

    `updfcn(t, x, u, params)` follows python-control's `nlsys` convention, so
    `control.nlsys(plant.updfcn, states=plant.state_names, inputs=plant.input_names)` works.
    """

    state_names = STATE_NAMES
    input_names = INPUT_NAMES

    def __init__(self, vehicle: Union[str, Vehicle], uncertainty: Uncertainty = None) -> None:
        self.vehicle = load_vehicle(vehicle)
        self.uncertainty = uncertainty_array(uncertainty)

    def __repr__(self) -> str:
        return f"Plant({self.vehicle.name!r})"

    def derivatives(self, x: Any, u: Any) -> np.ndarray:
        """dx/dt at state `x` (13,) and inputs `u` = (phi_c, delta_e)."""
        return _core.derivatives(self.vehicle._native, vector(x, 13, "state"), vector(u, 2, "inputs"), self.uncertainty)

    def forces(self, x: Any, u: Any) -> dict[str, float]:
        """L, D, T (lbf/ft), M (lbf ft/ft), N1..N3 and qbar (psf)."""
        return _core.forces(self.vehicle._native, vector(x, 13, "state"), vector(u, 2, "inputs"), self.uncertainty)

    def updfcn(self, t: float, x: Any, u: Any, params: Optional[dict] = None) -> np.ndarray:
        return self.derivatives(x, u)

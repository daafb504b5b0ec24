"""Jacobian linearization of the full plant (exact, by dual numbers in the core)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from . import _core
from ._validate import vector
from .plant import INPUT_NAMES, STATE_NAMES, Uncertainty, uncertainty_array
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle

OUTPUT_NAMES = ("V", "h")


@dataclass(frozen=True)
class Linearization:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state: np.ndarray
    inputs: np.ndarray
    state_names: tuple = STATE_NAMES
    input_names: tuple = INPUT_NAMES
    output_names: tuple = OUTPUT_NAMES

    @property
    def eigenvalues(self) -> np.ndarray:
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, ev.real))]

    def to_control(self):
        """A python-control `StateSpace` (needs the optional `control` package)."""
        try:
            import control
        except ImportError:
            raise ImportError("to_control() needs python-control: pip install 'fahv[control]'") from None
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.state_names),
                          inputs=list(self.input_names), outputs=list(self.output_names))


def linearize(vehicle: Union[str, Vehicle], state: Any, inputs: Any, uncertainty: Uncertainty = None) -> Linearization:
    """Jacobian linearization of the full plant at any state and input.

    Parameters
    ----------
    vehicle : str or Vehicle
        A vehicle name or a loaded `Vehicle`.
    state : array_like, shape (13,)
        State, in the order of `fahv.STATE_NAMES`.
    inputs : array_like, shape (2,)
        Inputs (phi_c, delta_e [rad]).
    uncertainty : mapping or sequence of float, optional
        Multipliers on C_L, C_D, C_M, C_T.

    Returns
    -------
    Linearization
        A (13 x 13), B (13 x 2), C, D with the outputs V and h.
    """
    veh = load_vehicle(vehicle)
    x, u = vector(state, 13, "state"), vector(inputs, 2, "inputs")
    A, B, C, D = _core.linearize(veh._native, x, u, uncertainty_array(uncertainty))
    return Linearization(A, B, C, D, x, u)

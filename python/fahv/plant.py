"""The full (truth) plant: 13 states, 2 inputs, curve-fit forces."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Optional, Union

import numpy as np

from . import _core
from ._validate import vector
from .errors import DomainError, InvalidInputError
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


ENVELOPE_KEYS: tuple[str, ...] = ("V_min", "V_max", "h_min", "h_max", "alpha_min", "alpha_max")


def domain_violation(envelope: Mapping[str, float], x: np.ndarray) -> Optional[str]:
    """Why the state `x` is outside the model's envelope (None inside): the step loop's test
    (V, h and alpha strictly inside their ranges; the state finite), with its wording."""
    if not np.all(np.isfinite(x)):
        i = int(np.flatnonzero(~np.isfinite(x))[0])
        return f"state {STATE_NAMES[i]} is not finite"
    e = envelope
    V, h, a = float(x[0]), float(x[4]), float(x[2])
    if not e["V_min"] < V < e["V_max"]:
        return f"V = {V:.3f} ft/s left the model's range [{e['V_min']:g}, {e['V_max']:g}]"
    if not e["h_min"] < h < e["h_max"]:
        return f"h = {h:.3f} ft left the model's range [{e['h_min']:g}, {e['h_max']:g}]"
    if not e["alpha_min"] < a < e["alpha_max"]:
        return (f"alpha = {np.degrees(a):.3f} deg left the model's range "
                f"[{np.degrees(e['alpha_min']):.2f}, {np.degrees(e['alpha_max']):.2f}] deg")
    return None


class Plant:
    """Derivatives and forces of the full (truth) plant of a vehicle.

    Parameters
    ----------
    vehicle : str or Vehicle
        A vehicle name (see `fahv.vehicles`) or a loaded `Vehicle`.
    uncertainty : mapping or sequence of float, optional
        Multipliers on C_L, C_D, C_M, C_T (eq 4); a dict may leave keys out (= 1).

    Notes
    -----
    The state is `fahv.STATE_NAMES` (13 states, ft, slug, s, rad), the inputs
    `fahv.INPUT_NAMES` (phi_c, delta_e in rad). `derivatives` and `updfcn` refuse states
    outside the vehicle's envelope (`envelope`), as the simulation loop does, raising
    `DomainError`: the curve fits are meaningless there. `to_nlsys` gives the plant as a
    python-control `NonlinearIOSystem`.

    Examples
    --------
    >>> import fahv
    >>> plant = fahv.Plant("parker2007")
    >>> t = fahv.trim("parker2007")
    >>> bool(abs(plant.derivatives(t.state, t.inputs)[0]) < 1e-6)
    True
    """

    state_names = STATE_NAMES
    input_names = INPUT_NAMES

    def __init__(self, vehicle: Union[str, Vehicle], uncertainty: Uncertainty = None) -> None:
        self.vehicle = load_vehicle(vehicle)
        self.uncertainty = uncertainty_array(uncertainty)

    def __repr__(self) -> str:
        return f"Plant({self.vehicle.name!r})"

    @property
    def envelope(self) -> dict[str, float]:
        """The model's domain: V_min, V_max (ft/s), h_min, h_max (ft), alpha_min, alpha_max (rad)."""
        p = self.vehicle._native.parameters()
        return {k: float(p[k]) for k in ENVELOPE_KEYS}

    def check_domain(self, x: Any) -> None:
        """Raise `DomainError` unless the state `x` is inside the envelope (as the loop tests)."""
        why = domain_violation(self.envelope, vector(x, 13, "state"))
        if why is not None:
            raise DomainError(f"state: {why}", field="state")

    def derivatives(self, x: Any, u: Any, check_domain: bool = True, uncertainty: Uncertainty = None) -> np.ndarray:
        """dx/dt of the full plant.

        Parameters
        ----------
        x : array_like, shape (13,)
            State, in the order of `fahv.STATE_NAMES`.
        u : array_like, shape (2,)
            Inputs (phi_c, delta_e [rad]).
        check_domain : bool
            Raise `DomainError` when `x` is outside the envelope (default), as the
            simulation loop stops there; False evaluates the curve fits anyway.
        uncertainty : mapping or sequence of float, optional
            Multipliers overriding the plant's own for this call.

        Returns
        -------
        numpy.ndarray, shape (13,)

        Raises
        ------
        InvalidInputError
            For a malformed or non-finite `x` or `u`.
        DomainError
            For a state outside the envelope (with ``check_domain=True``).
        """
        x, u = vector(x, 13, "state"), vector(u, 2, "inputs")
        if check_domain:
            self.check_domain(x)
        unc = self.uncertainty if uncertainty is None else uncertainty_array(uncertainty)
        return _core.derivatives(self.vehicle._native, x, u, unc)

    def forces(self, x: Any, u: Any) -> dict[str, float]:
        """Forces and moments at `x`, `u`: L, D, T (lbf/ft), M (lbf ft/ft), N1..N3 and qbar (psf)."""
        return _core.forces(self.vehicle._native, vector(x, 13, "state"), vector(u, 2, "inputs"), self.uncertainty)

    def updfcn(self, t: float, x: Any, u: Any, params: Optional[dict] = None) -> np.ndarray:
        """python-control's update function: `derivatives` with the multipliers in `params`
        (keys C_L, C_D, C_M, C_T; missing keys: the plant's own). Checks the envelope."""
        return self.derivatives(x, u, uncertainty=self._params_uncertainty(params))

    def _params_uncertainty(self, params: Optional[Mapping]) -> Optional[np.ndarray]:
        if not params:
            return None
        base = self.uncertainty if self.uncertainty is not None else np.ones(4)
        known = {k: v for k, v in params.items() if k in UNCERTAINTY_KEYS}
        return uncertainty_array({k: known.get(k, base[i]) for i, k in enumerate(UNCERTAINTY_KEYS)})

    def to_nlsys(self, params: Optional[Mapping[str, float]] = None, name: Optional[str] = None):
        """The plant as a python-control `NonlinearIOSystem` (needs ``fahv[control]``).

        Parameters
        ----------
        params : mapping of str to float, optional
            Default values of the system's parameters C_L, C_D, C_M, C_T (the eq 4
            multipliers; default: the plant's own, else 1). Each simulation may override
            them (``control.input_output_response(sys, T, U, X0, params={"C_L": 1.1})``).
        name : str, optional
            The system's name (default: the vehicle's).

        Returns
        -------
        control.NonlinearIOSystem
            States and outputs named `fahv.STATE_NAMES` (the output is the full state),
            inputs `fahv.INPUT_NAMES`. Its update function raises `DomainError` for a state
            outside the envelope rather than returning the curve fits' extrapolation.

        Raises
        ------
        InvalidInputError
            For an unknown parameter name or a multiplier <= 0.
        ImportError
            Without python-control.

        Examples
        --------
        >>> import fahv
        >>> sys = fahv.Plant("parker2007").to_nlsys()
        >>> sys.nstates, sys.ninputs, sorted(sys.params)
        (13, 2, ['C_D', 'C_L', 'C_M', 'C_T'])
        """
        try:
            import control
        except ImportError:
            raise ImportError("to_nlsys() needs python-control: pip install 'fahv[control]'") from None
        base = self.uncertainty if self.uncertainty is not None else np.ones(4)
        defaults = {k: float(base[i]) for i, k in enumerate(UNCERTAINTY_KEYS)}
        if params is not None:
            if not isinstance(params, Mapping):
                raise InvalidInputError(f"params: expected a mapping, got {type(params).__name__}", field="params")
            unknown = set(params) - set(UNCERTAINTY_KEYS)
            if unknown:
                raise InvalidInputError(f"params: unknown keys {sorted(unknown)}; expected {UNCERTAINTY_KEYS}",
                                        field="params")
            defaults.update({k: float(v) for k, v in params.items()})
            uncertainty_array(defaults)  # > 0 and finite

        def outfcn(t, x, u, params):
            return np.asarray(x, dtype=float)

        return control.nlsys(self.updfcn, outfcn, states=list(STATE_NAMES), inputs=list(INPUT_NAMES),
                             outputs=list(STATE_NAMES), params=defaults, name=name or self.vehicle.name)

"""Controllers for `fahv.simulate(scenario, controller=...)` and `fahv.Simulator`.

A controller is any callable ``fn(t, x, ref) -> (phi_c, delta_e)``, called once per sample
(the inputs are held over the step, zero-order hold): ``t`` the time in s, ``x`` the 13
measured states (NumPy array, order `fahv.STATE_NAMES`), ``ref`` a dict with the reference
at ``t`` (``V_d``, ``V_d_dot``, ... ``V_d_ddddot``, ``h_d``, ... ``h_d_ddddot``, the keys
of `SimulationResult.references`) and the loop's error integrals ``int_e_V`` and
``int_e_h`` (integrals of V - V_d and h - h_d since t = 0). The scenario's
``controller_options.limits`` clamp what it returns; a non-finite output ends the run with
``success=False`` and a message; an exception raised inside it stops the run and is
re-raised to the caller.

The built-in laws are here as components with the same ``update(t, x, ref)``, so a user
law can wrap or blend them: ``HosmSmdo(scenario).update`` is itself a controller and,
given the loop's ``ref``, reproduces the built-in run's states and inputs bitwise.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from . import _core
from .errors import InvalidInputError
from .scenario import Scenario


class BuiltinLaw:
    """A built-in law of `scenario` (its gains, limits, design model and dt), stepped once
    per `update` call. Keep one instance per run: it holds the observer's state."""

    kind: str | None = None

    def __init__(self, scenario: Scenario):
        if not isinstance(scenario, Scenario):
            raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}",
                                    field="scenario")
        if self.kind is not None:
            scenario = dataclasses.replace(scenario, controller=self.kind)
        self.scenario = scenario
        self._native = _core.BuiltinLaw(*scenario.native_args())

    def update(self, t: float, x: np.ndarray, ref: Mapping[str, float]) -> tuple[float, float]:
        """One sample: (phi_c, delta_e). Without ``int_e_V``/``int_e_h`` in `ref` the law
        integrates the errors itself (forward Euler over dt)."""
        return self._native.update(float(t), np.ascontiguousarray(x, dtype=float), ref)

    __call__ = update

    @property
    def d_hat(self) -> tuple[float, float]:
        """The observer's disturbance estimates at the last update (0 without observer)."""
        return self._native.d_hat

    @property
    def surface(self) -> tuple[float, float]:
        """The law's switching variables at the last update."""
        return self._native.surface


class HosmSmdo(BuiltinLaw):
    """The paper's continuous HOSM with the sliding-mode disturbance observer."""

    kind = "hosm_smdo"


class Hosm(BuiltinLaw):
    """The paper's HOSM without the observer."""

    kind = "hosm"


class SmcSat(BuiltinLaw):
    """Traditional sliding-mode control, saturated reaching law."""

    kind = "smc_sat"


class SmcSign(BuiltinLaw):
    """Traditional sliding-mode control, sign reaching law."""

    kind = "smc_sign"


def controller_name(controller, scenario) -> str:
    """What ran, for labels: the scenario's law, a component's kind, or the user's function."""
    if controller is None:
        return scenario.controller
    if isinstance(controller, BuiltinLaw):
        return controller.kind
    name = getattr(controller, "__name__", None) or type(controller).__name__
    return f"user controller {name}"


def as_callable(controller):
    """The callable the loop calls: `controller` itself, or its ``update`` method."""
    if controller is None or callable(controller):
        return controller
    update = getattr(controller, "update", None)
    if callable(update):
        return update
    raise InvalidInputError(
        f"controller: expected a callable fn(t, x, ref) or an object with update(t, x, ref), "
        f"got {type(controller).__name__}", field="controller")

"""`fahv.Simulator`: a closed-loop run taken a step at a time, on the loop `fahv.simulate` runs."""

from __future__ import annotations

import math
import time

import numpy as np

from . import _core
from .controllers import as_callable, controller_name
from .errors import InvalidInputError
from .result import SimulationResult
from .scenario import Scenario


class Simulator:
    """A run of `scenario` that you step: ``sim.step()`` advances one dt, ``sim.run(until)``
    to a time. Stepping to the end gives bitwise the result of
    ``fahv.simulate(scenario, controller)``; `run` past the scenario's duration moves the
    horizon and continues with the same prefilter, observer and clock.

    `controller` as in `fahv.simulate` (None: the scenario's built-in law); a
    `fahv.controllers.CFunction` is stepped with the GIL released.
    """

    def __init__(self, scenario: Scenario, controller=None):
        if not isinstance(scenario, Scenario):
            raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}",
                                    field="scenario")
        self.scenario = scenario
        spec, truth, design = scenario.native_args()
        self._k_ec = truth.parameters()["k_ec"]
        self._native = _core.Simulator(spec, truth, design, as_callable(controller))
        self._controller = controller_name(controller, scenario)
        self._wall = 0.0

    @property
    def t(self) -> float:
        """Time now, s."""
        return self._native.t

    @property
    def state(self) -> np.ndarray:
        """The plant's 13 states now (a copy)."""
        return self._native.state

    @property
    def reference(self) -> dict:
        """The reference now, as a controller's ``ref`` gets it."""
        return self._native.reference

    @property
    def message(self) -> str | None:
        """Why the run stopped (failure), or None while it can go on."""
        return self._native.stopped

    def step(self, u=None) -> bool:
        """Advance one dt. `u` = (phi_c, delta_e) replaces the controller's output at this
        sample (through the limits). Returns False when the run is at its end or failed;
        an exception of the controller is re-raised."""
        if u is not None:
            u = tuple(float(v) for v in u)
        t0 = time.perf_counter()
        more = self._native.step(u)
        self._wall += time.perf_counter() - t0
        return more

    def run(self, until: float | None = None) -> bool:
        """Step to time `until` (default: the scenario's duration; a later time moves the
        end there). Returns False when the run failed or had already ended there."""
        dt = self.scenario.dt
        until = self.scenario.duration if until is None else float(until)
        if not math.isfinite(until):
            raise InvalidInputError(f"until: must be finite, got {until}", field="until")
        q = until / dt
        steps = round(q) if abs(q - round(q)) <= 1e-9 * max(q, 1.0) else math.floor(q)
        t0 = time.perf_counter()
        more = self._native.run(max(int(steps), 0))
        self._wall += time.perf_counter() - t0
        return more

    def result(self) -> SimulationResult:
        """The recorded signals and metrics so far (the run can go on)."""
        res = SimulationResult.from_native(self._native.result(), self.scenario, self._wall, self._k_ec)
        res.controller = self._controller
        return res

    def __repr__(self) -> str:
        k, n = self._native.steps
        return f"<Simulator {getattr(self.scenario, 'name', '?')}: t = {self.t:g} s, step {k} of {n}>"

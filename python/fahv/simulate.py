"""`fahv.simulate`: run one scenario in the Rust core (GIL released, Ctrl-C honoured)."""

from __future__ import annotations

import copy
import time

from . import _core
from .errors import InvalidInputError
from .result import SimulationResult
from .scenario import Scenario


def simulate(scenario: Scenario) -> SimulationResult:
    """Run the closed loop of `scenario` and return its recorded signals and metrics.

    Parameters
    ----------
    scenario : Scenario
        Vehicle, design model, commands, controller, step size, uncertainty.

    Returns
    -------
    SimulationResult
        A run that leaves the model's domain returns ``success=False`` with the reason
        and the data up to that point.

    Raises
    ------
    InvalidInputError
        For invalid settings (the message and ``.field`` name the field).

    Examples
    --------
    >>> import fahv
    >>> res = fahv.simulate(fahv.scenarios.case1().copy(duration=2.0))
    >>> res.success
    True
    """
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}", field="scenario")
    # The result keeps its own copy of the scenario that ran (taken before the run).
    scenario = copy.deepcopy(scenario)
    spec, truth, design = scenario.native_args()
    t0 = time.perf_counter()
    out = _core.simulate(spec, truth, design)
    k_ec = truth.parameters()["k_ec"]
    return SimulationResult.from_native(out, scenario, time.perf_counter() - t0, k_ec)

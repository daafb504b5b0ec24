"""`fahv.simulate`: run one scenario in the Rust core (GIL released, Ctrl-C honoured)."""

from __future__ import annotations

import copy
import time

from . import _core
from .controllers import as_callable, controller_name
from .errors import InvalidInputError
from .result import SimulationResult
from .scenario import Scenario


def simulate(scenario: Scenario, controller=None) -> SimulationResult:
    """Run the closed loop of `scenario` and return its recorded signals and metrics.

    `controller` replaces the scenario's built-in law: a callable
    ``fn(t, x, ref) -> (phi_c, delta_e)`` called once per sample, or an object with such an
    ``update`` method (`fahv.controllers`); see `fahv.controllers` for its arguments. Its
    outputs pass ``controller_options.limits``; the recorded sliding variables, surfaces and
    disturbance estimates are NaN (a user law has none). An exception it raises is re-raised
    here; a non-finite output ends the run with ``success=False``. The run then holds the
    GIL (the controller needs it); the built-in law's run releases it.

    A compiled C-ABI function wrapped as `fahv.controllers.CFunction` runs from the loop
    without the GIL, at native speed; a nonzero code it returns ends the run with
    ``success=False`` and a message naming the code and the time.

    Parameters
    ----------
    scenario : Scenario
        Vehicle, design model, commands, controller, step size, uncertainty.
    controller : callable, object with ``update``, or CFunction, optional
        A user law replacing the scenario's built-in one (see above).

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
    fn = as_callable(controller)
    # The result keeps its own copy of the scenario that ran (taken before the run).
    scenario = copy.deepcopy(scenario)
    spec, truth, design = scenario.native_args()
    t0 = time.perf_counter()
    out = _core.simulate(spec, truth, design, fn)
    k_ec = truth.parameters()["k_ec"]
    res = SimulationResult.from_native(out, scenario, time.perf_counter() - t0, k_ec)
    res.controller = controller_name(controller, scenario)
    return res

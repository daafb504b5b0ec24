"""The paper's cases as editable scenarios.

By default they run the paper's setup: a flexible truth plant (`parker2007-flex`, Parker's
rigid fit with the elastic couplings of fahv's first-principles model, docs/physics-model.md)
controlled by a law designed on the rigid model (`parker2007`). Any other truth runs with
itself as the design model (`case1("parker2007")` is the rigid setup).
"""

from __future__ import annotations

from typing import Optional, Union

from .errors import UnknownNameError
from .scenario import Scenario
from .vehicle import Vehicle

#: The paper's truth plant and the model its controller is designed on.
TRUTH, DESIGN = "parker2007-flex", "parker2007"


def _paper_setup(name: str, vehicle: Union[str, Vehicle], design: Optional[Union[str, Vehicle]],
                 **fields) -> Scenario:
    if design is None and isinstance(vehicle, str) and vehicle == TRUTH:
        design = DESIGN
    return Scenario(name=name, vehicle=vehicle, design_vehicle=design, **fields)


def case1(vehicle: Union[str, Vehicle] = TRUTH, design_vehicle: Optional[Union[str, Vehicle]] = None) -> Scenario:
    """Case 1 (Figs 2-4): from trim at 7710 ft/s, 85 000 ft, +100 ft/s and +2000 ft steps
    through the prefilter, continuous HOSM + SMDO, nominal aerodynamics, 300 s at 1 ms."""
    return _paper_setup("case1", vehicle, design_vehicle)


def case2(vehicle: Union[str, Vehicle] = TRUTH, design_vehicle: Optional[Union[str, Vehicle]] = None) -> Scenario:
    """Case 2 (Fig 5): Case 1 under aerodynamic uncertainty; `fahv.monte_carlo` draws the
    multipliers of eq (4) per run."""
    return _paper_setup("case2", vehicle, design_vehicle)


def case3(vehicle: Union[str, Vehicle] = TRUTH, design_vehicle: Optional[Union[str, Vehicle]] = None) -> Scenario:
    """Case 3 (Fig 6): the traditional sign-function SMC on the same manoeuvre."""
    return _paper_setup("case3", vehicle, design_vehicle, controller="smc_sign")


CASES = {"case1": case1, "case2": case2, "case3": case3}


def get(name: str, vehicle: Union[str, Vehicle] = TRUTH) -> Scenario:
    try:
        return CASES[name](vehicle)
    except KeyError:
        raise UnknownNameError(f"scenario: unknown scenario {name!r}; expected one of {sorted(CASES)}",
                               field="scenario") from None

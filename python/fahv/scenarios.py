"""The paper's cases as editable scenarios."""

from __future__ import annotations

from typing import Union

from .errors import UnknownNameError
from .scenario import Scenario
from .vehicle import Vehicle


def case1(vehicle: Union[str, Vehicle] = "parker2007") -> Scenario:
    """Case 1 (Figs 2-4): from trim at 7710 ft/s, 85 000 ft, +100 ft/s and +2000 ft steps
    through the prefilter, continuous HOSM + SMDO, nominal aerodynamics, 300 s at 1 ms."""
    return Scenario(name="case1", vehicle=vehicle)


def case2(vehicle: Union[str, Vehicle] = "parker2007") -> Scenario:
    """Case 2 (Fig 5): Case 1 under aerodynamic uncertainty; `fahv.monte_carlo` draws the
    multipliers of eq (4) per run."""
    return Scenario(name="case2", vehicle=vehicle)


def case3(vehicle: Union[str, Vehicle] = "parker2007") -> Scenario:
    """Case 3 (Fig 6): the traditional sign-function SMC on the same manoeuvre."""
    return Scenario(name="case3", vehicle=vehicle, controller="smc_sign")


CASES = {"case1": case1, "case2": case2, "case3": case3}


def get(name: str, vehicle: Union[str, Vehicle] = "parker2007") -> Scenario:
    try:
        return CASES[name](vehicle)
    except KeyError:
        raise UnknownNameError(f"scenario: unknown scenario {name!r}; expected one of {sorted(CASES)}",
                               field="scenario") from None

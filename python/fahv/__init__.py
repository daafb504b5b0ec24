"""fahv: simulation and continuous HOSM control of a flexible air-breathing hypersonic vehicle.

Implements Wang, Zong, Su & Tian, ISA Transactions 53 (2014) 690-698, on a Rust core.
"""

from . import errors, scenarios
from . import export, report, scenario_file  # noqa: E402  (CLI/report/export, issue 8)
from .scenario_file import load_scenario
from ._core import __version__
from .compare import Comparison, compare
from .errors import (
    DomainError,
    FahvError,
    InternalError,
    InvalidInputError,
    SingularMatrixError,
    TrimError,
    UnknownNameError,
    VehicleFileError,
)
from .iolin import IOLinearization, envelope_map, io_linearization
from .linearize import Linearization, linearize
from .montecarlo import Campaign, CampaignInterrupted, monte_carlo
from .plant import INPUT_NAMES, STATE_NAMES, Plant
from .result import SimulationResult
from .scenario import CONTROLLERS, ControllerOptions, Scenario
from .simulate import simulate
from .trim import Trim, trim
from .vehicle import Vehicle, vehicle, vehicles

__all__ = [
    "__version__",
    "CONTROLLERS",
    "Campaign",
    "CampaignInterrupted",
    "Comparison",
    "ControllerOptions",
    "DomainError",
    "FahvError",
    "INPUT_NAMES",
    "IOLinearization",
    "InternalError",
    "InvalidInputError",
    "Linearization",
    "Plant",
    "STATE_NAMES",
    "Scenario",
    "SimulationResult",
    "SingularMatrixError",
    "Trim",
    "TrimError",
    "UnknownNameError",
    "Vehicle",
    "VehicleFileError",
    "envelope_map",
    "compare",
    "errors",
    "export",
    "load_scenario",
    "report",
    "scenario_file",
    "io_linearization",
    "linearize",
    "monte_carlo",
    "scenarios",
    "simulate",
    "trim",
    "vehicle",
    "vehicles",
]

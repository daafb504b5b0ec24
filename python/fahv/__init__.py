"""fahv: simulation and continuous HOSM control of a flexible air-breathing hypersonic vehicle.

Implements Wang, Zong, Su & Tian, ISA Transactions 53 (2014) 690-698, on a Rust core.
"""

from . import controllers, errors, export, report, scenario_file, scenarios
from ._core import __version__
from .compare import Comparison, compare
from .disturbances import Profile
from .errors import (
    CampaignStoreError,
    DomainError,
    FahvError,
    InternalError,
    InvalidInputError,
    ScenarioFileError,
    ScenarioValueError,
    SingularMatrixError,
    TrimError,
    UnknownNameError,
    VehicleFileError,
)
from .iolin import IOLinearization, envelope_map, io_linearization
from .limits import limits, set_limits
from .linearize import Linearization, linearize
from .montecarlo import Campaign, CampaignInterrupted, monte_carlo
from .plant import INPUT_NAMES, STATE_NAMES, Plant
from .reference import Reference
from .result import SimulationResult
from .scenario import ACTUATOR_DEFAULTS, CONTROLLERS, ControllerOptions, Scenario
from .scenario_file import load_scenario
from .simulate import simulate
from .simulator import Simulator
from .sweep import sweep
from .trim import Trim, trim
from .vehicle import Vehicle, vehicle, vehicles

__all__ = [
    "ACTUATOR_DEFAULTS",
    "CONTROLLERS",
    "INPUT_NAMES",
    "STATE_NAMES",
    "Campaign",
    "CampaignInterrupted",
    "CampaignStoreError",
    "Comparison",
    "ControllerOptions",
    "DomainError",
    "FahvError",
    "IOLinearization",
    "InternalError",
    "InvalidInputError",
    "Linearization",
    "Plant",
    "Profile",
    "Reference",
    "Scenario",
    "ScenarioFileError",
    "ScenarioValueError",
    "SimulationResult",
    "Simulator",
    "SingularMatrixError",
    "Trim",
    "TrimError",
    "UnknownNameError",
    "Vehicle",
    "VehicleFileError",
    "__version__",
    "compare",
    "controllers",
    "envelope_map",
    "errors",
    "export",
    "io_linearization",
    "limits",
    "linearize",
    "load_scenario",
    "monte_carlo",
    "report",
    "scenario_file",
    "scenarios",
    "set_limits",
    "simulate",
    "sweep",
    "trim",
    "vehicle",
    "vehicles",
]

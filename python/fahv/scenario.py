"""An editable description of one closed-loop run: vehicle, initial trim, commands,
controller, step size, uncertainty. Plain data: it pickles and ships to other processes."""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from . import _core
from .disturbances import disturbances_spec
from .errors import FahvError, InvalidInputError
from .reference import reference_spec
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle

CONTROLLERS: tuple[str, ...] = tuple(_core.CONTROLLERS)

# Every field and default is the core's scenario schema (crates/fahv-core/src/schema);
# tests/test_scenario_schema.py checks that these classes list exactly its fields.
_DEFAULTS: dict = _core.scenario_defaults()
_OPTIONS: dict = _DEFAULTS["controller_options"]
#: The elevator actuator's parameters where a scenario's `actuator` leaves them out (fahv's
#: example values; the paper has no elevator actuator).
ACTUATOR_DEFAULTS: dict = _core.normalize_scenario({"actuator": {}})["actuator"]


def _default(table: dict, key: str) -> Any:
    v = table[key]
    if isinstance(v, list):
        return tuple(v)
    if isinstance(v, dict):
        return field(default_factory=lambda: copy.deepcopy(v))
    return v


@dataclass
class ControllerOptions:
    """Gains of all controllers. Defaults: the paper's (§4) with fahv's choices where the
    paper is silent (docs/paper-deviations.md)."""

    lambda_V: float = _default(_OPTIONS, "lambda_V")
    lambda_h: float = _default(_OPTIONS, "lambda_h")
    gains_V: tuple = _default(_OPTIONS, "gains_V")
    gains_h: tuple = _default(_OPTIONS, "gains_h")
    p: float = _default(_OPTIONS, "p")
    smdo_L: float = _default(_OPTIONS, "smdo_L")
    smdo_lambda: tuple = _default(_OPTIONS, "smdo_lambda")
    #: "implicit" (default): the observer by implicit Euler with the set-valued sign, and
    #: the top level of Hong's law at the top state the sample leads to; neither adds
    #: chattering at a fixed step. "explicit": the textbook explicit evaluation (D22).
    observer_step: str = _default(_OPTIONS, "observer_step")
    law_step: str = _default(_OPTIONS, "law_step")
    #: "filtered": the design model keeps the elevator lift at a low-pass of the commanded
    #: delta_e (time constant lift_tau); "removed": Parker 2007's simplification.
    elevator_lift: str = _default(_OPTIONS, "elevator_lift")
    lift_tau: float = _default(_OPTIONS, "lift_tau")
    smc_lambda: tuple = _default(_OPTIONS, "smc_lambda")
    #: Reaching gains above the largest |Delta_i| the observer sees under the eq (4) box
    #: after the first 5 s of Case 1 (0.22 and 7.1): docs/paper-deviations.md D19.
    smc_k: tuple = _default(_OPTIONS, "smc_k")
    smc_boundary: tuple = _default(_OPTIONS, "smc_boundary")
    #: None, or {"phi_c": (lo, hi), "delta_e": (lo, hi)} (rad for delta_e).
    limits: Optional[dict] = _default(_OPTIONS, "limits")
    #: hosm_red (an extension beyond the paper): bounds L on |Delta''| of its V and h
    #: differentiators (docs/paper-deviations.md E1).
    red_L: tuple = _default(_OPTIONS, "red_L")
    #: hosm_red: low-pass time constants (s) of the measured lower model errors and of the
    #: disturbance estimate.
    red_tau: tuple = _default(_OPTIONS, "red_tau")
    #: hosm_red: "accelerations" (the default): the design model with the accelerations of V,
    #: gamma and Q that linear observers of the measured states find missing, the paper's
    #: observer taking the rest at the top of each chain; or "differentiators": Levant
    #: differentiators of the measured V and h (red_L, red_tau above) (E1).
    red_chains: str = _default(_OPTIONS, "red_chains")
    #: hosm_red with "accelerations": the observers' bandwidths (rad/s) for V, gamma and Q.
    red_omega: tuple = _default(_OPTIONS, "red_omega")


@dataclass
class Scenario:
    """One closed-loop run. Edit any attribute, then `fahv.simulate(scenario)`."""

    #: A label for the run (results, reports); never a path.
    name: str = _default(_DEFAULTS, "name")
    vehicle: Union[str, Vehicle] = _default(_DEFAULTS, "vehicle")
    #: The controller's design model; None means the nominal `vehicle`.
    design_vehicle: Union[str, Vehicle, None] = _default(_DEFAULTS, "design_vehicle")
    #: Initial level-flight trim point (ft/s, ft) of the nominal plant.
    V0: float = _default(_DEFAULTS, "V0")
    h0: float = _default(_DEFAULTS, "h0")
    #: Optional override of the 13-element initial state (and the initial inputs).
    initial_state: Optional[Any] = _default(_DEFAULTS, "initial_state")
    initial_inputs: Optional[Any] = _default(_DEFAULTS, "initial_inputs")
    #: Step commands applied at t = 0 (ft/s, ft).
    dV: float = _default(_DEFAULTS, "dV")
    dh: float = _default(_DEFAULTS, "dh")
    controller: str = _default(_DEFAULTS, "controller")
    controller_options: ControllerOptions = field(default_factory=ControllerOptions)
    #: Prefilter of the step commands: omega (rad/s), zeta, order 2 (paper) or 4.
    prefilter: dict = _default(_DEFAULTS, "prefilter")
    dt: float = _default(_DEFAULTS, "dt")
    duration: float = _default(_DEFAULTS, "duration")
    #: Keep every n-th sample in the result (metrics always use every step).
    record_every: int = _default(_DEFAULTS, "record_every")
    #: Multipliers on C_L, C_D, C_M, C_T of the truth plant (eq. 4: each in [0.9, 1.1]).
    uncertainty: dict = _default(_DEFAULTS, "uncertainty")
    #: Truth-plant mass and pitch inertia factors (the design model keeps the nominal ones).
    mass_scale: float = _default(_DEFAULTS, "mass_scale")
    inertia_scale: float = _default(_DEFAULTS, "inertia_scale")
    #: Monte-Carlo dispersions beyond eq (4), uniform half-widths: "V0" (ft/s), "h0" (ft),
    #: "mass" and "inertia" (relative, < 1). Each run draws them from its own (seed, run) stream.
    dispersions: dict = _default(_DEFAULTS, "dispersions")
    #: Metric windows (s), settling threshold of the sliding variables, high-pass cut-off (Hz).
    tracking_from: float = _default(_DEFAULTS, "tracking_from")
    chatter_from: float = _default(_DEFAULTS, "chatter_from")
    final_window: float = _default(_DEFAULTS, "final_window")
    settle_eps: float = _default(_DEFAULTS, "settle_eps")
    highpass_hz: float = _default(_DEFAULTS, "highpass_hz")
    #: The command: a `fahv.Reference` (`Reference.step()`, the paper's, is the default;
    #: `Reference.table`, `Reference.function`) or its plain data ({"kind": "step"}).
    reference: Any = _default(_DEFAULTS, "reference")
    #: Disturbance profiles (`fahv.Profile`, or {"timepts": [...], "values": [...]}) by
    #: channel: "V" (ft/s^2 on V'), "gamma" (rad/s on gamma'), "Q" (rad/s^2 on Q'), "gust"
    #: (vertical gust, ft/s); absent or None is zero.
    disturbances: dict = _default(_DEFAULTS, "disturbances")
    #: None (the paper's: the elevator follows the command at once), or a second-order
    #: actuator {"omega": rad/s, "zeta", "rate_limit": rad/s, "position": (lo, hi) rad}; keys
    #: left out take the defaults of `fahv.ACTUATOR_DEFAULTS`.
    actuator: Optional[dict] = _default(_DEFAULTS, "actuator")
    #: What the controller measures: {"delay": s (whole steps), "noise": {state name: sigma},
    #: "seed": int}; ideal by default.
    sensor: dict = _default(_DEFAULTS, "sensor")

    def copy(self, **changes: Any) -> Scenario:
        """A copy with some attributes changed (the options are copied too)."""
        new = dataclasses.replace(self, **changes)
        if "controller_options" not in changes and isinstance(self.controller_options, ControllerOptions):
            new.controller_options = dataclasses.replace(self.controller_options)
        for k in ("prefilter", "uncertainty", "dispersions", "reference", "disturbances", "actuator", "sensor"):
            if k not in changes and isinstance(getattr(self, k), dict):
                setattr(new, k, copy.deepcopy(getattr(self, k)))
        return new

    def vehicles(self) -> tuple[Vehicle, Optional[Vehicle]]:
        """The truth vehicle and the design model (None: the nominal truth), loaded."""
        truth = _load(self.vehicle, "vehicle")
        return truth, (_load(self.design_vehicle, "design_vehicle") if self.design_vehicle is not None else None)

    def to_spec(self) -> dict:
        """The scenario as the plain data of the core's schema, every field filled in
        (vehicles by their names). Wrong types and unknown keys raise `InvalidInputError`."""
        spec = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Vehicle):
                v = v.name
            elif f.name == "reference":
                v = reference_spec(v, self.dt, self.duration, self._initial_vh)
            elif f.name == "disturbances":
                v = disturbances_spec(v)
            elif dataclasses.is_dataclass(v) and not isinstance(v, type):
                v = {g.name: getattr(v, g.name) for g in dataclasses.fields(v)}
            spec[f.name] = _plain(v, f.name)
        return _core.normalize_scenario(spec)

    def _initial_vh(self) -> tuple:
        """(V, h) the run starts from: the given initial state's, else the trim point's."""
        x = self.initial_state
        if x is not None and len(x) >= 5:
            return x[0], x[4]
        return self.V0, self.h0

    def native_args(self) -> tuple:
        """(spec, truth, design) as `fahv._core.simulate` takes them."""
        truth, design = self.vehicles()
        return self.to_spec(), truth._native, (design._native if design is not None else None)

    def validate(self) -> None:
        """Check every field as a run would (raises a `FahvError` naming the field)."""
        self.initial_condition()

    def recorded_bytes(self) -> int:
        """Bytes the run's recorded samples take (`fahv.limits`: a run above the limit is
        refused); checks every field as `validate` does."""
        return int(_core.recorded_samples(*self.native_args())[1])

    def initial_condition(self) -> tuple[np.ndarray, np.ndarray]:
        """Initial state and inputs: the nominal trim at (V0, h0) unless overridden."""
        return _core.resolve_scenario(*self.native_args())


def _load(value: Any, field: str) -> Vehicle:
    """A vehicle of the scenario; its errors name the scenario field that gave it."""
    try:
        return load_vehicle(value)
    except FahvError as e:
        if e.field != "vehicle" or field == "vehicle":
            raise
        msg = str(e).replace("vehicle:", f"{field}:", 1)
        raise type(e)(msg, field=field, file=e.file, line=e.line, column=e.column) from None


#: No field of the schema nests deeper than this (controller_options.limits.phi_c[0] is 3).
_MAX_DEPTH = 8


def _plain(v: Any, field: str, depth: int = 0) -> Any:
    """Plain Python data (lists, dicts, floats) from NumPy arrays and scalars and tuples;
    data nested deeper than any field of the schema (or containing itself) is refused."""
    if depth > _MAX_DEPTH or (isinstance(v, np.ndarray) and v.ndim > _MAX_DEPTH):
        raise InvalidInputError(f"{field}: nested deeper than any scenario field ({_MAX_DEPTH} levels; "
                                "does it contain itself?)", field=field)
    if isinstance(v, np.ndarray):
        return _plain(v.tolist(), field, depth)
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_plain(x, field, depth + 1) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x, field, depth + 1) for k, x in v.items()}
    return v


def owns_scenario(cls: type) -> type:
    """Class decorator (above `@dataclass`): the `scenario` field keeps a private deep copy of
    the scenario it is given, and reading it gives a copy, so neither editing the caller's
    Scenario afterwards nor editing what was read changes the object's scenario."""
    def get(self: Any) -> Any:
        return copy.deepcopy(self.__dict__.get("_scenario"))

    def put(self: Any, value: Any) -> None:
        self.__dict__["_scenario"] = copy.deepcopy(value)

    cls.scenario = property(get, put, doc="A copy of the scenario this object was made from.")
    return cls

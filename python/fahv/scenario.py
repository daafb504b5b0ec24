"""An editable description of one closed-loop run: vehicle, initial trim, commands,
controller, step size, uncertainty. Plain data: it pickles and ships to other processes."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from . import _core
from ._validate import number, vector
from .errors import InvalidInputError, UnknownNameError
from .plant import UNCERTAINTY_KEYS, uncertainty_array
from .trim import trim
from .vehicle import Vehicle
from .vehicle import vehicle as load_vehicle

CONTROLLERS: tuple[str, ...] = tuple(_core.CONTROLLERS)


@dataclass
class ControllerOptions:
    """Gains of all controllers. Defaults: the paper's (§4) with fahv's choices where the
    paper is silent (docs/paper-deviations.md)."""

    lambda_V: float = 0.5
    lambda_h: float = 0.5
    gains_V: tuple = (0.5, 0.5, 5.0)
    gains_h: tuple = (0.2, 0.3, 0.5, 7.0)
    p: float = -0.1
    smdo_L: float = 3.0
    smdo_lambda: tuple = (1.5, 1.3, 1.1)
    #: "implicit" (default): the observer by implicit Euler with the set-valued sign, and
    #: the top level of Hong's law at the top state the sample leads to; neither adds
    #: chattering at a fixed step. "explicit": the textbook explicit evaluation (D22).
    observer_step: str = "implicit"
    law_step: str = "implicit"
    #: "filtered": the design model keeps the elevator lift at a low-pass of the commanded
    #: delta_e (time constant lift_tau); "removed": Parker 2007's simplification.
    elevator_lift: str = "filtered"
    lift_tau: float = 1.0
    smc_lambda: tuple = (0.5, 0.5)
    #: Reaching gains above the largest |Delta_i| the observer sees under the eq (4) box
    #: after the first 5 s of Case 1 (0.22 and 7.1): docs/paper-deviations.md D19.
    smc_k: tuple = (0.3, 8.0)
    smc_boundary: tuple = (0.01, 0.1)
    #: None, or {"phi_c": (lo, hi), "delta_e": (lo, hi)} (rad for delta_e).
    limits: Optional[dict] = None


@dataclass
class Scenario:
    """One closed-loop run. Edit any attribute, then `fahv.simulate(scenario)`."""

    name: str = "custom"
    vehicle: Union[str, Vehicle] = "parker2007"
    #: The controller's design model; None means the nominal `vehicle`.
    design_vehicle: Union[str, Vehicle, None] = None
    #: Initial level-flight trim point (ft/s, ft) of the nominal plant.
    V0: float = 7710.0
    h0: float = 85000.0
    #: Optional override of the 13-element initial state (and the initial inputs).
    initial_state: Optional[Any] = None
    initial_inputs: Optional[Any] = None
    #: Step commands applied at t = 0 (ft/s, ft).
    dV: float = 100.0
    dh: float = 2000.0
    controller: str = "hosm_smdo"
    controller_options: ControllerOptions = field(default_factory=ControllerOptions)
    #: Prefilter of the step commands: omega (rad/s), zeta, order 2 (paper) or 4.
    prefilter: dict = field(default_factory=lambda: {"omega": 0.06, "zeta": 0.95, "order": 2})
    dt: float = 1e-3
    duration: float = 300.0
    #: Keep every n-th sample in the result (metrics always use every step).
    record_every: int = 10
    #: Multipliers on C_L, C_D, C_M, C_T of the truth plant (eq. 4: each in [0.9, 1.1]).
    uncertainty: dict = field(default_factory=lambda: {k: 1.0 for k in UNCERTAINTY_KEYS})
    #: Truth-plant mass and pitch inertia factors (the design model keeps the nominal ones).
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    #: Monte-Carlo dispersions beyond eq (4), uniform half-widths: "V0" (ft/s), "h0" (ft),
    #: "mass" and "inertia" (relative). Each run draws them from its own (seed, run) stream.
    dispersions: dict = field(default_factory=dict)
    #: Metric windows (s).
    tracking_from: float = 30.0
    chatter_from: float = 50.0
    final_window: float = 10.0
    settle_eps: float = 1e-3
    highpass_hz: float = 1.0

    def copy(self, **changes: Any) -> Scenario:
        """A copy with some attributes changed (the options are copied too)."""
        new = dataclasses.replace(self, **changes)
        if "controller_options" not in changes:
            new.controller_options = dataclasses.replace(self.controller_options)
        for k in ("prefilter", "uncertainty", "dispersions"):
            if k not in changes:
                setattr(new, k, dict(getattr(self, k)))
        return new

    def initial_condition(self) -> tuple[np.ndarray, np.ndarray]:
        """Initial state and inputs: the nominal trim at (V0, h0) unless overridden."""
        if self.initial_state is not None:
            x0 = vector(self.initial_state, 13, "initial_state")
            if self.initial_inputs is None:
                raise InvalidInputError("initial_inputs: required when initial_state is given")
            return x0, vector(self.initial_inputs, 2, "initial_inputs")
        t = trim(self.vehicle, self.V0, self.h0)
        return t.state, t.inputs

    def to_native(self) -> dict:
        """The plain dict `fahv._core.simulate` takes (validates every field)."""
        if self.controller not in CONTROLLERS:
            raise UnknownNameError(f"controller: unknown controller {self.controller!r}; expected one of {list(CONTROLLERS)}")
        if not isinstance(self.controller_options, ControllerOptions):
            raise InvalidInputError(f"controller_options: expected a fahv.ControllerOptions, got {type(self.controller_options).__name__}")
        if not isinstance(self.prefilter, dict):
            raise InvalidInputError(f"prefilter: expected a dict with omega, zeta, order, got {type(self.prefilter).__name__}")
        unknown = set(self.prefilter) - {"omega", "zeta", "order"}
        if unknown:
            raise InvalidInputError(f"prefilter: unknown keys {sorted(unknown)}; expected omega, zeta, order")
        if not isinstance(self.uncertainty, dict):
            raise InvalidInputError(f"uncertainty: expected a dict of multipliers on {UNCERTAINTY_KEYS}, got {type(self.uncertainty).__name__}")
        truth = load_vehicle(self.vehicle)
        design = load_vehicle(self.design_vehicle) if self.design_vehicle is not None else truth
        x0, u0 = self.initial_condition()
        o = self.controller_options
        for key in ("observer_step", "law_step"):
            if getattr(o, key) not in ("implicit", "explicit"):
                raise InvalidInputError(f"controller_options.{key}: expected 'implicit' or 'explicit', got {getattr(o, key)!r}")
        if o.elevator_lift not in ("filtered", "removed"):
            raise InvalidInputError(f"controller_options.elevator_lift: expected 'filtered' or 'removed', got {o.elevator_lift!r}")
        limits = None
        if o.limits is not None:
            if not isinstance(o.limits, dict) or set(o.limits) != {"phi_c", "delta_e"}:
                raise InvalidInputError("controller_options.limits: expected None or {'phi_c': (lo, hi), 'delta_e': (lo, hi)}, "
                                        f"got {o.limits!r}")
            limits = {}
            for k in ("phi_c", "delta_e"):
                lo, hi = vector(o.limits[k], 2, f"controller_options.limits.{k}")
                if not lo < hi:
                    raise InvalidInputError(f"controller_options.limits.{k}: needs lo < hi, got ({lo}, {hi})")
                limits[k] = (float(lo), float(hi))
        unc = uncertainty_array(self.uncertainty)
        dt = number(self.dt, "dt", positive=True)
        duration = number(self.duration, "duration", positive=True)
        if not isinstance(self.record_every, (int, np.integer)) or self.record_every < 1:
            raise InvalidInputError(f"record_every: must be an integer >= 1, got {self.record_every!r}")
        order = self.prefilter.get("order", 2)
        if order not in (2, 4):
            raise InvalidInputError(f"prefilter.order: must be 2 or 4, got {order!r}")
        return {
            "truth": truth._native,
            "design": design._native,
            "uncertainty": tuple(unc),
            "initial_state": tuple(x0),
            "initial_inputs": tuple(u0),
            "truth_scale": (number(self.mass_scale, "mass_scale", positive=True),
                            number(self.inertia_scale, "inertia_scale", positive=True)),
            "command": (float(x0[0]) + number(self.dV, "dV"), float(x0[4]) + number(self.dh, "dh")),
            "prefilter": {
                "omega": number(self.prefilter.get("omega", 0.06), "prefilter.omega", positive=True),
                "zeta": number(self.prefilter.get("zeta", 0.95), "prefilter.zeta", positive=True),
                "order": int(order),
            },
            "controller": {
                "kind": self.controller,
                "lambda": (number(o.lambda_V, "controller_options.lambda_V", positive=True),
                           number(o.lambda_h, "controller_options.lambda_h", positive=True)),
                "gains_V": tuple(vector(o.gains_V, 3, "controller_options.gains_V")),
                "gains_h": tuple(vector(o.gains_h, 4, "controller_options.gains_h")),
                "p": number(o.p, "controller_options.p"),
                "smdo_L": number(o.smdo_L, "controller_options.smdo_L", positive=True),
                "smdo_lambda": tuple(vector(o.smdo_lambda, 3, "controller_options.smdo_lambda")),
                "observer_step": o.observer_step,
                "law_step": o.law_step,
                "lift": o.elevator_lift,
                "lift_tau": number(o.lift_tau, "controller_options.lift_tau", positive=True),
                "smc_lambda": tuple(vector(o.smc_lambda, 2, "controller_options.smc_lambda")),
                "smc_k": tuple(vector(o.smc_k, 2, "controller_options.smc_k")),
                "smc_boundary": tuple(vector(o.smc_boundary, 2, "controller_options.smc_boundary")),
                "limits": limits,
            },
            "sim": {
                "dt": dt,
                "duration": duration,
                "record_every": int(self.record_every),
                "tracking_from": number(self.tracking_from, "tracking_from"),
                "chatter_from": number(self.chatter_from, "chatter_from"),
                "final_window": number(self.final_window, "final_window", minimum=0.0),
                "settle_eps": number(self.settle_eps, "settle_eps", positive=True),
                "highpass_hz": number(self.highpass_hz, "highpass_hz", positive=True),
            },
        }

"""Run several controllers on the same scenario and compare tracking and chattering (Case 3)."""

from __future__ import annotations

import copy
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from . import _core
from ._lanes import check_lanes
from .errors import InvalidInputError, UnknownNameError
from .result import SimulationResult
from .scenario import CONTROLLERS, Scenario, owns_scenario
from .simulate import simulate

#: The controllers a comparison runs by default: the paper's law, it without the observer,
#: the sign and saturated SMC baselines (Fig 6), and the extension hosm_red (E1).
COMPARED = ("hosm_smdo", "hosm", "smc_sign", "smc_sat", "hosm_red")

TABLE_METRICS = (
    "max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h",
    "tv_phi_c", "tv_delta_e", "hp_rms_phi_c", "hp_rms_delta_e", "max_step_delta_e",
)


@owns_scenario
@dataclass
class Comparison:
    """The runs of `compare`: `results[(controller, dt)]`; `scenario` is a copy of the base scenario."""

    scenario: Scenario
    controllers: tuple
    dts: tuple
    results: dict = field(repr=False)

    @property
    def table(self) -> list[dict]:
        rows = []
        for (c, dt), r in self.results.items():
            row = {"controller": c, "dt": dt, "success": r.success}
            row.update({k: r.metrics[k] for k in TABLE_METRICS})
            rows.append(row)
        return rows

    def ratio(self, metric: str, a: str, b: str, dt: Optional[float] = None) -> float:
        """metric(a) / metric(b) at step `dt` (default: the first)."""
        dt = self.dts[0] if dt is None else dt
        return self.results[(a, dt)].metrics[metric] / self.results[(b, dt)].metrics[metric]

    def dt_growth(self, metric: str, controller: str) -> float:
        """metric at the smallest dt over metric at the largest: ~2 for a sign law."""
        big, small = max(self.dts), min(self.dts)
        return self.results[(controller, small)].metrics[metric] / self.results[(controller, big)].metrics[metric]

    def to_pandas(self):
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas() needs pandas: pip install 'fahv[pandas]'") from None
        return pd.DataFrame(self.table)

    def markdown_table(self) -> str:
        """The metrics table, each column with its unit (angles in degrees)."""
        from ._tables import metric_unit, metric_value

        head = ["controller", "dt [s]", *(f"{k} [{metric_unit(k)}]" for k in TABLE_METRICS)]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in self.table:
            cells = [row["controller"], f"{row['dt']:g}"] + [metric_value(k, row[k]) for k in TABLE_METRICS]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def plot(self, controllers: Sequence[str] = ("smc_sign", "hosm_smdo"), dt: Optional[float] = None,
             zoom_at: Optional[float] = None, ax=None):
        """Fig 6: controls and tracking of the traditional SMC next to the HOSM. A third row
        shows the inputs at every step over the 0.5 s before `zoom_at` (default: a third of
        the run; reruns of the same scenarios up to that time, so the window is exact); pass
        ``zoom_at=0`` to leave it out.

        ax=None draws a new figure and returns it; an array of Axes (2 x 2, or 3 x 2 with
        the zoom row) draws there and returns them (shaped as given)."""
        from .plotting import plot_comparison
        from .simulate import simulate

        dt = self.dts[0] if dt is None else dt
        chosen = [c for c in controllers if (c, dt) in self.results]
        runs = [self.results[(c, dt)] for c in chosen]
        end = self.scenario.duration / 3 if zoom_at is None else zoom_at
        zoom = None
        scenarios = [r.scenario for r in runs]
        if end > 0.5 and all(s is not None for s in scenarios):
            zoom = [simulate(s.copy(record_every=1, duration=end)) for s in scenarios]
        return plot_comparison(runs, chosen, title=f"Traditional SMC vs continuous HOSM + SMDO (dt = {dt:g} s)",
                               zoom=zoom, ax=ax)


def planned_runs(scenario: Scenario, controllers: Sequence[str] = COMPARED,
                 dts: Optional[Sequence[float]] = None) -> dict:
    """The scenarios `compare` runs, {(controller, dt): Scenario}, each checked as a run would
    (raises the `FahvError` of the first that cannot run, before anything runs)."""
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}", field="scenario")
    scenario = copy.deepcopy(scenario)
    controllers = (controllers,) if isinstance(controllers, str) else _sequence(controllers, "controllers")
    for c in controllers:
        if not isinstance(c, str) or c not in CONTROLLERS:
            raise UnknownNameError(f"controllers: unknown controller {c!r}; expected from {list(CONTROLLERS)}",
                                   field="controllers")
    dts = tuple(_step(d) for d in _sequence(dts, "dts")) if dts is not None else (scenario.dt, scenario.dt / 2)
    plans = {}
    for dt in dts:
        for c in controllers:
            # Same recorded sample times at every dt.
            every = max(1, round(scenario.record_every * scenario.dt / dt))
            plans[(c, dt)] = sc = scenario.copy(controller=c, dt=dt, record_every=every)
            sc.validate()
    return plans


def compare(scenario: Scenario, controllers: Sequence[str] = COMPARED,
            dts: Optional[Sequence[float]] = None, workers: Optional[int] = None,
            lanes: Optional[int] = None) -> Comparison:
    """Run every controller at every step size on copies of `scenario` (Case 3); every run is
    checked before the first starts.

    Chattering shows as total variation that doubles when dt is halved (a sign law switches
    about every step), while a continuous law's total variation converges.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    controllers : sequence of str
        Names from `fahv.CONTROLLERS`.
    dts : sequence of float, optional
        Step sizes (default: ``scenario.dt`` and ``scenario.dt / 2``); every run records the
        same sample times.
    workers : int, optional
        Native threads running the runs side by side (default: all cores). The
        results are bitwise the same whatever the number.
    lanes : int, optional
        As in `monte_carlo`: the laws' runs at one step size share batches (each lane runs
        its own law); runs at different step sizes never do. ``workers=1, lanes=1`` runs
        `simulate` run by run.

    Returns
    -------
    Comparison
        The results keyed by ``(controller, dt)``.

    Raises
    ------
    UnknownNameError
        For an unknown controller.
    InvalidInputError
        For ``workers < 1``.
    """
    plans = planned_runs(scenario, controllers, dts)
    dts = tuple(dict.fromkeys(dt for _, dt in plans))
    names = tuple(dict.fromkeys(c for c, _ in plans))
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise InvalidInputError(f"workers: must be >= 1, got {workers}", field="workers")
    lanes = check_lanes(lanes)
    if workers == 1 and lanes == 1:
        return Comparison(scenario, names, dts, {key: simulate(sc) for key, sc in plans.items()})
    args = [sc.native_args() for sc in plans.values()]
    t0 = time.perf_counter()
    outs = _core.simulate_many(args, workers, lanes)
    wall = (time.perf_counter() - t0) / max(len(plans), 1)
    results: dict[tuple, SimulationResult] = {}
    for (key, sc), arg, out in zip(plans.items(), args, outs):
        if isinstance(out, BaseException):
            raise out
        results[key] = SimulationResult.from_native(out, sc, wall, arg[1].parameters()["k_ec"])
    return Comparison(scenario, names, dts, results)


def _sequence(value: object, field: str) -> tuple:
    """A non-empty sequence argument as a tuple."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise InvalidInputError(f"{field}: expected a sequence, got {type(value).__name__}", field=field)
    items = tuple(value)
    if not items:
        raise InvalidInputError(f"{field}: expected at least one, got none", field=field)
    return items


def _step(dt: object) -> float:
    """A step of `dts`: a finite number > 0."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)) or not math.isfinite(dt) or dt <= 0:
        raise InvalidInputError(f"dts: every step must be a finite number > 0, got {dt!r}", field="dts")
    return float(dt)

"""The result of one closed-loop simulation: arrays with time on the last axis."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .plant import INPUT_NAMES, STATE_NAMES
from .scenario import owns_scenario

REFERENCE_ORDERS = ("", "_dot", "_ddot", "_dddot", "_ddddot")
SLIDING_NAMES = ("s1", "s1_dot", "s1_ddot", "s2", "s2_dot", "s2_ddot", "s2_dddot")


@owns_scenario
@dataclass
class SimulationResult:
    """Recorded signals of a run. `states` is (13, n), `inputs` (2, n): rows are signals,
    columns time points, as in python-control. `scenario` is a copy of the scenario that ran,
    which later edits of the caller's Scenario do not change (each read gives a new copy)."""

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    references: dict
    sliding: dict
    disturbance_estimate: np.ndarray
    surface: np.ndarray
    metrics: dict
    success: bool
    message: str
    t_end: float
    scenario: Any = field(repr=False, default=None)
    wall_time: float = 0.0
    k_ec: float = 0.0
    state_names: tuple = STATE_NAMES
    input_names: tuple = INPUT_NAMES

    @classmethod
    def from_native(cls, d: dict, scenario: Any = None, wall_time: float = 0.0, k_ec: float = 0.0) -> SimulationResult:
        refs = {}
        for ch, key in (("V", "ref_V"), ("h", "ref_h")):
            for k, suffix in enumerate(REFERENCE_ORDERS):
                refs[ch + "_d" + suffix] = d[key][k]
        chains = np.vstack([d["chain_V"], d["chain_h"]]) if d["chain_V"].size else np.zeros((7, 0))
        sliding = {n: chains[i] for i, n in enumerate(SLIDING_NAMES)}
        return cls(
            time=d["time"], states=d["states"], inputs=d["inputs"], references=refs, sliding=sliding,
            disturbance_estimate=d["d_hat"], surface=d["surface"], metrics=dict(d["metrics"]),
            success=bool(d["success"]), message=str(d["message"]), t_end=float(d["t_end"]),
            scenario=scenario, wall_time=wall_time, k_ec=k_ec,
        )

    def __repr__(self) -> str:
        m, sc = self.metrics, self.scenario
        name = getattr(sc, "name", "?")
        return (f"<SimulationResult {name}: {'ok' if self.success else 'FAILED'} ({self.message}), "
                f"{self.time.size} samples to t = {self.t_end:g} s, "
                f"max |e_V| after {getattr(sc, 'tracking_from', '?')} s = "
                f"{m.get('max_abs_err_V_after', np.nan):.3g} ft/s, "
                f"max |e_h| = {m.get('max_abs_err_h_after', np.nan):.3g} ft>")

    def signal(self, name: str) -> np.ndarray:
        """Any recorded signal by name (states, inputs, references, sliding variables)."""
        if name in self.state_names:
            return self.states[self.state_names.index(name)]
        if name in self.input_names:
            return self.inputs[self.input_names.index(name)]
        if name == "delta_c":
            return self.k_ec * self.inputs[1]
        if name in self.references:
            return self.references[name]
        if name in self.sliding:
            return self.sliding[name]
        if name in ("d_hat_V", "d_hat_h"):
            return self.disturbance_estimate[0 if name.endswith("V") else 1]
        raise KeyError(name)

    @property
    def errors(self) -> dict:
        return {"e_V": self.states[0] - self.references["V_d"], "e_h": self.states[4] - self.references["h_d"]}

    def to_pandas(self):
        """A DataFrame with a `time` column and one column per signal (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas() needs pandas: pip install 'fahv[pandas]'") from None
        cols = {"time": self.time}
        cols.update({n: self.states[i] for i, n in enumerate(self.state_names)})
        cols.update({n: self.inputs[i] for i, n in enumerate(self.input_names)})
        cols.update(self.references)
        cols.update(self.sliding)
        cols["d_hat_V"], cols["d_hat_h"] = self.disturbance_estimate
        return pd.DataFrame(cols)

    # Figures (matplotlib Figure handles; nothing is shown).
    def plot(self):
        """Tracking and controls (the paper's Fig 2a)."""
        from .plotting import plot_tracking
        return plot_tracking(self)

    def plot_tracking(self):
        from .plotting import plot_tracking
        return plot_tracking(self)

    def plot_flight_states(self):
        from .plotting import plot_flight_states
        return plot_flight_states(self)

    def plot_elastic(self):
        from .plotting import plot_elastic
        return plot_elastic(self)

    def plot_sliding(self):
        from .plotting import plot_sliding
        return plot_sliding(self)

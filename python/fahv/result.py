"""The result of one closed-loop simulation: arrays with time on the last axis."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from .plant import INPUT_NAMES, STATE_NAMES
from .scenario import owns_scenario

REFERENCE_ORDERS = ("", "_dot", "_ddot", "_dddot", "_ddddot")
#: The exogenous signals a run with disturbances, an actuator or a sensor model records.
EXOGENOUS_NAMES = tuple(_core.EXOGENOUS_NAMES)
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
    #: The run's exogenous signals by name (`EXOGENOUS_NAMES`: applied elevator deflection,
    #: disturbances d_V, d_gamma, d_Q, gust w_gust); empty when the scenario has none.
    exogenous: dict = field(default_factory=dict)
    #: The 13 states as the controller measured them (delay, noise), (13, n); None when the
    #: scenario has no disturbance, actuator or sensor model (then they are `states`).
    measured: Any = None
    #: What ran: the scenario's controller, or the user's ("user controller <name>").
    controller: str = ""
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
        exo = d.get("exogenous")
        has_exo = exo is not None and exo.shape[0] > 0
        n_exo = len(EXOGENOUS_NAMES)
        return cls(
            exogenous={k: exo[i] for i, k in enumerate(EXOGENOUS_NAMES)} if has_exo else {},
            measured=exo[n_exo:] if has_exo else None,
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
        """Any recorded signal by name (states, inputs, references, sliding variables, the
        observer's estimates d_hat_V and d_hat_h, the surfaces surface_V and surface_h)."""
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
        if name in ("surface_V", "surface_h"):
            return self.surface[0 if name.endswith("V") else 1]
        if name in self.exogenous:
            return self.exogenous[name]
        if name.endswith("_measured") and name[:-9] in self.state_names:
            i = self.state_names.index(name[:-9])
            return self.states[i] if self.measured is None else self.measured[i]
        raise KeyError(name)

    @property
    def errors(self) -> dict:
        return {"e_V": self.states[0] - self.references["V_d"], "e_h": self.states[4] - self.references["h_d"]}

    def units(self) -> dict[str, str]:
        """Signal name -> unit of every column of `to_pandas` (angles in rad)."""
        return signal_units(self.state_names, self.input_names)

    def to_pandas(self):
        """The recorded signals as a DataFrame (needs ``fahv[pandas]``).

        Returns
        -------
        pandas.DataFrame
            A ``time`` column and one column per signal (states, inputs, references,
            sliding variables, disturbance estimates); ``df.attrs["units"]`` maps every
            column to its unit.
        """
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
        cols.update(self.exogenous)
        if self.measured is not None:
            cols.update({f"{n}_measured": self.measured[i] for i, n in enumerate(self.state_names)})
        df = pd.DataFrame(cols)
        units = self.units()
        df.attrs["units"] = {c: units.get(c, "") for c in df.columns}
        return df

    def to_control(self):
        """The run as a python-control `TimeResponseData` (needs ``fahv[control]``).

        Returns
        -------
        control.TimeResponseData
            ``time``; ``outputs`` and ``states`` the 13 recorded states (named
            `fahv.STATE_NAMES`), ``inputs`` phi_c and delta_e (`fahv.INPUT_NAMES`);
            ``success`` and ``message`` those of the run.
        """
        try:
            import control
        except ImportError:
            raise ImportError("to_control() needs python-control: pip install 'fahv[control]'") from None
        name = getattr(self.scenario, "name", None)
        return control.TimeResponseData(
            self.time, self.states, states=self.states, inputs=self.inputs,
            output_labels=list(self.state_names), state_labels=list(self.state_names),
            input_labels=list(self.input_names), title=f"fahv: {name}" if name else "fahv",
            sysname=name, success=self.success, message=self.message)

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: success, duration and the key metrics."""
        from ._tables import metric_unit, metric_value

        rows = [("scenario", _esc(getattr(self.scenario, "name", "?"))),
                ("success", "yes" if self.success else f"<b>no</b>: {_esc(self.message)}"),
                ("duration", f"{self.t_end:g} s ({self.time.size} samples, wall {self.wall_time:.3g} s)")]
        for k in HTML_METRICS:
            if k in self.metrics:
                rows.append((f"{k} [{metric_unit(k)}]", _esc(metric_value(k, self.metrics[k]))))
        return html_table("SimulationResult", rows)

    # Figures (matplotlib; nothing is shown). ax=None: a new Figure, returned; else the
    # caller's Axes (one per panel), drawn on and returned.
    def plot(self, ax=None):
        """Tracking and controls (the paper's Fig 2a); 2 x 2 panels."""
        from .plotting import plot_tracking
        return plot_tracking(self, ax=ax)

    def plot_tracking(self, ax=None):
        """V, h against their references, phi_c and delta_e; 2 x 2 panels."""
        from .plotting import plot_tracking
        return plot_tracking(self, ax=ax)

    def plot_flight_states(self, ax=None):
        """alpha, Q, delta_c, gamma (Fig 2b); 2 x 2 panels."""
        from .plotting import plot_flight_states
        return plot_flight_states(self, ax=ax)

    def plot_elastic(self, ax=None):
        """The six elastic states (Fig 3); 3 x 2 panels."""
        from .plotting import plot_elastic
        return plot_elastic(self, ax=ax)

    def plot_sliding(self, ax=None):
        """The sliding variables (Fig 4); 2 x 2 panels."""
        from .plotting import plot_sliding
        return plot_sliding(self, ax=ax)

    def plot_exogenous(self, ax=None):
        """Commands and what acted from outside: V_d, h_d, the disturbances and gust, the
        commanded and applied delta_e, measured against true h; 3 x 2 panels."""
        from .plotting import plot_exogenous
        return plot_exogenous(self, ax=ax)


#: Metrics the notebook summaries show.
HTML_METRICS = ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h",
                "tv_delta_e", "max_abs_alpha")

_REF_UNITS = {"V": ("ft/s", "ft/s^2", "ft/s^3", "ft/s^4", "ft/s^5"), "h": ("ft", "ft/s", "ft/s^2", "ft/s^3", "ft/s^4")}
_SLIDING_UNITS = {"s1": "ft/s", "s1_dot": "ft/s^2", "s1_ddot": "ft/s^3",
                  "s2": "ft", "s2_dot": "ft/s", "s2_ddot": "ft/s^2", "s2_dddot": "ft/s^3"}


def signal_units(state_names=STATE_NAMES, input_names=INPUT_NAMES) -> dict[str, str]:
    """Unit of every recorded signal by name (angles in rad)."""
    from .plant import STATE_UNITS

    units = {"time": "s", **dict(zip(state_names, STATE_UNITS)), **dict(zip(input_names, ("-", "rad")))}
    for ch, us in _REF_UNITS.items():
        units.update({f"{ch}_d{suffix}": u for suffix, u in zip(REFERENCE_ORDERS, us)})
    units.update(_SLIDING_UNITS)
    # The SMDO estimates the lumped term at the top of each chain: 3rd derivative of V, 4th of h.
    units.update(d_hat_V="ft/s^3", d_hat_h="ft/s^4", delta_c="rad")
    units.update(delta_e_applied="rad", d_V="ft/s^2", d_gamma="rad/s", d_Q="rad/s^2", w_gust="ft/s")
    units.update({f"{n}_measured": units[n] for n in state_names})
    return units


def _esc(s: Any) -> str:
    import html

    return html.escape(str(s))


def html_table(title: str, rows) -> str:
    """A two-column HTML table (already escaped cells) with a caption."""
    body = "".join(f"<tr><th style='text-align:left'>{k}</th><td style='text-align:left'>{v}</td></tr>"
                   for k, v in rows)
    return f"<table><caption style='text-align:left'><b>{_esc(title)}</b></caption>{body}</table>"

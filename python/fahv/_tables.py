"""The metrics' units and meanings, the metric sets of Cases 1 and 2, and the number and
cell formatting of tables: shared by the report, the CLI, results, campaigns and
comparisons."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: Metric name -> (unit, meaning) for the tables.
METRIC_INFO = {
    "max_abs_err_V": ("ft/s", "max |V - V_d| over the whole run"),
    "max_abs_err_h": ("ft", "max |h - h_d| over the whole run"),
    "max_abs_err_V_after": ("ft/s", "max |V - V_d| after tracking_from"),
    "max_abs_err_h_after": ("ft", "max |h - h_d| after tracking_from"),
    "rms_err_V": ("ft/s", "RMS of V - V_d"),
    "rms_err_h": ("ft", "RMS of h - h_d"),
    "final_abs_err_V": ("ft/s", "max |V - V_d| over the last final_window"),
    "final_abs_err_h": ("ft", "max |h - h_d| over the last final_window"),
    "tv_phi_c": ("1/s", "total variation of phi_c per second after chatter_from"),
    "tv_delta_e": ("rad/s", "total variation of delta_e per second after chatter_from"),
    "hp_rms_phi_c": ("-", "RMS of the 1-Hz high-pass of phi_c after chatter_from"),
    "hp_rms_delta_e": ("rad", "RMS of the 1-Hz high-pass of delta_e after chatter_from"),
    "max_step_phi_c": ("-", "largest change of phi_c between two steps"),
    "max_step_delta_e": ("rad", "largest change of delta_e between two steps"),
    "settle_time_s1": ("s", "last time |s1| or a derivative exceeded settle_eps (not reached: still above at the end)"),
    "settle_time_s2": ("s", "last time |s2| or a derivative exceeded settle_eps (not reached: still above at the end)"),
    "max_abs_phi_c": ("-", "max |phi_c|"),
    "max_abs_delta_e": ("rad", "max |delta_e|"),
    "max_abs_alpha": ("rad", "max |alpha|"),
    "saturation_events": ("-", "steps with an input at a limit"),
}

#: The metrics of the Case 1 table.
CASE1_METRICS = ("max_abs_err_V", "max_abs_err_h", "max_abs_err_V_after", "max_abs_err_h_after",
                 "final_abs_err_V", "final_abs_err_h", "tv_phi_c", "tv_delta_e", "hp_rms_delta_e",
                 "settle_time_s1", "settle_time_s2", "max_abs_alpha", "max_abs_delta_e")
#: The metrics of the Case 2 statistics and worst-run tables.
CASE2_METRICS = ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h",
                 "tv_delta_e", "max_abs_alpha", "max_abs_delta_e")


#: Angle metrics shown in degrees in the tables, as the figures plot them: name -> unit.
DEGREE_UNITS = {"tv_delta_e": "deg/s", "hp_rms_delta_e": "deg", "max_step_delta_e": "deg",
                "max_abs_delta_e": "deg", "max_abs_alpha": "deg"}


def metric_unit(name: str) -> str:
    """The unit a table shows metric `name` in."""
    return DEGREE_UNITS.get(name, METRIC_INFO.get(name, ("",))[0])


def metric_value(name: str, v: Any) -> str:
    """Metric `name`'s value as a table shows it: angles in degrees, a settle time that was
    never reached as "not reached"."""
    if name.startswith("settle_time") and v is not None and not np.isfinite(float(v)):
        return "not reached"
    if name in DEGREE_UNITS and v is not None:
        v = math.degrees(float(v))
    return _fmt(v)


def _cell(s: Any) -> str:
    """Text safe inside a Markdown table cell (pipes escaped, one line)."""
    return str(s).replace("|", "\\|").replace("\n", " ")


def _fmt(v: Any) -> str:
    """A number for a table: 4 significant digits, exponent outside [1e-3, 1e5), n/a for
    None and non-finite values, yes / **no** for booleans."""
    if v is None:
        return "n/a"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "**no**"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    try:
        f = float(v)
    except (TypeError, ValueError):
        return _cell(str(v))
    if not math.isfinite(f):
        return "n/a"
    if f == 0:
        return "0"
    if abs(f) >= 1e5 or abs(f) < 1e-3:
        return f"{f:.3e}"
    return f"{f:.4g}"


def _value(x: Any) -> str:
    """A coefficient value (a number or a nested list of numbers) with 6 significant digits."""
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(y) for y in x) + "]"
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return f"{x:.6g}"
    return str(x)

"""The paper's qualitative claims (section 4), each checked against what fahv measured.

The paper states its claims in words and gives no numbers; the pass criteria below are
fahv's, stated with every claim in the report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import numpy as np

from .._tables import _fmt

if TYPE_CHECKING:
    from .runner import Reproduction

#: The paper's Table 1 (initial and final trims), for comparison with the vehicle's trims.
PAPER_TABLE1 = {"initial": {"V": 7710.0, "h": 85000.0, "alpha_deg": 1.7373},
                "final": {"V": 7810.0, "h": 87000.0, "alpha_deg": 1.6551}}

#: "The tracking error vanishes": max |e_V| (ft/s) and |e_h| (ft) over the final window.
FINAL_ERR_V = 0.01
FINAL_ERR_H = 0.1
#: "No chattering": the total variation of delta_e at dt/2 over that at dt stays within
#: this of 1 for the continuous law ...
CONTINUOUS_TV_GROWTH_TOL = 0.2
#: ... and reaches at least this for the sign law (about one switch per step: 2).
SIGN_TV_GROWTH_MIN = 1.8
#: "alpha differs between runs, gamma does not": minimum spread of the final alpha (deg)
#: and its minimum ratio to the spread of the final gamma.
ALPHA_SPREAD_MIN = 0.05
ALPHA_OVER_GAMMA_SPREAD = 100.0


def _claim(case: str, claim: str, measured: str, criterion: str, holds: Any) -> dict:
    return {"case": case, "claim": claim, "measured": measured, "criterion": criterion,
            "holds": None if holds is None else bool(holds)}


def _tracking(rep: Reproduction) -> dict:
    c1, sc1 = rep.case1.metrics, rep.case1.scenario
    fv, fh = c1.get("final_abs_err_V", np.nan), c1.get("final_abs_err_h", np.nan)
    return _claim(
        "1", "the tracking error is small during the manoeuvre and vanishes asymptotically",
        f"max |e_V|, |e_h| over the last {sc1.final_window:g} s: {_fmt(fv)} ft/s, {_fmt(fh)} ft "
        f"(whole run: {_fmt(c1.get('max_abs_err_V'))} ft/s, {_fmt(c1.get('max_abs_err_h'))} ft)",
        f"final |e_V| < {FINAL_ERR_V:g} ft/s and final |e_h| < {FINAL_ERR_H:g} ft",
        fv < FINAL_ERR_V and fh < FINAL_ERR_H)


def _settled(t: float) -> str:
    return f"{_fmt(t)} s" if np.isfinite(t) else "not reached (still above at the end)"


def _finite_time_sliding(rep: Reproduction) -> dict:
    c1, sc1 = rep.case1.metrics, rep.case1.scenario
    s1, s2 = c1.get("settle_time_s1", np.nan), c1.get("settle_time_s2", np.nan)
    limit = sc1.duration - sc1.final_window
    return _claim(
        "1", "s1, s2 and their derivatives converge to zero in finite time",
        f"last time above {sc1.settle_eps:g}: s1 chain {_settled(s1)}, s2 chain {_settled(s2)}",
        f"both settle before t = {limit:g} s (duration - final window)", s1 < limit and s2 < limit)


def _tv_growth(comparison: Any, metric: str, controller: str) -> float:
    """How `metric` grows from dt to dt/2 for one controller (nan when it cannot be had)."""
    try:
        g = comparison.dt_growth(metric, controller)
        return float(g) if np.isfinite(g) else np.nan
    except (KeyError, ZeroDivisionError, ValueError, TypeError):
        return np.nan


def _chattering(rep: Reproduction) -> dict:
    gh = _tv_growth(rep.comparison, "tv_delta_e", "hosm_smdo")
    gs = _tv_growth(rep.comparison, "tv_delta_e", "smc_sign")
    holds = None
    if np.isfinite(gh) and np.isfinite(gs):
        holds = abs(gh - 1.0) < CONTINUOUS_TV_GROWTH_TOL and gs >= SIGN_TV_GROWTH_MIN
    return _claim(
        "1, 3", "the continuous HOSM inputs settle with no chattering; the traditional SMC chatters",
        f"total variation of delta_e at dt/2 over dt: hosm_smdo {_fmt(gh)}, smc_sign {_fmt(gs)}",
        f"hosm_smdo within {CONTINUOUS_TV_GROWTH_TOL * 100:g} % of 1 (independent of the step) and "
        f"smc_sign >= {SIGN_TV_GROWTH_MIN:g} (about one switch per step)", holds)


def _robust_tracking(rep: Reproduction) -> dict:
    camp = rep.campaign
    ok = [r for r in camp.summary if r.get("success")]
    wv = max((r.get("final_abs_err_V", np.nan) for r in ok), default=np.nan)
    wh = max((r.get("final_abs_err_h", np.nan) for r in ok), default=np.nan)
    return _claim(
        "2", "velocity and altitude track the commands in spite of the eq (4) uncertainties",
        f"{camp.n_success}/{camp.runs} runs finished; worst final |e_V| {_fmt(wv)} ft/s, "
        f"worst final |e_h| {_fmt(wh)} ft",
        f"every run finishes, worst final |e_V| < {FINAL_ERR_V:g} ft/s and |e_h| < {FINAL_ERR_H:g} ft",
        camp.n_success == camp.runs and wv < FINAL_ERR_V and wh < FINAL_ERR_H)


def _alpha_spread(rep: Reproduction) -> Optional[dict]:
    camp = rep.campaign
    tr = camp.traces
    if not (tr["alpha"].size and camp.n_success):
        return None
    keep = np.array([r["success"] for r in camp.summary], dtype=bool)
    a_end = np.degrees(tr["alpha"][keep, -1])
    g_end = np.degrees(tr["gamma"][keep, -1])
    spread_a, spread_g = float(np.ptp(a_end)), float(np.ptp(g_end))
    return _claim(
        "2", "the steady-state angle of attack differs between runs; the flight-path angle does not",
        f"spread of the final alpha over the runs {spread_a:.3g} deg, of the final gamma {spread_g:.3g} deg",
        f"alpha spread > {ALPHA_SPREAD_MIN:g} deg and > {ALPHA_OVER_GAMMA_SPREAD:g} x the gamma spread",
        spread_a > ALPHA_SPREAD_MIN and spread_a > ALPHA_OVER_GAMMA_SPREAD * spread_g)


def claims(rep: Reproduction) -> list[dict]:
    """The paper's qualitative claims (section 4), each with the number fahv measured and an
    explicit pass criterion. `holds` is None when the number cannot be computed."""
    out = [_tracking(rep), _finite_time_sliding(rep), _chattering(rep), _robust_tracking(rep)]
    spread = _alpha_spread(rep)
    if spread is not None:
        out.append(spread)
    return out

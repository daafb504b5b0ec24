"""The tables of docs/results.md: the paper's three cases on the rigid and the flexible truth.

    python tools/results_tables.py [--runs 200] > /tmp/tables.md

Each truth plant runs with the rigid `parker2007` as the controller's design model, as the
paper does; the numbers come from the recorded arrays and the streaming metrics.
"""

from __future__ import annotations

import argparse
import math

import fahv
import numpy as np

TRUTHS = ("parker2007", "parker2007-flex")


def _fmt(v: float) -> str:
    if v is None or not math.isfinite(v):
        return "not reached"
    return f"{v:.3g}"


def case1_rows(truth: str) -> dict:
    res = fahv.simulate(fahv.scenarios.case1(truth))
    t, m = res.time, res.metrics
    eta = res.states[7:13:2]
    late = t >= t[-1] - 10.0
    return {
        "success": res.success,
        "max |V - V_d| from 30 s [ft/s]": m["max_abs_err_V_after"],
        "max |h - h_d| from 30 s [ft]": m["max_abs_err_h_after"],
        "max |V - V_d| last 10 s [ft/s]": m["final_abs_err_V"],
        "max |h - h_d| last 10 s [ft]": m["final_abs_err_h"],
        "s1 chain below 1e-3 from [s]": m["settle_time_s1"],
        "s2 chain below 1e-3 from [s]": m["settle_time_s2"],
        "max |s1''| last 10 s": float(np.abs(res.sliding["s1_ddot"][late]).max()),
        "max |s2'''| last 10 s": float(np.abs(res.sliding["s2_dddot"][late]).max()),
        "TV(delta_e) [rad/s]": m["tv_delta_e"],
        "eta_1, eta_2, eta_3 at t = 0 [ft slug^1/2]": tuple(eta[:, 0]),
        "eta_1, eta_2, eta_3 at the end": tuple(eta[:, -1]),
        "range of eta_1 over the run": float(np.ptp(eta[0])),
    }


def case2_worst(truth: str, runs: int) -> dict:
    camp = fahv.monte_carlo(fahv.scenarios.case2(truth), runs=runs, seed=0, progress=False)
    out = {"runs": runs, "succeeded": camp.n_success}
    for k in ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h"):
        vals = [r["metrics"][k] for r in camp.records if r["success"]]
        out[k] = max(vals) if vals else float("nan")
    return out


def case3(truth: str) -> fahv.Comparison:
    return fahv.compare(fahv.scenarios.case1(truth))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    args = ap.parse_args()
    rows = {tr: case1_rows(tr) for tr in TRUTHS}
    print("### Case 1 on both truths (design model parker2007)\n")
    print("| | " + " | ".join(f"truth `{t}`" for t in TRUTHS) + " |")
    print("|---|" + "---|" * len(TRUTHS))
    for key in rows[TRUTHS[0]]:
        cells = []
        for t in TRUTHS:
            v = rows[t][key]
            cells.append(", ".join(f"{x:.3g}" for x in v) if isinstance(v, tuple) else
                         (str(v) if isinstance(v, bool) else _fmt(v)))
        print(f"| {key} | " + " | ".join(cells) + " |")
    print(f"\n### Case 2: worst run of {args.runs} on both truths\n")
    worst = {tr: case2_worst(tr, args.runs) for tr in TRUTHS}
    print("| metric | " + " | ".join(f"`{t}`" for t in TRUTHS) + " |")
    print("|---|" + "---|" * len(TRUTHS))
    for key in worst[TRUTHS[0]]:
        print(f"| {key} | " + " | ".join(_fmt(worst[t][key]) if not isinstance(worst[t][key], int)
                                         else str(worst[t][key]) for t in TRUTHS) + " |")
    for tr in TRUTHS:
        print(f"\n### Case 3 on truth `{tr}`\n")
        print(case3(tr).markdown_table())


if __name__ == "__main__":
    main()

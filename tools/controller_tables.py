#!/usr/bin/env python3
"""The hosm_red tables of docs/controller-comparison.md: the 16 corners of eq (4) on the rigid
and the flexible truth, and Case 1 with and without measurement noise, for hosm_red (the
extension E1) with either source of its chains, the paper's hosm_smdo and the saturated SMC
baseline.

    python tools/controller_tables.py > /tmp/tables.md

Each truth runs with the rigid `parker2007` as the design model, as the paper does. Errors are
the streaming metrics max |e| from `tracking_from` (30 s and 60 s) on every step.
"""

from __future__ import annotations

import dataclasses
import itertools

import fahv
import pandas as pd

#: (row label, controller, controller_options changed from the defaults).
LAWS = (("hosm_smdo", "hosm_smdo", {}), ("hosm_red", "hosm_red", {}),
        ("hosm_red differentiators", "hosm_red", {"red_chains": "differentiators"}), ("smc_sat", "smc_sat", {}))
TRUTHS = ("parker2007", "parker2007-flex")
#: The noise of issue 19: per-sample sigma on the measured states.
NOISE = {"noise": {"V": 0.1, "h": 1.0, "alpha": 1e-4, "gamma": 1e-4, "Q": 1e-4}, "seed": 1}
CORNERS = [dict(zip(("C_L", "C_D", "C_M", "C_T"), c)) for c in itertools.product((0.9, 1.1), repeat=4)]


def law_sweep(sc: fahv.Scenario, fields: dict) -> pd.DataFrame:
    """`fahv.sweep` of every law of LAWS over `fields`, labelled in column "law"."""
    frames = []
    for label, controller, options in LAWS:
        law = sc.copy(controller=controller, controller_options=dataclasses.replace(sc.controller_options, **options))
        frames.append(fahv.sweep(law, fields, progress=False).assign(law=label))
    return pd.concat(frames, ignore_index=True)


def corner_table(truth: str) -> str:
    sc = fahv.scenarios.case1(truth).copy(record_every=1000)
    df = law_sweep(sc, {"uncertainty": CORNERS, "tracking_from": [30.0, 60.0]})
    lines = [f"Truth `{truth}`, worst over the 16 corners (the corner where it occurs):", "",
             "| controller | failed | max abs(e_V) from 30 s [ft/s] | max abs(e_h) from 30 s [ft] | "
             "max abs(e_V) from 60 s [ft/s] | max abs(e_h) from 60 s [ft] | worst TV(delta_e) [rad/s] |",
             "|---|---|---|---|---|---|---|"]
    for c, _, _ in LAWS:
        d = df[df["law"] == c]
        cells = [c, str(int((~d["success"]).sum()) // 2)]
        for tf in (30.0, 60.0):
            ok = d[(d["tracking_from"] == tf) & d["success"]]
            for m in ("max_abs_err_V_after", "max_abs_err_h_after"):
                row = ok.loc[ok[m].idxmax()]
                u = row["uncertainty"]
                corner = "".join(k[2] + ("-" if u[k] < 1 else "+") for k in ("C_L", "C_D", "C_M", "C_T"))
                cells.append(f"{row[m]:.3g} ({corner})")
        cells.append(f"{d['tv_delta_e'].max():.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def noise_table() -> str:
    lines = ["| truth | controller | sensor | max abs(e_V) from 30 s [ft/s] | max abs(e_h) from 30 s [ft] | "
             "max abs(e_h) last 10 s [ft] | TV(delta_e) [rad/s] | high-pass RMS delta_e [rad] |",
             "|---|---|---|---|---|---|---|---|"]
    for truth in TRUTHS:
        sc = fahv.scenarios.case1(truth).copy(record_every=1000)
        df = law_sweep(sc, {"sensor": [{}, NOISE]})
        for _, r in df.iterrows():
            noisy = "noisy" if r["sensor"] else "ideal"
            ok = r["success"]
            vals = [r[k] for k in ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_h", "tv_delta_e",
                                   "hp_rms_delta_e")]
            cells = [f"{v:.3g}" for v in vals] if ok else ["failed"] * 5
            lines.append(f"| {truth} | {r['law']} | {noisy} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    for truth in TRUTHS:
        print(corner_table(truth), "\n")
    print(noise_table())


if __name__ == "__main__":
    main()

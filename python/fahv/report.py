"""`fahv reproduce`: run the paper's three cases and write every figure plus a report.

    rep = fahv.report.run(runs=200)            # Case 1, Case 2 Monte-Carlo, Case 3 comparison
    paths = fahv.report.write(rep, "results")  # PNGs, report.md, report.html, metrics.json

`report.html` is self-contained (figures as base64 data URIs, inline CSS, no script), so it
can be mailed or archived as one file. Both reports hold the metric tables, the model
provenance (every coefficient with its confidence tag) and the deviations from the paper.
"""

from __future__ import annotations

import base64
import datetime
import html
import json
import math
import os
import platform
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np

from ._json import jsonable

PACKAGE_DATA = Path(__file__).parent / "data"

#: Confidence tags of the vehicle files' coefficients.
TAGS = {
    "V3": "read identically in three independent public code files",
    "V": "read in at least one public file",
    "C": "computed: from V numbers (parker2007), or fitted by tools/fit_derived.py to fahv's first-principles model (fahv-derived)",
    "R": "recalled from the literature, NOT verified",
    "F": "fahv's own choice (no literature value); the reason is in the source column",
}

#: The paper's Table 1 (initial and final trims), for comparison with the vehicle's trims.
PAPER_TABLE1 = {"initial": {"V": 7710.0, "h": 85000.0, "alpha_deg": 1.7373},
                "final": {"V": 7810.0, "h": 87000.0, "alpha_deg": 1.6551}}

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
    "settle_time_s1": ("s", "last time |s1| or a derivative exceeded settle_eps"),
    "settle_time_s2": ("s", "last time |s2| or a derivative exceeded settle_eps"),
    "max_abs_phi_c": ("-", "max |phi_c|"),
    "max_abs_delta_e": ("rad", "max |delta_e|"),
    "max_abs_alpha": ("rad", "max |alpha|"),
    "saturation_events": ("-", "steps with an input at a limit"),
}

CASE1_METRICS = ("max_abs_err_V", "max_abs_err_h", "max_abs_err_V_after", "max_abs_err_h_after",
                 "final_abs_err_V", "final_abs_err_h", "tv_phi_c", "tv_delta_e", "hp_rms_delta_e",
                 "settle_time_s1", "settle_time_s2", "max_abs_alpha", "max_abs_delta_e")
CASE2_METRICS = ("max_abs_err_V_after", "max_abs_err_h_after", "final_abs_err_V", "final_abs_err_h",
                 "tv_delta_e", "max_abs_alpha", "max_abs_delta_e")

FIGURES = {
    "fig2a": ("fig2a_tracking.png", "Fig. 2(a) - Case 1: velocity and altitude tracking, control inputs phi_c and delta_e"),
    "fig2b": ("fig2b_flight_states.png", "Fig. 2(b) - Case 1: angle of attack, pitch rate, canard deflection, flight-path angle"),
    "fig3": ("fig3_elastic.png", "Fig. 3 - Case 1: the six flexible states"),
    "fig4": ("fig4_sliding.png", "Fig. 4 - Case 1: sliding variables s1, s2 and their derivatives"),
    "fig5": ("fig5_montecarlo.png", "Fig. 5 - Case 2: Monte-Carlo envelopes under the eq (4) uncertainty"),
    "fig5_hist": ("fig5_histograms.png", "Case 2: distribution of the tracking metrics over the runs"),
    "fig6e": ("fig6e_comparison.png", "Fig. 6(e) - Case 3: traditional SMC next to continuous HOSM + SMDO"),
    "fig6f": ("fig6f_smc_flight_states.png", "Fig. 6(f) - Case 3: other flight states under the traditional SMC"),
}


def _stderr_progress(msg: str) -> None:
    print(f"fahv: {msg}", file=sys.stderr, flush=True)


@dataclass
class Reproduction:
    """Everything `run` computed: the results of the three cases and their wall times."""

    vehicle: str
    runs: int
    seed: int
    case1: Any
    campaign: Any
    comparison: Any
    timings: dict = field(default_factory=dict)
    trims: dict = field(default_factory=dict)
    duration: Optional[float] = None
    started: str = ""

    @property
    def success(self) -> bool:
        """Case 1 and every comparison run finished; every Monte-Carlo run finished."""
        return bool(self.case1.success and self.campaign.n_success == self.campaign.runs
                    and all(r.success for r in self.comparison.results.values()))

    def metrics(self) -> dict:
        """Machine-readable summary (what `fahv reproduce --json` prints)."""
        from . import __version__

        summary = [dict(row) for row in self.campaign.summary]
        ok = [row for row in summary if row.get("success")]
        stats = {}
        for k in CASE2_METRICS:
            vals = np.array([row[k] for row in ok if k in row], dtype=float)
            vals = vals[np.isfinite(vals)]
            if vals.size:
                stats[k] = {"min": float(vals.min()), "median": float(np.median(vals)), "max": float(vals.max())}
        return jsonable({
            "fahv_version": __version__,
            "vehicle": self.vehicle,
            "success": self.success,
            "timings_s": self.timings,
            "trims": self.trims,
            "claims": claims(self),
            "case1": {"success": self.case1.success, "message": self.case1.message, "metrics": self.case1.metrics},
            "case2": {"runs": self.campaign.runs, "n_success": self.campaign.n_success, "seed": self.seed,
                      "stats": stats, "worst": self.campaign.worst(), "summary": summary,
                      "failures": [{"run": r["run"], "message": r.get("message")} for r in summary if not r.get("success")]},
            "case3": {"dts": list(self.comparison.dts), "controllers": list(self.comparison.controllers),
                      "table": self.comparison.table},
        })



def run(vehicle: str = "parker2007", runs: int = 200, seed: int = 0, duration: Optional[float] = None,
        workers: Optional[int] = None, progress: Optional[Callable[[str], None]] = _stderr_progress) -> Reproduction:
    """Run Case 1, the Case 2 Monte-Carlo (`runs` runs) and the Case 3 comparison (4 controllers
    at dt and dt/2). `duration` shortens every case (for tests); None keeps the paper's 300 s."""
    import fahv

    say = progress or (lambda msg: None)
    started = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()
    timings = {}

    def prepare(sc):
        if duration is not None:
            sc.duration = float(duration)
        return sc

    trims = {}
    for label, (V, h) in (("initial", (7710.0, 85000.0)), ("final", (7810.0, 87000.0))):
        t = fahv.trim(vehicle, V=V, h=h)
        trims[label] = {"V": V, "h": h, "alpha_deg": float(np.degrees(t.alpha)), "phi": t.phi,
                        "delta_e_deg": float(np.degrees(t.delta_e))}

    sc1 = prepare(fahv.scenarios.case1(vehicle))
    say(f"case 1: {sc1.controller}, {sc1.duration:g} s at dt = {sc1.dt:g} s ...")
    t0 = time.perf_counter()
    case1 = fahv.simulate(sc1)
    timings["case1"] = time.perf_counter() - t0
    say(f"case 1: {'ok' if case1.success else 'FAILED: ' + case1.message} ({timings['case1']:.1f} s)")

    sc2 = prepare(fahv.scenarios.case2(vehicle))
    say(f"case 2: Monte-Carlo, {runs} runs of {sc2.duration:g} s (seed {seed}) ...")
    t0 = time.perf_counter()
    last = [0.0]

    def mc_progress(done, total=None, *rest):
        now = time.perf_counter()
        if now - last[0] >= 2.0 or (total is not None and done >= total):
            last[0] = now
            tot = total if total is not None else runs
            say(f"case 2: {done}/{tot} runs ({now - t0:.0f} s)")

    campaign = fahv.monte_carlo(sc2, runs=runs, seed=seed, workers=workers, progress=mc_progress)
    timings["case2"] = time.perf_counter() - t0
    say(f"case 2: {campaign.n_success}/{campaign.runs} runs succeeded ({timings['case2']:.1f} s)")

    sc3 = prepare(fahv.scenarios.case3(vehicle))
    say(f"case 3: 4 controllers at dt = {sc3.dt:g} and {sc3.dt / 2:g} s ...")
    t0 = time.perf_counter()
    comparison = fahv.compare(sc3)
    timings["case3"] = time.perf_counter() - t0
    failed = [f"{c} at dt = {dt:g}" for (c, dt), r in comparison.results.items() if not r.success]
    say(f"case 3: {'all runs ok' if not failed else 'FAILED: ' + ', '.join(failed)} ({timings['case3']:.1f} s)")
    return Reproduction(vehicle, runs, seed, case1, campaign, comparison, timings, trims, duration, started)


def claims(rep: Reproduction) -> list[dict]:
    """The paper's qualitative claims (section 4), each with the number fahv measured and an
    explicit pass criterion. `holds` is None when the number cannot be computed."""
    c1 = rep.case1.metrics
    sc1 = rep.case1.scenario
    cmp = rep.comparison
    camp = rep.campaign
    out = []

    def add(case, claim, measured, criterion, holds):
        out.append({"case": case, "claim": claim, "measured": measured, "criterion": criterion,
                    "holds": None if holds is None else bool(holds)})

    fv, fh = c1.get("final_abs_err_V", np.nan), c1.get("final_abs_err_h", np.nan)
    add("1", "the tracking error is small during the manoeuvre and vanishes asymptotically",
        f"max |e_V|, |e_h| over the last {sc1.final_window:g} s: {_fmt(fv)} ft/s, {_fmt(fh)} ft "
        f"(whole run: {_fmt(c1.get('max_abs_err_V'))} ft/s, {_fmt(c1.get('max_abs_err_h'))} ft)",
        "final |e_V| < 0.01 ft/s and final |e_h| < 0.1 ft", fv < 0.01 and fh < 0.1)
    s1, s2 = c1.get("settle_time_s1", np.nan), c1.get("settle_time_s2", np.nan)
    limit = sc1.duration - sc1.final_window
    add("1", "s1, s2 and their derivatives converge to zero in finite time",
        f"last time above {sc1.settle_eps:g}: s1 chain {_fmt(s1)} s, s2 chain {_fmt(s2)} s",
        f"both settle before t = {limit:g} s (duration - final window)", s1 < limit and s2 < limit)

    def growth(metric, c):
        try:
            g = cmp.dt_growth(metric, c)
            return float(g) if np.isfinite(g) else np.nan
        except (KeyError, ZeroDivisionError, ValueError, TypeError):
            return np.nan

    gh, gs = growth("tv_delta_e", "hosm_smdo"), growth("tv_delta_e", "smc_sign")
    add("1, 3", "the continuous HOSM inputs settle with no chattering; the traditional SMC chatters",
        f"total variation of delta_e at dt/2 over dt: hosm_smdo {_fmt(gh)}, smc_sign {_fmt(gs)}",
        "hosm_smdo within 20 % of 1 (independent of the step) and smc_sign >= 1.8 (about one switch per step)",
        None if not (np.isfinite(gh) and np.isfinite(gs)) else (abs(gh - 1.0) < 0.2 and gs >= 1.8))
    ok = [r for r in camp.summary if r.get("success")]
    wv = max((r.get("final_abs_err_V", np.nan) for r in ok), default=np.nan)
    wh = max((r.get("final_abs_err_h", np.nan) for r in ok), default=np.nan)
    add("2", "velocity and altitude track the commands in spite of the eq (4) uncertainties",
        f"{camp.n_success}/{camp.runs} runs finished; worst final |e_V| {_fmt(wv)} ft/s, worst final |e_h| {_fmt(wh)} ft",
        "every run finishes, worst final |e_V| < 0.01 ft/s and |e_h| < 0.1 ft",
        camp.n_success == camp.runs and wv < 0.01 and wh < 0.1)
    tr = camp.traces
    if tr["alpha"].size and camp.n_success:
        keep = np.array([r["success"] for r in camp.summary], dtype=bool)
        a_end = np.degrees(tr["alpha"][keep, -1])
        g_end = np.degrees(tr["gamma"][keep, -1])
        spread_a, spread_g = float(np.ptp(a_end)), float(np.ptp(g_end))
        add("2", "the steady-state angle of attack differs between runs; the flight-path angle does not",
            f"spread of the final alpha over the runs {spread_a:.3g} deg, of the final gamma {spread_g:.3g} deg",
            "alpha spread > 0.05 deg and > 100 x the gamma spread", spread_a > 0.05 and spread_a > 100 * spread_g)
    return out


# --------------------------------------------------------------------------------------------
# Model provenance and deviations


def provenance_markdown(vehicle_name: str, heading: str = "###") -> str:
    """The coefficient table of one vehicle with units, tag and source."""
    import fahv

    v = fahv.vehicle(vehicle_name)
    rows = v.coefficients()
    counts: dict = {}
    for c in rows:
        counts[c.tag] = counts.get(c.tag, 0) + 1
    lines = [f"{heading} Vehicle `{v.name}`", "", v.description, "",
             "Tags: " + ", ".join(f"{t} x {n}" for t, n in sorted(counts.items())) + f" ({len(rows)} coefficients).", "",
             "| section | coefficient | value | units | tag | source |", "|---|---|---|---|---|---|"]
    for c in rows:
        val = _value(c.value)
        lines.append(f"| {c.section} | `{c.key}` | {val} | {_cell(c.units)} | {c.tag} | {_cell(c.source)} |")
    return "\n".join(lines)


def _value(x: Any) -> str:
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(y) for y in x) + "]"
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return f"{x:.6g}"
    return str(x)


def tag_legend_markdown() -> str:
    return "\n".join(["| tag | meaning |", "|---|---|"] + [f"| {t} | {m} |" for t, m in TAGS.items()])


def provenance_document() -> str:
    """docs/model-provenance.md, generated from the shipped vehicle files."""
    import fahv

    parts = [
        "# Model provenance",
        "",
        "<!-- Generated by `python -m fahv.report --write-provenance docs/model-provenance.md` from the",
        "     coefficient tables of python/fahv/vehicles/*.toml; do not edit by hand. -->",
        "",
        "Every coefficient of a shipped vehicle is an inline table `{ value, units, tag, source }` in its",
        "TOML file; `fahv.vehicle(name).coefficients()` returns them. This page lists them all, with the",
        "confidence tags below. Why the paper's own (Fiorentini 2009) coefficients are not used:",
        "`docs/paper-deviations.md` D1; how `fahv-derived` was fitted: `docs/physics-model.md`.",
        "",
        "## Confidence tags",
        "",
        tag_legend_markdown(),
        "",
        "## Vehicles",
        "",
    ]
    for name in fahv.vehicles():
        parts += [provenance_markdown(name, "###"), ""]
    return "\n".join(parts)


def _cell(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def deviations_markdown() -> str:
    """The text of docs/paper-deviations.md: from the source tree when fahv runs from a
    checkout, else the copy shipped in the package (`fahv/data/paper-deviations.md`)."""
    src = Path(__file__).resolve().parents[2] / "docs" / "paper-deviations.md"
    for p in (src, PACKAGE_DATA / "paper-deviations.md"):
        if p.is_file():
            return p.read_text(encoding="utf-8")
    return "(docs/paper-deviations.md is not available in this installation)"


def _demote(md: str, levels: int = 1) -> str:
    """Push every heading down `levels` levels (the document's title becomes a section)."""
    out = []
    fence = False
    for line in md.splitlines():
        if line.startswith("```"):
            fence = not fence
        if not fence and re.match(r"^#{1,5} ", line):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


# --------------------------------------------------------------------------------------------
# Markdown report


def _fmt(v: Any) -> str:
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


def _metric_rows(metrics: dict, keys) -> list[str]:
    lines = ["| metric | value | unit | definition |", "|---|---|---|---|"]
    for k in keys:
        if k in metrics:
            unit, meaning = METRIC_INFO.get(k, ("", ""))
            lines.append(f"| `{k}` | {_fmt(metrics[k])} | {unit} | {_cell(meaning)} |")
    return lines


def _figure(key: str) -> str:
    file, caption = FIGURES[key]
    return f"![{caption}]({file})\n\n*{caption}*"


def markdown(rep: Reproduction, figures: dict) -> str:
    """The report as Markdown; `figures` maps FIGURES keys to written PNG names."""
    from . import __version__

    m = rep.metrics()
    c1 = rep.case1
    sc1 = c1.scenario
    L: list[str] = []
    add = L.append
    add("# fahv reproduction of Wang, Zong, Su & Tian (2014)")
    add("")
    add("*Continuous high order sliding mode controller design for a flexible air-breathing hypersonic vehicle*, "
        "ISA Transactions 53 (2014) 690-698, reproduced by fahv.")
    add("")
    add("| run | |")
    add("|---|---|")
    add(f"| fahv version | {__version__} |")
    add(f"| vehicle (truth and design model) | `{rep.vehicle}` |")
    add(f"| started (UTC) | {rep.started} |")
    add(f"| machine | {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, {platform.system()} |")
    add(f"| wall time | case 1 {rep.timings.get('case1', 0):.1f} s, case 2 {rep.timings.get('case2', 0):.1f} s, "
        f"case 3 {rep.timings.get('case3', 0):.1f} s |")
    add(f"| simulated time per run | {sc1.duration:g} s at dt = {sc1.dt:g} s (RK4){' - SHORTENED for a quick check, not the paper' if rep.duration is not None else ''} |")
    add(f"| overall | {'every run finished' if rep.success else '**some runs failed (see below)**'} |")
    add("")
    add("The vehicle is not the paper's: the paper's flexible coefficient set is not public, so the "
        "trims differ from its Table 1 (deviation D1 below; model provenance in its own section).")
    add("")
    add("| trim | V [ft/s] | h [ft] | alpha, paper [deg] | alpha, fahv [deg] | phi, fahv | delta_e, fahv [deg] |")
    add("|---|---|---|---|---|---|---|")
    for k in ("initial", "final"):
        t, p = rep.trims[k], PAPER_TABLE1[k]
        add(f"| {k} | {t['V']:g} | {t['h']:g} | {p['alpha_deg']:.4f} | {t['alpha_deg']:.4f} | {t['phi']:.4f} | {t['delta_e_deg']:.4f} |")
    add("")

    add("## The paper's claims, checked")
    add("")
    add("Each qualitative claim of the paper's section 4 with the number measured here and the "
        "criterion used (fahv's, stated; the paper gives no numbers).")
    add("")
    add("| case | claim | measured | criterion | holds |")
    add("|---|---|---|---|---|")
    for c in claims(rep):
        verdict = "n/a" if c["holds"] is None else ("yes" if c["holds"] else "**no**")
        add(f"| {c['case']} | {_cell(c['claim'])} | {_cell(c['measured'])} | {_cell(c['criterion'])} | {verdict} |")
    add("")

    add("## Case 1: nominal test (Figs. 2-4)")
    add("")
    add(f"From trim at 7710 ft/s, 85 000 ft: +100 ft/s and +2000 ft steps through the prefilter "
        f"(omega_f = 0.06 rad/s, zeta_f = 0.95), controller `{sc1.controller}`, nominal aerodynamics. "
        f"Result: {'completed' if c1.success else '**FAILED**: ' + c1.message}. Metric windows: "
        f"tracking from {sc1.tracking_from:g} s, chattering from {sc1.chatter_from:g} s, final {sc1.final_window:g} s.")
    add("")
    L.extend(_metric_rows(c1.metrics, CASE1_METRICS))
    add("")
    for key in ("fig2a", "fig2b", "fig3", "fig4"):
        if key in figures:
            add(_figure(key))
            add("")

    camp = rep.campaign
    add("## Case 2: Monte-Carlo test (Fig. 5)")
    add("")
    add(f"{camp.runs} runs of Case 1, each with multipliers on C_L, C_D, C_M and C_T drawn uniformly in "
        f"[0.9, 1.1] (eq. 4; deviation D5), seed {rep.seed}. **{camp.n_success} of {camp.runs} runs finished.**")
    add("")
    stats = m["case2"]["stats"]
    if stats:
        add("Statistics over the runs that finished:")
        add("")
        add("| metric | min | median | max | unit |")
        add("|---|---|---|---|---|")
        for k, s in stats.items():
            add(f"| `{k}` | {_fmt(s['min'])} | {_fmt(s['median'])} | {_fmt(s['max'])} | {METRIC_INFO.get(k, ('', ''))[0]} |")
        add("")
    worst = m["case2"]["worst"]
    if worst:
        rows = {r["run"]: r for r in m["case2"]["summary"]}
        add("Worst runs (largest value over the runs that finished):")
        add("")
        add("| metric | worst value | unit | run | C_L | C_D | C_M | C_T |")
        add("|---|---|---|---|---|---|---|---|")
        for k in CASE2_METRICS:
            if k in worst:
                w = worst[k]
                r = rows.get(w["run"], {})
                add(f"| `{k}` | {_fmt(w['value'])} | {METRIC_INFO.get(k, ('', ''))[0]} | {w['run']} | "
                    + " | ".join(_fmt(r.get(c)) for c in ("C_L", "C_D", "C_M", "C_T")) + " |")
        add("")
    fails = m["case2"]["failures"]
    if fails:
        add(f"Failed runs ({len(fails)}): " + "; ".join(f"run {f['run']}: {f['message']}" for f in fails[:20])
            + (" ..." if len(fails) > 20 else ""))
        add("")
    for key in ("fig5", "fig5_hist"):
        if key in figures:
            add(_figure(key))
            add("")

    cmp = rep.comparison
    add("## Case 3: comparison with the traditional SMC (Fig. 6)")
    add("")
    add(f"The four controllers on Case 1's manoeuvre ({cmp.scenario.name}), each at dt = "
        + " and ".join(f"{d:g} s" for d in cmp.dts)
        + ". A sign-function law chatters: its total variation (`tv_*`) grows as the step shrinks, "
        "while a continuous law's converges.")
    add("")
    add(cmp.markdown_table())
    add("")
    try:
        add("Total variation of delta_e at the smaller step over the larger: "
            + ", ".join(f"`{c}` {cmp.dt_growth('tv_delta_e', c):.3g}" for c in cmp.controllers) + ".")
        add("")
    except (ZeroDivisionError, KeyError, ValueError, TypeError):
        pass
    for key in ("fig6e", "fig6f"):
        if key in figures:
            add(_figure(key))
            add("")

    add("## Model provenance")
    add("")
    add("Every coefficient of the vehicle used above, with its confidence tag:")
    add("")
    add(tag_legend_markdown())
    add("")
    add(provenance_markdown(rep.vehicle, "###"))
    add("")
    add("## Deviations from the paper")
    add("")
    dev = deviations_markdown()
    dev = re.sub(r"\A# [^\n]*\n", "", dev)  # the document title
    add(_demote(dev, 1).strip())
    add("")
    return "\n".join(L)


# --------------------------------------------------------------------------------------------
# A small Markdown -> HTML converter (headings, paragraphs, lists, tables, code, emphasis,
# images), enough for the report and the deviations document; no dependency.


def _inline(text: str, images: Optional[dict] = None) -> str:
    codes: list[str] = []

    def keep_code(m):
        codes.append(f"<code>{html.escape(m.group(1))}</code>")
        return f"\x00{len(codes) - 1}\x00"

    text = re.sub(r"`([^`]+)`", keep_code, text)
    out = html.escape(text, quote=False)

    def img(m):
        alt, src = m.group(1), m.group(2)
        data = (images or {}).get(src, src)
        return f'<img src="{html.escape(data, quote=True)}" alt="{html.escape(alt, quote=True)}">'

    out = re.sub(r"!\[([^\]]*)\]\(([^)\s]+)\)", img, out)
    out = re.sub(r"(?<![\w\"=])\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', out)
    out = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", out)
    out = re.sub(r"(?<![\w*])\*([^*\s][^*]*?)\*(?![\w*])", r"<em>\1</em>", out)
    return re.sub("\x00(\\d+)\x00", lambda m: codes[int(m.group(1))], out)


def markdown_to_html(md: str, images: Optional[dict] = None) -> str:
    """HTML body of a Markdown text; `images` maps image paths to replacement srcs."""
    lines = md.splitlines()
    out: list[str] = []
    i = 0
    slug_seen: dict = {}

    def slug(text):
        s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"
        n = slug_seen.get(s, 0)
        slug_seen[s] = n + 1
        return s if n == 0 else f"{s}-{n}"

    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
            continue
        if line.startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1:j])) + "</code></pre>")
            i = j + 1
            continue
        if line.lstrip().startswith("<!--"):
            while i < len(lines) and "-->" not in lines[i]:
                i += 1
            i += 1
            continue
        m = re.match(r"^(#{1,6}) (.*)$", line)
        if m:
            n, text = len(m.group(1)), m.group(2).strip()
            out.append(f'<h{n} id="{slug(re.sub("[`*]", "", text))}">{_inline(text, images)}</h{n}>')
            i += 1
            continue
        if line.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(lines[i])
                i += 1
            out.append(_table(rows, images))
            continue
        m = re.match(r"^(\s*)([-*]|\d+\.) ", line)
        if m:
            ordered = m.group(2)[0].isdigit()
            items: list[str] = []
            while i < len(lines):
                cur = lines[i]
                mm = re.match(r"^\s*([-*]|\d+\.) (.*)$", cur)
                if mm and len(cur) - len(cur.lstrip()) <= len(m.group(1)):
                    items.append(mm.group(2))
                elif cur.strip() and (cur.startswith(" ") or cur.startswith("\t")) and items:
                    items[-1] += " " + cur.strip()
                else:
                    break
                i += 1
            tag = "ol" if ordered else "ul"
            out.append(f"<{tag}>" + "".join(f"<li>{_inline(it, images)}</li>" for it in items) + f"</{tag}>")
            continue
        para = []
        while i < len(lines) and lines[i].strip() and not re.match(r"^(#{1,6} |\||```|\s*([-*]|\d+\.) )", lines[i]):
            para.append(lines[i].strip())
            i += 1
        text = " ".join(para)
        if re.fullmatch(r"!\[[^\]]*\]\([^)\s]+\)", text):
            out.append(f"<figure>{_inline(text, images)}</figure>")
        else:
            out.append(f"<p>{_inline(text, images)}</p>")
    return "\n".join(out)


def _table(rows: list[str], images) -> str:
    def cells(row):
        row = row.strip().strip("|")
        parts = re.split(r"(?<!\\)\|", row)
        return [p.strip().replace("\\|", "|") for p in parts]

    head = cells(rows[0])
    body = [cells(r) for r in rows[2:]] if len(rows) > 1 and set(rows[1].replace("|", "").strip()) <= set("-: ") else [cells(r) for r in rows[1:]]
    h = "".join(f"<th>{_inline(c, images)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{_inline(c, images)}</td>" for c in r) + "</tr>" for r in body)
    return f'<div class="table"><table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table></div>'


CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1.5em; color: #1b1f23; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .3em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .2em; margin-top: 2em; }
h3, h4 { margin-top: 1.4em; }
code { background: #f2f2f2; padding: 0 .25em; border-radius: 3px; font-size: 90%; }
pre { background: #f6f8fa; padding: .8em; overflow-x: auto; }
div.table { overflow-x: auto; margin: .8em 0; }
table { border-collapse: collapse; font-size: 88%; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #eef1f4; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 1.2em 0 .2em 0; }
figure img, p img { max-width: 100%; height: auto; border: 1px solid #ddd; }
nav { background: #f6f8fa; padding: .5em 1em; border: 1px solid #ddd; }
"""


def html_document(md: str, images: dict, title: str) -> str:
    """A self-contained HTML page: inline CSS, images as data URIs."""
    body = markdown_to_html(md, images)
    toc = "".join(f'<li><a href="#{m.group(1)}">{m.group(2)}</a></li>'
                  for m in re.finditer(r'<h2 id="([^"]+)">(.*?)</h2>', body))
    body = body.replace("<h2 ", f"<nav><strong>Contents</strong><ul>{toc}</ul></nav>\n<h2 ", 1) if toc else body
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n")


# --------------------------------------------------------------------------------------------


def _save(fig, path: Path, dpi: int) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def figures(rep: Reproduction) -> dict:
    """FIGURES key -> matplotlib Figure for every figure of the report."""
    cmp = rep.comparison
    dt0 = cmp.dts[0]
    smc = "smc_sign" if ("smc_sign", dt0) in cmp.results else cmp.controllers[0]
    makers = {
        "fig2a": rep.case1.plot,
        "fig2b": rep.case1.plot_flight_states,
        "fig3": rep.case1.plot_elastic,
        "fig4": rep.case1.plot_sliding,
        "fig5": rep.campaign.plot,
        "fig5_hist": rep.campaign.plot_histograms,
        "fig6e": cmp.plot,
        "fig6f": cmp.results[(smc, dt0)].plot_flight_states,
    }
    return makers


def write(rep: Reproduction, out: Union[str, os.PathLike], dpi: int = 110,
          progress: Optional[Callable[[str], None]] = _stderr_progress) -> dict:
    """Write the figures (PNG), report.md, report.html and metrics.json into `out`.
    Returns name -> path of everything written."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    say = progress or (lambda msg: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict = {}
    for key, make in figures(rep).items():
        name = FIGURES[key][0]
        _save(make(), out / name, dpi)
        written[key] = out / name
    say(f"wrote {len(written)} figures to {out}")
    md = markdown(rep, {k: FIGURES[k][0] for k in written})
    (out / "report.md").write_text(md, encoding="utf-8")
    images = {}
    for key, p in written.items():
        images[p.name] = "data:image/png;base64," + base64.b64encode(p.read_bytes()).decode("ascii")
    (out / "report.html").write_text(html_document(md, images, "fahv reproduction of Wang et al. (2014)"), encoding="utf-8")
    (out / "metrics.json").write_text(json.dumps(rep.metrics(), indent=2), encoding="utf-8")
    written.update({"report.md": out / "report.md", "report.html": out / "report.html", "metrics.json": out / "metrics.json"})
    say(f"wrote {out / 'report.md'} and {out / 'report.html'}")
    return written


def reproduce(out: Union[str, os.PathLike] = "results", runs: int = 200, vehicle: str = "parker2007", seed: int = 0,
              duration: Optional[float] = None, workers: Optional[int] = None,
              progress: Optional[Callable[[str], None]] = _stderr_progress) -> tuple[Reproduction, dict]:
    """`run` then `write`: the whole of `fahv reproduce`."""
    rep = run(vehicle=vehicle, runs=runs, seed=seed, duration=duration, workers=workers, progress=progress)
    return rep, write(rep, out, progress=progress)


def _main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m fahv.report", description="maintenance of the generated documents")
    p.add_argument("--write-provenance", metavar="PATH", help="write docs/model-provenance.md")
    p.add_argument("--write-deviations", metavar="PATH",
                   help="copy docs/paper-deviations.md to PATH (python/fahv/data/paper-deviations.md is the packaged copy)")
    a = p.parse_args(argv)
    if a.write_provenance:
        Path(a.write_provenance).write_text(provenance_document() + "\n", encoding="utf-8")
    if a.write_deviations:
        src = Path(__file__).resolve().parents[2] / "docs" / "paper-deviations.md"
        Path(a.write_deviations).write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())

"""Monte-Carlo campaigns (Case 2, Fig 5): parallel, reproducible, resumable, distributed.

Each run's random draws depend only on (seed, run index), so a campaign gives bitwise the
same results whatever the number of workers, the executor or the order of completion.
Work travels as picklable `(Scenario, run indices)` chunks; native objects are built
inside the worker.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from . import _core
from ._progress import Progress, ProgressArg
from ._validate import number
from .errors import InvalidInputError
from .plant import INPUT_NAMES, STATE_NAMES, UNCERTAINTY_KEYS
from .scenario import Scenario

TRACE_SIGNALS = ("V", "h", "phi_c", "delta_e", "alpha", "gamma", "V_d", "h_d")
MANIFEST = "manifest.json"
RUN_KEYS = ("V0", "h0", "mass_scale", "inertia_scale")


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during `monte_carlo`; `.campaign` holds every run finished before it."""

    def __init__(self, campaign: Campaign) -> None:
        super().__init__(f"Monte-Carlo interrupted after {len(campaign.summary)} of {campaign.runs} runs")
        self.campaign = campaign


DISPERSIONS = ("V0", "h0", "mass", "inertia")


def _draws(seed: int, run: int, bound: float) -> tuple[dict, dict]:
    """A run's draws from its own stream: the four multipliers first, then one number in
    [-1, 1] per dispersion in the fixed order of DISPERSIONS (declared or not), so adding a
    dispersion never changes the multipliers of a run."""
    rng = np.random.default_rng([int(seed), int(run)])
    unc = dict(zip(UNCERTAINTY_KEYS, (1.0 + rng.uniform(-bound, bound, len(UNCERTAINTY_KEYS))).tolist()))
    return unc, dict(zip(DISPERSIONS, rng.uniform(-1.0, 1.0, len(DISPERSIONS))))


def draw_multipliers(seed: int, run: int, bound: float = 0.1) -> dict:
    """The eq (4) multipliers of one run: uniform in [1 - bound, 1 + bound] per coefficient."""
    return _draws(seed, run, bound)[0]


def _run_scenario(scenario: Scenario, seed: int, run: int, bound: float, record_every: int) -> Scenario:
    """The run's copy of the scenario, with its multipliers and dispersions."""
    unc, z = _draws(seed, run, bound)
    # The half-widths were checked by the core's schema (Scenario.validate) before any run.
    w = {k: float(scenario.dispersions.get(k, 0.0)) for k in DISPERSIONS}
    return scenario.copy(
        uncertainty=unc, record_every=record_every,
        V0=scenario.V0 + w["V0"] * z["V0"], h0=scenario.h0 + w["h0"] * z["h0"],
        mass_scale=scenario.mass_scale * (1 + w["mass"] * z["mass"]),
        inertia_scale=scenario.inertia_scale * (1 + w["inertia"] * z["inertia"]),
    )


def _traces(out: dict) -> dict:
    states, inputs = out["states"], out["inputs"]
    tr = {n: states[STATE_NAMES.index(n)] for n in ("V", "h", "alpha", "gamma")}
    tr.update({n: inputs[INPUT_NAMES.index(n)] for n in ("phi_c", "delta_e")})
    tr["V_d"], tr["h_d"] = out["ref_V"][0], out["ref_h"][0]
    # Copies: a row view would keep the run's whole (channels, samples) buffer alive.
    return {k: np.array(tr[k]) for k in TRACE_SIGNALS}


def run_chunk(scenario: Scenario, runs: Sequence[int], seed: int, bound: float, record_every: int,
              threads: int = 1) -> list[dict]:
    """Run some of a campaign's runs; returns one plain record per run (picklable)."""
    scs = [_run_scenario(scenario, seed, i, bound, record_every) for i in runs]
    _, truth, design = scenario.native_args()  # one vehicle load for the chunk
    outs = _core.simulate_many([(s.to_spec(), truth, design) for s in scs], max(1, int(threads)))
    records = []
    for i, sc, out in zip(runs, scs, outs):
        rec = {"run": int(i), **sc.uncertainty, "V0": sc.V0, "h0": sc.h0, "mass_scale": sc.mass_scale,
               "inertia_scale": sc.inertia_scale}
        if isinstance(out, BaseException):
            rec.update(success=False, message=f"rejected: {out}", t_end=0.0, time=np.zeros(0),
                       traces={k: np.zeros(0) for k in TRACE_SIGNALS}, metrics={})
        else:
            rec.update(success=bool(out["success"]), message=str(out["message"]), t_end=float(out["t_end"]),
                       time=np.asarray(out["time"]), traces=_traces(out), metrics=dict(out["metrics"]))
        records.append(rec)
    return records


@dataclass
class Campaign:
    """Finished runs of a campaign, sorted by run index."""

    scenario: Scenario = field(repr=False)
    runs: int
    seed: int
    bound: float
    record_every: int
    records: list = field(repr=False, default_factory=list)
    wall_time: float = 0.0

    def __repr__(self) -> str:
        return (f"<Campaign {getattr(self.scenario, 'name', '?')}: {len(self.records)}/{self.runs} runs, "
                f"{self.n_success} succeeded, seed {self.seed}>")

    @property
    def n_success(self) -> int:
        return sum(r["success"] for r in self.records)

    @property
    def summary(self) -> list[dict]:
        """One row per run: run, multipliers, success, message, t_end and every metric."""
        rows = []
        for r in self.records:
            row = {k: r[k] for k in ("run", *UNCERTAINTY_KEYS, *RUN_KEYS, "success", "message", "t_end")}
            row.update(r["metrics"])
            rows.append(row)
        return rows

    def to_pandas(self):
        """`summary` as a DataFrame indexed by run (needs ``fahv[pandas]``);
        ``df.attrs["units"]`` maps every column to its unit."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas() needs pandas: pip install 'fahv[pandas]'") from None
        from .report._text import METRIC_INFO

        df = pd.DataFrame(self.summary).set_index("run")
        units = {**dict.fromkeys(UNCERTAINTY_KEYS, "-"), "V0": "ft/s", "h0": "ft", "mass_scale": "-",
                 "inertia_scale": "-", "success": "", "message": "", "t_end": "s"}
        df.attrs["units"] = {c: units.get(c, METRIC_INFO.get(c, ("",))[0]) for c in df.columns}
        return df

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: runs, successes, duration and the worst metrics."""
        from .report._text import metric_unit, metric_value
        from .result import HTML_METRICS, _esc, html_table

        rows = [("scenario", _esc(getattr(self.scenario, "name", "?"))),
                ("runs", f"{len(self.records)}/{self.runs} (seed {self.seed}, bound {self.bound:g})"),
                ("success", f"{self.n_success} of {len(self.records)}"),
                ("duration", f"{getattr(self.scenario, 'duration', float('nan')):g} s per run, "
                             f"wall {self.wall_time:.3g} s")]
        for k, w in self.worst().items():
            if k in HTML_METRICS:
                rows.append((f"worst {k} [{metric_unit(k)}]", f"{_esc(metric_value(k, w['value']))} (run {w['run']})"))
        return html_table("Campaign", rows)

    @property
    def time(self) -> np.ndarray:
        longest = max(self.records, key=lambda r: r["time"].size, default=None)
        return np.zeros(0) if longest is None else longest["time"]

    @property
    def traces(self) -> dict:
        """name -> (runs, n) array; a run that stopped early is NaN after its stop."""
        n = self.time.size
        out = {}
        for k in TRACE_SIGNALS:
            a = np.full((len(self.records), n), np.nan)
            for i, r in enumerate(self.records):
                a[i, : r["traces"][k].size] = r["traces"][k]
            out[k] = a
        return out

    def worst(self) -> dict:
        """Largest value of each metric over the successful runs (and the run it came from)."""
        ok = [r for r in self.records if r["success"]]
        if not ok:
            return {}
        out = {}
        for k in ok[0]["metrics"]:
            r = max(ok, key=lambda rr: rr["metrics"][k])
            out[k] = {"value": r["metrics"][k], "run": r["run"]}
        return out

    def plot(self, ax=None):
        """Fig 5: V, h, phi_c, delta_e, alpha, gamma of every run (3 x 2 panels).

        ax=None draws a new figure and returns it; an array of 6 Axes draws there and
        returns them (shaped as given)."""
        from .plotting import _done, _fig

        tr, t, ax_in = self.traces, self.time, ax
        fig, axes = _fig(3, 2, size=(11, 9), ax=ax)
        panels = (("V", "V [ft/s]", 1.0), ("h", "h [ft]", 1.0), ("phi_c", r"$\phi_c$", 1.0),
                  ("delta_e", r"$\delta_e$ [deg]", 180 / np.pi), ("alpha", r"$\alpha$ [deg]", 180 / np.pi),
                  ("gamma", r"$\gamma$ [deg]", 180 / np.pi))
        for ax, (k, label, scale) in zip(axes.flat, panels):
            ax.plot(t, (tr[k] * scale).T, lw=0.5, alpha=0.35, color="tab:blue")
            if k in ("V", "h"):
                ax.plot(t, tr[k + "_d"][0], "k--", lw=1, label="reference")
                ax.legend(loc="lower right")
            ax.set_ylabel(label)
        return _done(fig, axes, ax_in, f"Monte-Carlo: {len(self.records)} runs, C_L, C_D, C_M, C_T x "
                     f"U[{1 - self.bound:g}, {1 + self.bound:g}] ({self.n_success} succeeded)")

    def plot_histograms(self, metrics: Sequence[str] = ("max_abs_err_V_after", "max_abs_err_h_after",
                                                          "final_abs_err_V", "final_abs_err_h"), ax=None):
        """Histograms of tracking metrics over the successful runs, titled in words (one
        panel per metric). ax=None draws a new figure and returns it; one Axes per metric
        draws there and returns them (shaped as given)."""
        from matplotlib.ticker import MaxNLocator

        from .plotting import _done, _fig

        ax_in = ax
        fig, axes = _fig(1, len(metrics), size=(3.4 * len(metrics), 3.4), ax=ax)
        ok = [r for r in self.records if r["success"]]
        for ax, k in zip(axes.flat, metrics):
            vals = np.array([r["metrics"][k] for r in ok], dtype=float)
            vals = vals[np.isfinite(vals)]
            title, unit = _histogram_words(k, self.scenario)
            scale = 10.0 ** np.floor(np.log10(np.max(np.abs(vals)))) if vals.size and np.any(vals) else 1.0
            if 1e-2 <= scale <= 1e3:
                scale = 1.0
            ax.hist(vals / scale, bins=20)
            ax.set_title(title, fontsize=9)
            ax.set_xlabel(f"[{unit}]" if scale == 1.0 else f"[{scale:.0e} {unit}]")
            ax.set_ylabel("runs")
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        return _done(fig, axes, ax_in, f"Tracking metrics over the campaign ({len(ok)} successful runs)")


def _histogram_words(metric: str, scenario: Any) -> tuple[str, str]:
    """(title, unit) of a metric's histogram."""
    start = getattr(scenario, "tracking_from", 30.0)
    window = getattr(scenario, "final_window", 10.0)
    words = {
        "max_abs_err_V_after": (f"max |V - V_d| after {start:g} s", "ft/s"),
        "max_abs_err_h_after": (f"max |h - h_d| after {start:g} s", "ft"),
        "final_abs_err_V": (f"max |V - V_d| over the last {window:g} s", "ft/s"),
        "final_abs_err_h": (f"max |h - h_d| over the last {window:g} s", "ft"),
        "max_abs_err_V": ("max |V - V_d| over the run", "ft/s"),
        "max_abs_err_h": ("max |h - h_d| over the run", "ft"),
    }
    return words.get(metric, (metric.replace("_", " "), "-"))


# ---- persistence ------------------------------------------------------------------------

def _fingerprint(scenario: Scenario, seed: int, bound: float, record_every: int, runs: int) -> dict:
    desc, truth, design = scenario.native_args()
    desc["truth"] = truth.text
    desc["design"] = design.text if design is not None else None
    blob = json.dumps(desc, sort_keys=True, default=str).encode()
    return {"scenario_sha256": hashlib.sha256(blob).hexdigest(), "seed": int(seed), "bound": float(bound),
            "record_every": int(record_every), "runs": int(runs), "scenario_name": scenario.name,
            "fahv_version": _core.__version__}


def _run_path(out: Path, run: int) -> Path:
    return out / f"run-{run:06d}.npz"


def _save_record(out: Path, rec: dict) -> None:
    meta = {k: rec[k] for k in ("run", *UNCERTAINTY_KEYS, *RUN_KEYS, "success", "message", "t_end", "metrics")}
    arrays = {f"trace_{k}": v for k, v in rec["traces"].items()}
    final = _run_path(out, rec["run"])
    tmp = final.with_name(final.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, time=rec["time"], meta=np.array(json.dumps(meta)), **arrays)
    os.replace(tmp, final)  # atomic: a run file is complete or absent


def _load_record(path: Path) -> dict:
    with np.load(path) as z:
        rec = json.loads(str(z["meta"]))
        rec["time"] = z["time"]
        rec["traces"] = {k: z[f"trace_{k}"] for k in TRACE_SIGNALS}
    return rec


def _open_store(out: Path, fp: dict) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    mpath = out / MANIFEST
    if mpath.exists():
        old = json.loads(mpath.read_text())
        for k in ("scenario_sha256", "seed", "bound", "record_every"):
            if old.get(k) != fp[k]:
                raise InvalidInputError(f"out: {out} holds a different campaign ({k} differs); use another folder", field="out")
        fp = {**old, "runs": max(old.get("runs", 0), fp["runs"])}
    mpath.write_text(json.dumps(fp, indent=2))
    done = {}
    for p in sorted(out.glob("run-*.npz")):
        rec = _load_record(p)
        done[rec["run"]] = rec
    return done


# ---- the campaign -----------------------------------------------------------------------

def monte_carlo(scenario: Scenario, runs: int = 200, seed: int = 0, workers: Optional[int] = None,
                executor: Optional[Executor] = None, out: Union[str, os.PathLike, None] = None,
                progress: ProgressArg = None, record_every: int = 100,
                bound: float = 0.1, chunk_size: Optional[int] = None) -> Campaign:
    """Run `runs` copies of `scenario` under the eq (4) aerodynamic uncertainty.

    The truth plant's C_L, C_D, C_M, C_T are multiplied by draws from
    U[1 - bound, 1 + bound]; the controller stays nominal.

    Parameters
    ----------
    scenario : Scenario
        The run every draw starts from.
    runs : int
        Number of runs (>= 1).
    seed : int
        Seed; run ``i`` draws from its own ``(seed, i)`` stream.
    workers : int, optional
        Native threads (default: all cores).
    executor : concurrent.futures.Executor, optional
        Any executor (e.g. ``dask.distributed.Client(...).get_executor()``); it then
        receives picklable chunks.
    out : str or os.PathLike, optional
        Folder where each finished run is saved at once; calling again with the same
        folder resumes, skipping finished runs.
    progress : bool or callable, optional
        None: a tqdm bar with ETA when stderr is a terminal; True: always a bar; False:
        none; a callable ``progress(done, total)`` is called after every chunk.
    record_every : int
        Keep every n-th sample of the traces.
    bound : float
        Half-width of the multipliers' box (< 1).
    chunk_size : int, optional
        Runs per unit of work.

    Returns
    -------
    Campaign
        The finished runs, sorted by run index.

    Raises
    ------
    CampaignInterrupted
        On Ctrl-C (a KeyboardInterrupt), carrying the runs finished before it.
    InvalidInputError
        On invalid arguments, before any run.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}", field="scenario")
    if not isinstance(runs, (int, np.integer)) or runs < 1:
        raise InvalidInputError(f"runs: must be an integer >= 1, got {runs!r}", field="runs")
    if not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InvalidInputError(f"record_every: must be an integer >= 1, got {record_every!r}", field="record_every")
    bound = number(bound, "bound", minimum=0.0)
    if bound >= 1:
        raise InvalidInputError(f"bound: must be < 1, got {bound}", field="bound")
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise InvalidInputError(f"workers: must be >= 1, got {workers}", field="workers")
    scenario.validate()  # once, before any work starts

    t0 = time.perf_counter()
    store = Path(out) if out is not None else None
    done: dict = _open_store(store, _fingerprint(scenario, seed, bound, record_every, runs)) if store else {}
    done = {k: v for k, v in done.items() if k < runs}
    todo = [i for i in range(runs) if i not in done]
    camp = Campaign(scenario, runs, int(seed), bound, int(record_every))
    bar = Progress(len(todo), progress, "Monte-Carlo")
    size = chunk_size or (4 * workers if executor is None else 4)
    chunks = [todo[i: i + size] for i in range(0, len(todo), size)]

    def finish(records: list) -> None:
        for rec in records:
            if store is not None:
                _save_record(store, rec)
            done[rec["run"]] = rec
        bar.update(len(records))

    try:
        if executor is None:
            for chunk in chunks:
                finish(run_chunk(scenario, chunk, seed, bound, record_every, workers))
        else:
            futures = [executor.submit(run_chunk, scenario, c, seed, bound, record_every, 1) for c in chunks]
            try:
                for fut in as_completed(futures):
                    finish(fut.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    except KeyboardInterrupt:
        bar.close()
        camp.records = [done[k] for k in sorted(done)]
        camp.wall_time = time.perf_counter() - t0
        raise CampaignInterrupted(camp) from None
    bar.close()
    camp.records = [done[k] for k in sorted(done)]
    camp.wall_time = time.perf_counter() - t0
    return camp

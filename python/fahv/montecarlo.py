"""Monte-Carlo campaigns (Case 2, Fig 5): parallel, reproducible, resumable, distributed.

Each run's random draws depend only on (seed, run index), so a campaign gives bitwise the
same results whatever the number of workers, the executor or the order of completion.
Work travels as picklable `(Scenario, run indices)` chunks; native objects are built
inside the worker. With `out=`, every finished run is stored at once in a campaign folder
(`_campaign_store`) that survives any interruption, SIGKILL included, and resumes bitwise.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import os
import threading
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np

from . import _core
from ._campaign_store import MANIFEST, RUN_KEYS, TRACE_SIGNALS, CampaignStore, fingerprint
from ._chunks import run_chunks
from ._files import as_path
from ._lanes import check_lanes
from ._progress import Progress, ProgressArg
from .errors import FahvError, InvalidInputError
from .limits import human_bytes, whole
from .plant import UNCERTAINTY_KEYS
from .scenario import Scenario, owns_scenario

__all__ = ["MANIFEST", "TRACE_SIGNALS", "Campaign", "CampaignInterrupted", "draw_multipliers", "monte_carlo",
           "run_chunk"]


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during `monte_carlo`; `.campaign` holds every run finished before it."""

    def __init__(self, campaign: Campaign) -> None:
        super().__init__(f"Monte-Carlo interrupted after {len(campaign.summary)} of {campaign.runs} runs")
        self.campaign = campaign


DISPERSIONS = ("V0", "h0", "mass", "inertia")


def _draws(seed: int, run: int, bound: float) -> tuple[dict, dict, int]:
    """A run's draws from its own stream: the four multipliers first, then one number in
    [-1, 1] per dispersion in the fixed order of DISPERSIONS (declared or not), so adding a
    dispersion never changes the multipliers of a run; last, the seed of its sensor noise."""
    rng = np.random.default_rng([int(seed), int(run)])
    unc = dict(zip(UNCERTAINTY_KEYS, (1.0 + rng.uniform(-bound, bound, len(UNCERTAINTY_KEYS))).tolist()))
    z = dict(zip(DISPERSIONS, rng.uniform(-1.0, 1.0, len(DISPERSIONS))))
    return unc, z, int(rng.integers(0, 2**63))


def draw_multipliers(seed: int, run: int, bound: float = 0.1) -> dict:
    """The eq (4) multipliers of one run: uniform in [1 - bound, 1 + bound] per coefficient."""
    return _draws(seed, run, bound)[0]


def _run_scenario(scenario: Scenario, seed: int, run: int, bound: float, record_every: int) -> Scenario:
    """The run's copy of the scenario, with its multipliers and dispersions."""
    unc, z, noise_seed = _draws(seed, run, bound)
    # The half-widths were checked by the core's schema (Scenario.validate) before any run.
    w = {k: float(scenario.dispersions.get(k, 0.0)) for k in DISPERSIONS}
    # Each run its own sensor noise, from its stream and the scenario's sensor seed.
    sensor = dict(scenario.sensor)
    if isinstance(sensor.get("noise"), dict) and any(sensor["noise"].values()):
        sensor["seed"] = (int(sensor.get("seed", 0)) + noise_seed) % 2**64
    return scenario.copy(
        sensor=sensor,
        uncertainty=unc, record_every=record_every,
        V0=scenario.V0 + w["V0"] * z["V0"], h0=scenario.h0 + w["h0"] * z["h0"],
        mass_scale=scenario.mass_scale * (1 + w["mass"] * z["mass"]),
        inertia_scale=scenario.inertia_scale * (1 + w["inertia"] * z["inertia"]),
    )


def _traces(out: dict) -> dict:
    """The run's TRACE_SIGNALS, rows of the one array of the only signals it recorded."""
    rows = dict(zip(out["signal_names"], out["signals"]))
    return {k: rows[k] for k in TRACE_SIGNALS}


def _record(run: int, sc: Scenario, out: Any) -> dict:
    """The plain record of one run: its draws, outcome, traces and metrics, or its rejection."""
    rec = {"run": int(run), **sc.uncertainty, "V0": sc.V0, "h0": sc.h0, "mass_scale": sc.mass_scale,
           "inertia_scale": sc.inertia_scale}
    if isinstance(out, BaseException):
        rec.update(success=False, message=f"rejected: {out}", t_end=0.0, time=np.zeros(0),
                   traces={k: np.zeros(0) for k in TRACE_SIGNALS}, metrics={})
    else:
        rec.update(success=bool(out["success"]), message=str(out["message"]), t_end=float(out["t_end"]),
                   time=np.asarray(out["time"]), traces=_traces(out), metrics=dict(out["metrics"]))
    return rec


def run_chunk(scenario: Scenario, runs: Sequence[int], seed: int, bound: float, record_every: int,
              threads: int = 1, lanes: Optional[int] = None, cancel: Optional[threading.Event] = None) -> list[dict]:
    """Run some of a campaign's runs; returns one plain record per run (picklable). A run
    whose draws the model rejects (a value out of its domain) is a failed run with the reason.
    `lanes`: runs per batch of the core's batched loop (None: its default; the same bits).
    `cancel`: once set, the runs stop with KeyboardInterrupt (for a chunk on another thread)."""
    scs = [_run_scenario(scenario, seed, i, bound, record_every) for i in runs]
    _, truth, design = scenario.native_args()  # one vehicle load for the chunk
    outs: list = [None] * len(scs)
    batch = []
    for k, s in enumerate(scs):
        try:
            batch.append((k, (s.to_spec(), truth, design)))
        except FahvError as e:
            outs[k] = e
    triples = [b for _, b in batch]
    # The runs record only what a campaign keeps (TRACE_SIGNALS), not all 36 signals.
    results = _core.simulate_many(triples, max(1, int(threads)), lanes, cancel, signals=TRACE_SIGNALS) if batch else []
    for (k, _), out in zip(batch, results):
        outs[k] = out
    return [_record(i, sc, out) for i, sc, out in zip(runs, scs, outs)]


@owns_scenario
@dataclass
class Campaign:
    """Finished runs of a campaign, sorted by run index. `scenario` is a copy of the campaign's
    scenario (later edits of the caller's Scenario do not change it); `discarded` names the
    damaged run files `repair=True` discarded (and ran again)."""

    scenario: Scenario = field(repr=False)
    runs: int
    seed: int
    bound: float
    record_every: int
    records: list = field(repr=False, default_factory=list)
    wall_time: float = 0.0
    discarded: list = field(repr=False, default_factory=list)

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
        from ._tables import METRIC_INFO

        df = pd.DataFrame(self.summary).set_index("run")
        units = {**dict.fromkeys(UNCERTAINTY_KEYS, "-"), "V0": "ft/s", "h0": "ft", "mass_scale": "-",
                 "inertia_scale": "-", "success": "", "message": "", "t_end": "s"}
        df.attrs["units"] = {c: units.get(c, METRIC_INFO.get(c, ("",))[0]) for c in df.columns}
        return df

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: runs, successes, duration and the worst metrics."""
        from ._tables import metric_unit, metric_value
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
        from .plotting import _done, _fig, plot_trace, plot_traces

        tr, t, ax_in = self.traces, self.time, ax
        fig, axes = _fig(3, 2, size=(11, 9), ax=ax)
        panels = (("V", "V [ft/s]", 1.0), ("h", "h [ft]", 1.0), ("phi_c", r"$\phi_c$", 1.0),
                  ("delta_e", r"$\delta_e$ [deg]", 180 / np.pi), ("alpha", r"$\alpha$ [deg]", 180 / np.pi),
                  ("gamma", r"$\gamma$ [deg]", 180 / np.pi))
        for ax, (k, label, scale) in zip(axes.flat, panels):
            plot_traces(ax, t, tr[k] * scale, lw=0.5, alpha=0.35, color="tab:blue")
            if k in ("V", "h"):
                plot_trace(ax, t, tr[k + "_d"][0], "k--", lw=1, label="reference")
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




# ---- the campaign -----------------------------------------------------------------------

#: Bytes a finished run's record takes in memory beyond its arrays (dicts, metrics, headers).
RUN_OVERHEAD_BYTES = 8192
#: Threads beyond this only cost memory (the core clamps its pool the same way).
MAX_WORKERS = 512


@dataclass(frozen=True)
class _Plan:
    """A campaign's arguments, every one checked."""

    scenario: Scenario
    runs: int
    seed: int
    bound: float
    record_every: int
    workers: int
    chunk_size: int
    executor: Optional[Executor]
    out: Any
    repair: bool
    lanes: Optional[int] = None


def _check_arguments(scenario: Any, runs: Any, seed: Any, workers: Any, executor: Any, out: Any, progress: Any,
                     record_every: Any, bound: Any, chunk_size: Any, repair: Any, lanes: Any = None) -> _Plan:
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}", field="scenario")
    runs, seed = whole(runs, "runs", minimum=1), whole(seed, "seed", minimum=0)
    record_every = whole(record_every, "record_every", minimum=1)
    if isinstance(bound, (bool, np.bool_)) or not isinstance(bound, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(bound) and 0 <= bound < 1):
        raise InvalidInputError(f"bound: must be a number in [0, 1), got {bound!r}", field="bound")
    workers = (os.cpu_count() or 1) if workers is None else whole(workers, "workers", minimum=1)
    if chunk_size is not None:
        chunk_size = whole(chunk_size, "chunk_size", minimum=1)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise InvalidInputError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}",
                                field="executor")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise InvalidInputError(f"progress: expected None, True, False or a callable(done, total), got "
                                f"{type(progress).__name__}", field="progress")
    if not isinstance(repair, bool):
        raise InvalidInputError(f"repair: expected True or False, got {repair!r}", field="repair")
    workers = min(workers, MAX_WORKERS)
    lanes = check_lanes(lanes)
    # A chunk is one batch of the batched loop, narrower where a full batch would leave a
    # worker idle (eight runs on two workers: two batches of four, not one of eight).
    size = chunk_size or _core.batch_width(lanes, runs, workers)
    return _Plan(copy.deepcopy(scenario), runs, seed, float(bound), record_every, workers, size, executor,
                 None if out is None else as_path(out, "out"), repair, lanes)


def _check_memory(plan: _Plan, run_scenario: Scenario) -> None:
    """Refuse a campaign whose records would not fit the limit (`fahv.set_limits`)."""
    samples, run_bytes = _core.recorded_samples(*run_scenario.native_args(), signals=TRACE_SIGNALS)
    kept = plan.runs * ((1 + len(TRACE_SIGNALS)) * samples * 8 + RUN_OVERHEAD_BYTES)
    # Plus the chunks in flight: one per thread and as many queued, or one from the executor.
    in_flight = plan.chunk_size * (2 * plan.workers if plan.executor is None else 1)
    total = kept + min(in_flight, plan.runs) * run_bytes
    limit = _core.max_record_bytes()
    if total > limit:
        sc = run_scenario
        raise InvalidInputError(
            f"runs: {plan.runs} runs of {samples} recorded samples each (duration = {sc.duration:g} s, dt = {sc.dt:g} s, "
            f"record_every = {plan.record_every}) would hold {human_bytes(total)} in memory, more than the limit of "
            f"{human_bytes(limit)} ({limit} bytes; set it with fahv.set_limits or FAHV_MAX_RECORD_BYTES): "
            f"lower runs or raise record_every", field="runs")


def _execute(plan: _Plan, todo: list, finish: Callable[[list], None]) -> None:
    """Run the runs `todo` in chunks, in this process's threads or on the executor."""
    size = plan.chunk_size
    chunks = [todo[i: i + size] for i in range(0, len(todo), size)]
    work = functools.partial(_chunk_of, plan.scenario, plan.seed, plan.bound, plan.record_every, plan.lanes)
    run_chunks(work, chunks, plan.workers, plan.executor, lambda _, records: finish(records))


def _chunk_of(scenario: Scenario, seed: int, bound: float, record_every: int, lanes: Optional[int],
              runs: Sequence[int], threads: int = 1, cancel: Optional[threading.Event] = None) -> list[dict]:
    """`run_chunk` with the chunk's runs last, as `run_chunks` calls it (picklable as a partial)."""
    return run_chunk(scenario, runs, seed, bound, record_every, threads, lanes, cancel)


def monte_carlo(scenario: Scenario, runs: int = 200, seed: int = 0, workers: Optional[int] = None,
                executor: Optional[Executor] = None, out: Union[str, os.PathLike, None] = None,
                progress: ProgressArg = None, record_every: int = 100,
                bound: float = 0.1, chunk_size: Optional[int] = None, repair: bool = False,
                lanes: Optional[int] = None) -> Campaign:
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
        Folder where each finished run is stored at once; calling again with the same
        folder resumes, skipping finished runs. A folder of another campaign, or with
        damaged files, raises `CampaignStoreError`.
    progress : bool or callable, optional
        None: a tqdm bar with ETA when stderr is a terminal; True: always a bar; False:
        none; a callable ``progress(done, total)`` is called with done = 0 once every
        argument is checked, then after every chunk.
    record_every : int
        Keep every n-th sample of the traces.
    bound : float
        Half-width of the multipliers' box (< 1).
    chunk_size : int, optional
        Runs per unit of work (default: one batch of `lanes` runs). Each thread, or the
        executor's worker, takes the next chunk as soon as it is done with one.
    repair : bool
        Discard damaged or foreign run files in `out` and run them again.
    lanes : int, optional
        Runs the core advances together in one batch (SIMD lanes, 1 to 8; default:
        ``fahv._core.lane_width()``, eight with AVX-512, else four). 1 runs one at a
        time. Every run's result is bitwise the same whatever the value, the workers and
        the chunks.

    Returns
    -------
    Campaign
        The finished runs, sorted by run index.

    Raises
    ------
    CampaignInterrupted
        On Ctrl-C (a KeyboardInterrupt), carrying the runs finished before it.
    InvalidInputError
        On invalid arguments, or a campaign that would hold more memory than
        `fahv.set_limits` allows, before any run.
    """
    plan = _check_arguments(scenario, runs, seed, workers, executor, out, progress, record_every, bound,
                            chunk_size, repair, lanes)
    given = plan.scenario
    given.copy(record_every=plan.record_every).validate()  # dispersions included, before any work starts
    # The vehicle files are read once: every run, the fingerprint and remote workers use these texts.
    truth, design = given.vehicles()
    plan = dataclasses.replace(plan, scenario=given.copy(vehicle=truth, design_vehicle=design))
    _check_memory(plan, plan.scenario.copy(record_every=plan.record_every))
    t0 = time.perf_counter()
    store = None
    if plan.out is not None:
        store = CampaignStore(plan.out, fingerprint(plan.scenario, plan.seed, plan.bound, plan.record_every,
                                                    plan.runs), plan.repair)
    done: dict = store.open() if store is not None else {}
    camp = Campaign(given, plan.runs, plan.seed, plan.bound, plan.record_every,
                    discarded=list(store.discarded) if store is not None else [])
    todo = [i for i in range(plan.runs) if i not in done]
    bar = Progress(len(todo), progress, "Monte-Carlo")

    def finish(records: list) -> None:
        for rec in records:
            if store is not None:
                store.save(rec)
            done[rec["run"]] = rec
        bar.update(len(records))

    try:
        if bar.callback is not None:
            bar.callback(0, bar.total)
        _execute(plan, todo, finish)
    except KeyboardInterrupt:
        bar.close()
        camp.records = [done[k] for k in sorted(done)]
        camp.wall_time = time.perf_counter() - t0
        raise CampaignInterrupted(camp) from None
    finally:
        if store is not None:
            store.close()
    bar.close()
    camp.records = [done[k] for k in sorted(done)]
    camp.wall_time = time.perf_counter() - t0
    return camp

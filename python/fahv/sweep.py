"""Parameter sweeps: one closed-loop run per combination of the swept values.

Runs go through the same machinery as `monte_carlo` (`_chunks.run_chunks`): chunks of
`(spec, truth, design)` triples for the Rust core's `simulate_many` (GIL released), one chunk
per thread at a time, or picklable chunks of scenarios for any `concurrent.futures.Executor`
(Dask's `client.get_executor()` included).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import os
import threading
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from typing import Any, Optional

from . import _core
from ._chunks import run_chunks
from ._lanes import check_lanes
from ._progress import Progress, ProgressArg
from .errors import FahvError, InvalidInputError
from .plant import UNCERTAINTY_KEYS
from .scenario import _DEFAULTS, ControllerOptions, Scenario

#: Keys a dict field of the scenario accepts beyond those it already holds.
_DICT_KEYS = {
    "uncertainty": set(UNCERTAINTY_KEYS),
    "dispersions": {"V0", "h0", "mass", "inertia"},
    "prefilter": set(_DEFAULTS["prefilter"]),
}


def _check_path(scenario: Scenario, path: str) -> None:
    """Raise `InvalidInputError` (field = the path) unless `path` names a swept field."""
    if not isinstance(path, str) or not path:
        raise InvalidInputError(f"sweep: a field path must be a non-empty string, got {path!r}", field=str(path))
    parts = path.split(".")
    names = {f.name for f in dataclasses.fields(Scenario)}
    head = parts[0]
    if head not in names:
        raise InvalidInputError(f"{path}: Scenario has no field {head!r}", field=path)
    if len(parts) == 1:
        return
    if len(parts) > 2:
        raise InvalidInputError(f"{path}: at most one level below a Scenario field", field=path)
    sub, value = parts[1], getattr(scenario, head)
    if head == "controller_options":
        if sub not in {f.name for f in dataclasses.fields(ControllerOptions)}:
            raise InvalidInputError(f"{path}: ControllerOptions has no field {sub!r}", field=path)
    elif isinstance(value, dict):
        allowed = set(value) | _DICT_KEYS.get(head, set())
        if sub not in allowed:
            raise InvalidInputError(f"{path}: unknown key {sub!r}; expected one of {sorted(allowed)}", field=path)
    else:
        raise InvalidInputError(f"{path}: {head!r} has no sub-fields", field=path)


def set_path(scenario: Scenario, path: str, value: Any) -> Scenario:
    """A copy of `scenario` with the field at the dotted `path` set to `value`.

    Parameters
    ----------
    scenario : Scenario
        The scenario to copy (left unchanged).
    path : str
        ``"dt"``, ``"controller_options.lambda_h"``, ``"uncertainty.C_L"``, ...
    value : object
        The new value.

    Returns
    -------
    Scenario
        The changed copy.

    Raises
    ------
    InvalidInputError
        If `path` names no field; ``.field`` is the path.
    """
    _check_path(scenario, path)
    parts = path.split(".")
    if len(parts) == 1:
        return scenario.copy(**{path: value})
    new = scenario.copy()
    head, sub = parts
    if head == "controller_options":
        new.controller_options = dataclasses.replace(new.controller_options, **{sub: value})
    else:
        d = dict(getattr(new, head))
        d[sub] = value
        setattr(new, head, d)
    return new


def _grid(scenario: Scenario, fields: Mapping[str, Sequence]) -> tuple[list[str], list[tuple]]:
    if not isinstance(fields, Mapping) or not fields:
        raise InvalidInputError("fields: expected a non-empty mapping of field path -> values", field="fields")
    names, values = list(fields), []
    for name in names:
        _check_path(scenario, name)
        vals = fields[name]
        if isinstance(vals, (str, bytes)) or not hasattr(vals, "__iter__"):
            raise InvalidInputError(f"{name}: expected a sequence of values, got {vals!r}", field=name)
        values.append(list(vals))
        if not values[-1]:
            raise InvalidInputError(f"{name}: no values to sweep", field=name)
    return names, list(itertools.product(*values))


def run_scenarios(scenarios: Sequence[Scenario], threads: int = 1, lanes: Optional[int] = None,
                  cancel: Optional[threading.Event] = None) -> list[dict]:
    """Run scenarios in the core; one plain, picklable record per scenario (success,
    message, t_end and the metrics). A scenario the core rejects gives success=False.
    `lanes`: runs per batch of the core's batched loop (None: its default; the same bits).
    `cancel`: once set, the runs stop with KeyboardInterrupt (for a chunk on another thread)."""
    records: list[Optional[dict]] = [None] * len(scenarios)
    triples, where = [], []
    for i, sc in enumerate(scenarios):
        try:
            triples.append(sc.native_args())
            where.append(i)
        except FahvError as e:
            records[i] = {"success": False, "message": f"rejected: {e}", "t_end": 0.0, "metrics": {}}
    # A sweep keeps the metrics: its runs record time only (`signals=()`).
    outs = _core.simulate_many(triples, max(1, int(threads)), lanes, cancel, signals=()) if triples else []
    for i, out in zip(where, outs):
        if isinstance(out, BaseException):
            records[i] = {"success": False, "message": f"rejected: {out}", "t_end": 0.0, "metrics": {}}
        else:
            records[i] = {"success": bool(out["success"]), "message": str(out["message"]),
                          "t_end": float(out["t_end"]), "metrics": dict(out["metrics"])}
    return records  # type: ignore[return-value]


def _run_all(scs: list[Scenario], workers: int, executor: Optional[Executor], size: int,
             bar: Progress, lanes: Optional[int] = None) -> list[dict]:
    records: list[Optional[dict]] = [None] * len(scs)
    chunks = [(s, scs[s: s + size]) for s in range(0, len(scs), size)]

    def finish(chunk: tuple, got: list) -> None:
        records[chunk[0]: chunk[0] + len(got)] = got
        bar.update(len(got))

    run_chunks(functools.partial(_chunk_of, lanes), chunks, workers, executor, finish)
    return records  # type: ignore[return-value]


def _chunk_of(lanes: Optional[int], chunk: tuple, threads: int = 1,
              cancel: Optional[threading.Event] = None) -> list[dict]:
    """`run_scenarios` of a (start, scenarios) chunk, as `run_chunks` calls it."""
    return run_scenarios(chunk[1], threads, lanes, cancel)


def sweep(scenario: Scenario, fields: Mapping[str, Sequence], workers: Optional[int] = None,
          executor: Optional[Executor] = None, progress: ProgressArg = None,
          chunk_size: Optional[int] = None, lanes: Optional[int] = None):
    """Run `scenario` at every combination (cartesian product) of the swept values.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; each run is a copy with the swept fields set.
    fields : mapping of str to sequence
        Dotted field path -> values, e.g. ``{"controller_options.lambda_h": [0.5, 1.0],
        "dt": [1e-3, 5e-4], "uncertainty.C_L": [0.9, 1.1]}``.
    workers : int, optional
        Native threads (default: all cores).
    executor : concurrent.futures.Executor, optional
        Any executor (e.g. ``dask.distributed.Client(...).get_executor()``); it receives
        picklable chunks of scenarios.
    progress : bool or callable, optional
        As in `monte_carlo`: None (a tqdm bar when stderr is a terminal), True, False, or
        a callable ``progress(done, total)``.
    chunk_size : int, optional
        Runs per unit of work (default: up to 4 per worker, and at least one chunk per
        worker). Each thread, or the executor's worker, takes the next chunk as soon as it
        is done with one.
    lanes : int, optional
        As in `monte_carlo`: runs advanced together where they differ only in what a
        campaign draws (uncertainty, mass, inertia, trim point) or in their controller's
        law and gains; 1 runs one at a time.

    Returns
    -------
    pandas.DataFrame
        One row per combination, in the order of ``itertools.product``: a column per swept
        field (named by its path), then ``success``, ``message``, ``t_end`` and every
        metric (NaN for a run the core rejected). ``df.attrs["wall_time"]`` is the time taken.

    Raises
    ------
    InvalidInputError
        If a path names no field (``.field`` is the path) or an argument is malformed.
    ImportError
        Without pandas (``pip install 'fahv[pandas]'``).

    Examples
    --------
    >>> import fahv
    >>> sc = fahv.scenarios.case1().copy(duration=5.0)
    >>> df = fahv.sweep(sc, {"controller_options.lambda_h": [0.5, 1.0]}, progress=False)
    >>> len(df)
    2
    """
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("sweep() needs pandas: pip install 'fahv[pandas]'") from None
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario: expected a fahv Scenario, got {type(scenario).__name__}", field="scenario")
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise InvalidInputError(f"workers: must be >= 1, got {workers}", field="workers")
    lanes = check_lanes(lanes)
    names, combos = _grid(scenario, fields)
    scs = []
    for combo in combos:
        sc = scenario
        for name, value in zip(names, combo):
            sc = set_path(sc, name, value)
        scs.append(sc)
    t0 = time.perf_counter()
    # On threads, a chunk per thread at least: each chunk runs on one thread, its batches
    # drawn from its own runs.
    size = chunk_size or (min(4 * workers, -(-len(scs) // workers)) if executor is None else 1)
    bar = Progress(len(scs), progress, "sweep")
    try:
        records = _run_all(scs, workers, executor, int(size), bar, lanes)
    finally:
        bar.close()
    rows = []
    for combo, rec in zip(combos, records):
        rows.append({**dict(zip(names, combo)), "success": rec["success"], "message": rec["message"],
                     "t_end": rec["t_end"], **rec["metrics"]})
    df = pd.DataFrame(rows)
    df.attrs["wall_time"] = time.perf_counter() - t0
    return df

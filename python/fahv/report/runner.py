"""Runs the paper's three cases and keeps what they produced (`Reproduction`)."""

from __future__ import annotations

import datetime
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from .._json import jsonable
from .._tables import CASE2_METRICS
from ..compare import COMPARED, Comparison
from .claims import PAPER_TABLE1, claims
from .stages import StageClock

Progress = Optional[Callable[[str], None]]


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
    #: Case 1 on the design model as the truth (the rigid setup), when the two differ.
    case1_rigid: Any = None

    @property
    def success(self) -> bool:
        """Case 1 and every comparison run finished; every Monte-Carlo run finished."""
        return bool(self.case1.success and self.campaign.n_success == self.campaign.runs
                    and all(r.success for r in self.comparison.results.values()))

    def case2_stats(self) -> dict:
        """min, median and max of each Case 2 metric over the runs that finished."""
        ok = [row for row in self.campaign.summary if row.get("success")]
        stats = {}
        for k in CASE2_METRICS:
            vals = np.array([row[k] for row in ok if k in row], dtype=float)
            vals = vals[np.isfinite(vals)]
            if vals.size:
                stats[k] = {"min": float(vals.min()), "median": float(np.median(vals)), "max": float(vals.max())}
        return stats

    def metrics(self) -> dict:
        """Machine-readable summary (what `fahv reproduce --json` prints)."""
        from .. import __version__

        summary = [dict(row) for row in self.campaign.summary]
        failures = [{"run": r["run"], "message": r.get("message")} for r in summary if not r.get("success")]
        return jsonable({
            "fahv_version": __version__,
            "vehicle": self.vehicle,
            "success": self.success,
            "timings_s": self.timings,
            "trims": self.trims,
            "claims": claims(self),
            "case1": {"success": self.case1.success, "message": self.case1.message, "metrics": self.case1.metrics,
                      "design_vehicle": self.case1.scenario.design_vehicle,
                      "rigid_truth_metrics": self.case1_rigid.metrics if self.case1_rigid is not None else None},
            "case2": {"runs": self.campaign.runs, "n_success": self.campaign.n_success, "seed": self.seed,
                      "stats": self.case2_stats(), "worst": self.campaign.worst(), "summary": summary,
                      "failures": failures},
            "case3": {"dts": list(self.comparison.dts), "controllers": list(self.comparison.controllers),
                      "table": self.comparison.table},
        })


def _trims(vehicle: str) -> dict:
    """The vehicle's trims at the paper's Table 1 points."""
    import fahv

    trims = {}
    for label, point in PAPER_TABLE1.items():
        V, h = point["V"], point["h"]
        t = fahv.trim(vehicle, V=V, h=h)
        trims[label] = {"V": V, "h": h, "alpha_deg": float(np.degrees(t.alpha)), "phi": t.phi,
                        "delta_e_deg": float(np.degrees(t.delta_e))}
    return trims


def _throttled(say: Callable[[str], None], runs: int, t0: float) -> Callable[..., None]:
    """A Monte-Carlo progress callback that reports at most every 2 s (and at the end)."""
    last = [0.0]

    def progress(done, total=None, *rest):
        now = time.perf_counter()
        if now - last[0] >= 2.0 or (total is not None and done >= total):
            last[0] = now
            tot = total if total is not None else runs
            say(f"case 2: {done}/{tot} runs ({now - t0:.0f} s)")

    return progress


def run(vehicle: str = "parker2007-flex", runs: int = 200, seed: int = 0, duration: Optional[float] = None,
        workers: Optional[int] = None, progress: Progress = _stderr_progress,
        clock: Optional[StageClock] = None, on_case: Optional[Callable[[str, Any], None]] = None,
        controller: str = "hosm_smdo") -> Reproduction:
    """Run Case 1, the Case 3 comparison (5 controllers at dt and dt/2) and the Case 2
    Monte-Carlo (`runs` runs): Case 1, Case 3 at dt, Case 2, then Case 3 at dt/2. The long
    Monte-Carlo comes after the cases whose figures can be drawn meanwhile, and the runs at
    dt/2 after it, while Fig 5 is drawn (the figures of Case 3 show dt only). `duration`
    shortens every case (for tests); None keeps the paper's 300 s. `clock` times every
    stage; `on_case(name, result)` is called for "case1", then "case3" with the comparison at
    dt (all that its figures show), then "case2". `controller` flies Cases 1 and 2 (and
    Case 1's rigid-truth run): the paper's `hosm_smdo` by default."""
    import fahv

    say = progress or (lambda msg: None)
    clock = clock or StageClock()
    finished = on_case or (lambda name, result: None)
    started = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()

    def prepare(sc, fly: bool = True):
        if duration is not None:
            sc.duration = float(duration)
        if fly:
            sc.controller = controller
        return sc

    with clock.stage("trims (Table 1)"):
        trims = _trims(vehicle)

    sc1 = prepare(fahv.scenarios.case1(vehicle))
    say(f"case 1: {sc1.controller}, {sc1.duration:g} s at dt = {sc1.dt:g} s ...")
    with clock.stage("case 1: 1 run"):
        case1 = fahv.simulate(sc1)
    say(f"case 1: {'ok' if case1.success else 'FAILED: ' + case1.message} ({clock.wall('case 1: 1 run'):.1f} s)")
    finished("case1", case1)
    # Side by side: the same Case 1 with the design model as the truth (no elastic coupling).
    rigid = None
    if sc1.design_vehicle:
        with clock.stage("case 1: rigid-truth run"):
            rigid = fahv.simulate(prepare(fahv.scenarios.case1(sc1.design_vehicle)))

    sc3 = prepare(fahv.scenarios.case3(vehicle), fly=False)
    n3, dts3 = len(COMPARED), (sc3.dt, sc3.dt / 2)
    names3 = [f"case 3: {n3} runs at dt = {dt:g} s" for dt in dts3]
    say(f"case 3: {n3} controllers at dt = {dts3[0]:g} s ...")
    with clock.stage(names3[0]):
        at_dt = fahv.compare(sc3, COMPARED, dts=dts3[:1])
    finished("case3", at_dt)

    sc2 = prepare(fahv.scenarios.case2(vehicle))
    say(f"case 2: Monte-Carlo, {runs} runs of {sc2.duration:g} s (seed {seed}) ...")
    name2 = f"case 2: {runs} runs"
    with clock.stage(name2):
        t0 = time.perf_counter()
        campaign = fahv.monte_carlo(sc2, runs=runs, seed=seed, workers=workers, progress=_throttled(say, runs, t0))
    say(f"case 2: {campaign.n_success}/{campaign.runs} runs succeeded ({clock.wall(name2):.1f} s)")
    finished("case2", campaign)

    say(f"case 3: {n3} controllers at dt = {dts3[1]:g} s ...")
    with clock.stage(names3[1]):
        at_half = fahv.compare(sc3, COMPARED, dts=dts3[1:])
    comparison = Comparison(at_dt.scenario, at_dt.controllers, dts3, {**at_dt.results, **at_half.results})
    failed = [f"{c} at dt = {dt:g}" for (c, dt), r in comparison.results.items() if not r.success]
    wall3 = sum(clock.wall(n) for n in names3)
    say(f"case 3: {'all runs ok' if not failed else 'FAILED: ' + ', '.join(failed)} ({wall3:.1f} s)")
    timings = {"case1": clock.wall("case 1: 1 run"), "case2": clock.wall(name2), "case3": wall3}
    return Reproduction(vehicle, runs, seed, case1, campaign, comparison, timings, trims, duration, started, rigid)

"""Wall and CPU time of every stage of `fahv reproduce` (issue 22; docs/performance.md).

    python benches/reproduce_stages.py                      # as `fahv reproduce`: figures drawn during the runs
    python benches/reproduce_stages.py --serial             # every figure after the runs, in the main thread
    python benches/reproduce_stages.py --figure-repeats 5   # then each figure alone, 5 times (min CPU and wall)

The machine is shared: a stage's wall time includes whatever else ran, so the table has
the CPU time too (`fahv.report.stages` says which CPU clock each stage is charged). The
figures redrawn alone, with nothing running beside them, give their cost more steadily
(`--no-envelope` draws them with every sample, for comparison). Writes
benches/results/reproduce_stages.json (or --json PATH).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _machine() -> dict:
    import fahv
    import matplotlib
    import numpy

    return {"cpus": os.cpu_count(), "available_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
            else None, "platform": platform.platform(), "python": platform.python_version(),
            "numpy": numpy.__version__, "matplotlib": matplotlib.__version__, "fahv": fahv.__version__,
            "load_average_start": list(os.getloadavg())}


def figure_costs(rep, repeats: int, dpi: int = 110) -> dict:
    """Each figure of `rep` drawn to PNG bytes `repeats` times: min CPU and min wall, s."""
    from fahv.report.figures import figures
    from fahv.report.output import _png

    out = {}
    for key, make in figures(rep).items():
        cpu = wall = float("inf")
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            _png(make, dpi)
            wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
        out[key] = {"cpu": cpu, "wall": wall}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--duration", type=float, help="shorten every case (default: the paper's 300 s)")
    p.add_argument("--serial", action="store_true", help="draw every figure after the runs, in the main thread")
    p.add_argument("--figure-repeats", type=int, default=0, help="then draw each figure alone this many times")
    p.add_argument("--no-envelope", action="store_true", help="draw every sample (no min/max decimation)")
    p.add_argument("--json", type=Path, default=ROOT / "benches" / "results" / "reproduce_stages.json")
    args = p.parse_args(argv)

    from fahv import _envelope, report

    if args.no_envelope:
        _envelope.SAMPLES_PER_COLUMN = sys.maxsize
    machine = _machine()
    clock = report.StageClock()
    with tempfile.TemporaryDirectory() as out:
        rep, _ = report.reproduce(out, runs=args.runs, duration=args.duration, progress=None, clock=clock,
                                  background_figures=not args.serial)
    print(clock.table())
    result = {"machine": machine, "runs": args.runs, "duration": args.duration, "serial": args.serial,
              "envelope": not args.no_envelope, **clock.as_dict()}
    if args.figure_repeats:
        costs = figure_costs(rep, args.figure_repeats)
        print(f"\nEach figure alone (min of {args.figure_repeats}):\n\n| figure | CPU [s] | wall [s] |\n|---|---:|---:|")
        for key, c in costs.items():
            print(f"| {key} | {c['cpu']:.3f} | {c['wall']:.3f} |")
        print(f"| all | {sum(c['cpu'] for c in costs.values()):.3f} | {sum(c['wall'] for c in costs.values()):.3f} |")
        result["figures_alone"] = {"repeats": args.figure_repeats, "figures": costs}
    result["machine"]["load_average_end"] = list(os.getloadavg())
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

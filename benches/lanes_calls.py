"""The batched lanes in the calls that batch runs of different laws and gains: a comparison
of four laws (at dt and dt/2) and a sweep of one gain, lanes = 1 against the default width,
interleaved after a warm-up, process CPU time (min of 3), 300-s runs of the paper's Case 2 setup.

    python benches/lanes_calls.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import fahv

LAWS = ("hosm_smdo", "smc_sign", "hosm_red", "hosm")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="30-s runs, one repeat (smoke test)")
    args = ap.parse_args()
    sc = fahv.scenarios.case2("parker2007-flex").copy(duration=30.0 if args.quick else 300.0)
    fields = {"controller_options.lambda_h": [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}
    calls = {
        "compare (4 laws at dt and dt/2, workers=2)": lambda lanes: fahv.compare(sc, LAWS, workers=2, lanes=lanes),
        "sweep (8 values of lambda_h, workers=1)": lambda lanes: fahv.sweep(sc, fields, workers=1, progress=False,
                                                                            lanes=lanes),
    }
    for call in calls.values():  # warm-up: imports, vehicle files, first trims
        call(None)
    best: dict = {}
    for _ in range(1 if args.quick else 3):
        for name, call in calls.items():
            for lanes in (1, None):
                t0 = time.process_time()
                call(lanes)
                best[name, lanes] = min(best.get((name, lanes), float("inf")), time.process_time() - t0)
    for name in calls:
        one, many = best[name, 1], best[name, None]
        print(f"{name}: lanes=1 {one:.2f} s, lanes=4 {many:.2f} s CPU -> {one / many:.2f}x")


if __name__ == "__main__":
    main()

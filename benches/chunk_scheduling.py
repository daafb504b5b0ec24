"""A campaign's scheduling on two threads: `fahv.monte_carlo` (each thread takes the next
one-batch chunk when done) against the scheduling it replaced (chunks of 4 W runs, each one
native call on all W threads, which ends with its slowest batch), alternating rounds, wall and
process CPU time, Case 2 runs of 300 s.

    python benches/chunk_scheduling.py [--runs 80] [--rounds 4] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import time

import fahv
from fahv.montecarlo import run_chunk

WORKERS = 2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=80)
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--quick", action="store_true", help="8 runs of 10 s, two rounds (smoke test)")
    args = ap.parse_args()
    runs, rounds, duration = (8, 2, 10.0) if args.quick else (args.runs, args.rounds, 300.0)
    sc = fahv.scenarios.case2("parker2007-flex").copy(duration=duration)
    size = 4 * WORKERS

    def one_call_per_chunk():
        for i in range(0, runs, size):
            run_chunk(sc, list(range(i, min(runs, i + size))), 0, 0.1, 100, WORKERS, None)

    def each_thread_its_chunk():
        fahv.monte_carlo(sc, runs=runs, seed=0, workers=WORKERS, progress=False)

    ways = {"one native call per chunk": one_call_per_chunk, "each thread its chunk": each_thread_its_chunk}
    times: dict = {k: [] for k in ways}
    for r in range(rounds):
        for name in list(ways)[:: 1 if r % 2 == 0 else -1]:
            w0, c0 = time.perf_counter(), time.process_time()
            ways[name]()
            times[name].append((time.perf_counter() - w0, time.process_time() - c0))
    print(f"{runs} runs of {duration:g} s on {WORKERS} threads, {rounds} alternating rounds:")
    for name, t in times.items():
        walls = " ".join(f"{w:.2f}" for w, _ in t)
        use = " ".join(f"{c / (WORKERS * w):.2f}" for w, c in t)
        print(f"  {name}: wall {walls} s; cores' use (CPU / {WORKERS} wall) {use}")
    a, b = (statistics.median(w for w, _ in t) for t in times.values())
    print(f"  median wall, old / new: {a / b:.2f}")


if __name__ == "__main__":
    main()

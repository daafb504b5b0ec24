"""Instruction counts of fahv's hot path with `valgrind --tool=callgrind`: stable on a
noisy, shared machine where wall times are not.

    python benches/instructions.py          # builds the `ops` example (release) first

Each operation of `crates/fahv-core/examples/ops.rs` runs n times and 0 times; the
difference divided by n is its cost (the set-up, mostly the trim, cancels). Writes
benches/results/instructions.json and leaves the callgrind files in target/callgrind/ for
`callgrind_annotate`.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OPS = {
    # name: (ops argument, n, steps per repetition to report per step as well, extra arguments)
    "plant derivatives (13 states)": ("derivatives", 20000, None, ()),
    "io_linearization (single pass)": ("iolin", 20000, None, ()),
    "controller update (HOSM + SMDO)": ("update", 20000, None, ()),
    "closed-loop step (1-s run / 1000)": ("case1_short", 4, 1000, ()),
    "closed-loop step, explicit observer and law (1-s run / 1000)": ("case1_short", 4, 1000, ("explicit",)),
    "Case 1, 300 s at 1 ms (whole run)": ("case1", 1, None, ()),
}


def count(exe: Path, op: str, n: int, out: Path, cpu: str = "baseline", extra: tuple = ()) -> int:
    """Instructions of `ops op n [extra]`; `cpu` is FAHV_CPU for the step loop (the baseline
    loop by default, so that the counts do not depend on the host's instruction set)."""
    env = dict(os.environ, FAHV_CPU=cpu)
    p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), op, str(n), *extra],
                       capture_output=True, text=True, check=True, env=env)
    m = re.search(r"Collected\s*:\s*(\d+)", p.stderr)
    if not m:
        raise RuntimeError(p.stderr[-2000:])
    return int(m.group(1))


def lane_step(exe: Path, lanes: int, outdir: Path) -> float:
    """Instructions per run-step of the batched loop (`examples/lanes.rs`): 4 Case 2 runs at
    `lanes` runs per batch, 30 s less 2 s (the set-up and the first transient cancel), over
    the 4 x 28,000 run-steps between."""
    def run(secs: int) -> int:
        out = outdir / f"lanes.{lanes}.{secs}.out"
        p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), "4", str(secs),
                            "1", str(lanes)], capture_output=True, text=True, check=True, cwd=ROOT)
        return int(re.search(r"Collected\s*:\s*(\d+)", p.stderr).group(1))
    return (run(30) - run(2)) / (4 * 28_000)


def heap_calls(path: Path) -> int:
    """Calls to malloc, calloc and realloc recorded in a callgrind file."""
    names, total, cur = {}, 0, None
    for line in path.read_text().splitlines():
        if line.startswith(("fn=", "cfn=")):
            m = re.match(r"c?fn=\((\d+)\)(?: (.*))?", line)
            if m.group(2):
                names[m.group(1)] = m.group(2)
            if line.startswith("cfn="):
                cur = names.get(m.group(1), "")
        elif line.startswith("calls=") and cur is not None:
            if re.fullmatch(r"(.*:)?(malloc|calloc|realloc)", cur):
                total += int(line.split("=")[1].split()[0])
            cur = None
    return total


def main() -> None:
    if shutil.which("valgrind") is None:
        sys.exit("valgrind not found (apt-get install valgrind)")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "fahv-core", "--example", "ops"], cwd=ROOT, check=True)
    exe = ROOT / "target" / "release" / "examples" / "ops"
    outdir = ROOT / "target" / "callgrind"
    outdir.mkdir(parents=True, exist_ok=True)
    per_op = {}
    for name, (op, n, steps, extra) in OPS.items():
        tag = "".join(f".{e}" for e in extra)
        full = count(exe, op, n, outdir / f"{op}{tag}.{n}.out", extra=extra)
        base = count(exe, op, 0, outdir / f"{op}{tag}.0.out", extra=extra)
        per = (full - base) / n
        per_op[name] = per / steps if steps else per
        print(f"{name:62s} {per_op[name]:>14,.0f} instructions")
    # Heap allocations per run: a 1-s run (1000 steps) and the 300-s run (300 000 steps)
    # must allocate the same number of times if the step loop does not allocate.
    allocs = {
        "1-s run (1000 steps)": (heap_calls(outdir / "case1_short.4.out") - heap_calls(outdir / "case1_short.0.out")) / 4,
        "300-s run (300000 steps)": heap_calls(outdir / "case1.1.out") - heap_calls(outdir / "case1.0.out"),
    }
    print("heap allocations per run:", allocs)
    # The x86-64-v3 step loop, where valgrind's processor has its features ("auto" is not
    # "baseline", so fahv picks the loop itself). Some valgrind versions do not decode all of
    # its instructions (3.19 stops at a register-form VMOVQ); then it is not counted.
    counted = "Counted with FAHV_CPU=baseline (the loop every x86-64 processor runs) but for the last row. "
    try:
        v3 = (count(exe, "case1", 1, outdir / "case1.v3.out", cpu="auto")
              - count(exe, "case1", 0, outdir / "case1.v3.0.out", cpu="auto"))
        per_op["Case 1, 300 s at 1 ms (whole run), x86-64-v3 loop if available"] = v3
        print(f"Case 1 with the loop fahv picks under valgrind: {v3:,.0f} instructions")
    except (subprocess.CalledProcessError, RuntimeError):
        counted = ("Counted with FAHV_CPU=baseline (the loop every x86-64 processor runs): this valgrind does not decode "
                   "every instruction of the x86-64-v3 loop, which is therefore not counted. ")
        print("valgrind could not run the x86-64-v3 loop; only the baseline loop is counted")
    # The batched loop (issue 22) on the loop fahv picks here (x86-64-v3 where valgrind decodes
    # it, which the lanes need for AVX2; else the baseline loop, which says little of them).
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "fahv-core", "--example", "lanes"], cwd=ROOT,
                   check=True)
    lanes_exe = ROOT / "target" / "release" / "examples" / "lanes"
    try:
        per_lane = {w: lane_step(lanes_exe, w, outdir) for w in (1, 4)}
        for w, v in per_lane.items():
            per_op[f"Case 2 run-step, batched loop, lanes = {w} (4 runs, 30 s less 2 s)"] = v
        print(f"batched loop per run-step: lanes=1 {per_lane[1]:,.0f}, lanes=4 {per_lane[4]:,.0f} "
              f"({per_lane[1] / per_lane[4]:.2f}x)")
    except (subprocess.CalledProcessError, AttributeError):
        print("valgrind could not run the batched loop; not counted")
    counted += "The batched loop's rows are counted on the loop fahv picks under valgrind. "
    note = counted + "The closed-loop step includes the controller update, four plant evaluations and the metrics."
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    res = {"tool": "valgrind --tool=callgrind (Ir)", "binary": "crates/fahv-core/examples/ops.rs, release profile",
           "rustc": rustc, "note": note,
           "per_op": per_op, "heap_allocations_per_run": allocs}
    path = ROOT / "benches" / "results" / "instructions.json"
    path.write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

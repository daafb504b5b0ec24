"""Where the batched loop's instructions go, line by line, with inlining undone.

callgrind attributes an inlined instruction to the innermost source line, which for fahv's
step loop is mostly core's `array::from_fn`, `Option::take` or `mul_add`: the line that
caused it is hidden. This script runs one example under callgrind with per-instruction
counts, asks `addr2line -i` for each instruction's inline stack and charges it to the
innermost line of `crates/fahv-core/src` instead (docs/performance.md, "Copies").

    python benches/instruction_lines.py                  # lanes = 4, 4 Case 2 runs of 30 s
    python benches/instruction_lines.py --lanes 1
    python benches/instruction_lines.py --callers num/lanes.rs:194 --reuse

Counts are per run-step (instructions / (runs x steps)) of the example binary itself: libm's
exp and log are left out, the set-up is included. Needs valgrind and binutils (addr2line).
"""

from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "target" / "callgrind-lines"
OWN = "fahv-core/src/"


def build() -> Path:
    env = dict(os.environ, CARGO_PROFILE_RELEASE_DEBUG="line-tables-only")
    cmd = ["cargo", "build", "-q", "--release", "-p", "fahv-core", "--example", "lanes", "--target-dir", str(TARGET)]
    subprocess.run(cmd, cwd=ROOT, env=env, check=True)
    return TARGET / "release" / "examples" / "lanes"


def self_costs(out_file: Path, exe: Path) -> collections.Counter[int]:
    """Instructions executed at each address of `exe` (self cost: call lines skipped)."""
    costs: collections.Counter[int] = collections.Counter()
    obj, after_call = None, False
    for line in out_file.open():
        if line.startswith("ob="):
            obj = line[3:].strip()
        elif line.startswith("calls="):
            after_call = True
        elif line.startswith("0x"):
            if after_call:
                after_call = False  # the inclusive cost of a call, not this address's own
            elif obj is not None and obj.endswith(exe.name):
                fields = line.split()
                costs[int(fields[0], 16)] += int(fields[-1])
    return costs


def inline_stacks(exe: Path, addrs: list[int]) -> dict[int, list[str]]:
    """Each address's inline stack, innermost first, as `file:line` below a `src/`."""
    out = subprocess.run(
        ["addr2line", "-a", "-i", "-e", str(exe), *map(hex, addrs)], capture_output=True, text=True, check=True
    ).stdout
    stacks: dict[int, list[str]] = {}
    current: list[str] = []
    for line in out.splitlines():
        if line.startswith("0x"):
            current = stacks.setdefault(int(line, 16), [])
        else:
            current.append(line.split(" ")[0])
    return stacks


def own_frames(stack: list[str]) -> list[str]:
    return [f.split(OWN)[-1] for f in stack if OWN in f]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lanes", type=int, default=4)
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--secs", type=float, default=30.0)
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--callers", help="charge FILE:LINE's instructions to the line of another file that inlined it")
    ap.add_argument("--reuse", action="store_true", help="read the last profile of this width again")
    args = ap.parse_args()
    out_file = TARGET / f"callgrind.lines.{args.lanes}"
    exe = TARGET / "release" / "examples" / "lanes"
    if not (args.reuse and out_file.exists()):
        exe = build()
        cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--compress-pos=no", "--compress-strings=no"]
        cmd += [f"--callgrind-out-file={out_file}", str(exe), str(args.runs), str(args.secs), "1", str(args.lanes)]
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    costs = self_costs(out_file, exe)
    stacks = inline_stacks(exe, sorted(costs))
    run_steps = args.runs * args.secs * 1000.0
    by_file: collections.Counter[str] = collections.Counter()
    by_line: collections.Counter[str] = collections.Counter()
    for addr, n in costs.items():
        frames = own_frames(stacks.get(addr, []))
        if args.callers:
            if frames[:1] == [args.callers]:
                # The first frame in another file: the line whose code this is.
                own_file = args.callers.split(":")[0]
                by_line[next((f for f in frames if not f.startswith(own_file)), "(none)")] += n
            continue
        line = frames[0] if frames else "(outside fahv-core)"
        by_line[line] += n
        by_file[line.split(":")[0]] += n
    total = sum(costs.values()) / run_steps
    print(f"lanes = {args.lanes}: {total:.1f} instructions per run-step in examples/{exe.name}")
    for title, table in (("by file", by_file), ("by line" if not args.callers else f"callers of {args.callers}", by_line)):
        if table:
            print(f"\n{title}:")
            for key, n in table.most_common(args.top):
                print(f"{n / run_steps:8.1f}  {key}")


if __name__ == "__main__":
    sys.exit(main())

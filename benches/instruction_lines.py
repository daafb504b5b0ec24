"""Where the batched loop's instructions (or its time) go, line by line, with inlining undone.

callgrind attributes an inlined instruction to the innermost source line, which for fahv's
step loop is mostly core's `array::from_fn`, `Option::take` or `mul_add`: the line that
caused it is hidden. This script runs one example under callgrind with per-instruction
counts, asks `addr2line -i` for each instruction's inline stack and charges it to the
innermost line of `crates/fahv-core/src` instead (docs/performance.md, "Copies").

    python benches/instruction_lines.py                  # lanes = 4, 4 Case 2 runs of 30 s
    python benches/instruction_lines.py --lanes 1
    python benches/instruction_lines.py --callers num/lanes.rs:194 --reuse
    python benches/instruction_lines.py --phases 3         # by the outermost 3 inlined calls
    python benches/instruction_lines.py --time --secs 300  # time samples, not instructions

Counts are per run-step (instructions / (runs x steps)) of the example binary itself: libm's
exp and log are left out, the set-up is included. Needs valgrind and binutils (addr2line).
Instruction counts and time disagree on this loop (docs/performance.md, "Where the time
goes"): `--time` takes `perf record -e cpu-clock` samples instead, a software clock that
works in virtual machines without hardware counters, and reports shares of the samples.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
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


def time_costs(exe: Path, args: argparse.Namespace) -> collections.Counter[int]:
    """perf's clock samples of `exe` per address (the binary is position-independent: perf
    names each sample's symbol and offset, nm the symbol's address)."""
    data = TARGET / f"perf.lanes.{args.lanes}"
    run = [str(exe), str(args.runs), str(args.secs), "1", str(args.lanes)]
    if not (args.reuse and data.exists()):
        cmd = ["perf", "record", "-q", "-e", "cpu-clock", "-F", "10000", "-o", str(data), *run]
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cmd = ["perf", "script", "--no-demangle", "-i", str(data), "-F", "ip,sym,symoff,dso"]
    script = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    symbols = {}
    for line in subprocess.run(["nm", str(exe)], capture_output=True, text=True, check=True).stdout.splitlines():
        fields = line.split()
        if len(fields) == 3:
            symbols.setdefault(fields[2], int(fields[0], 16))
    costs: collections.Counter[int] = collections.Counter()
    for line in script.splitlines():
        m = re.match(r"\s*[0-9a-f]+ (\S+)\+0x([0-9a-f]+) \((.*)\)", line)
        if m and m.group(3).endswith(exe.name) and m.group(1) in symbols:
            costs[symbols[m.group(1)] + int(m.group(2), 16)] += 1
        else:
            costs[-1] += 1  # outside the binary (libm, the kernel)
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


def profile(args: argparse.Namespace) -> tuple[Path, collections.Counter[int]]:
    """The example binary and its cost per address: instructions (callgrind) or clock
    samples (`--time`), rerun unless `--reuse` finds the last profile of this width."""
    exe = TARGET / "release" / "examples" / "lanes"
    if not (args.reuse and exe.exists()):
        exe = build()
    if args.time:
        return exe, time_costs(exe, args)
    out_file = TARGET / f"callgrind.lines.{args.lanes}"
    if not (args.reuse and out_file.exists()):
        cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--compress-pos=no", "--compress-strings=no"]
        cmd += [f"--callgrind-out-file={out_file}", str(exe), str(args.runs), str(args.secs), "1", str(args.lanes)]
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return exe, self_costs(out_file, exe)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lanes", type=int, default=4)
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--secs", type=float, default=30.0)
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--callers", help="charge FILE:LINE's instructions to the line of another file that inlined it")
    ap.add_argument("--phases", type=int, help="group by the outermost N inlined calls instead of the innermost line")
    ap.add_argument("--time", action="store_true", help="perf clock samples instead of callgrind's instructions")
    ap.add_argument("--reuse", action="store_true", help="read the last profile of this width again")
    args = ap.parse_args()
    exe, costs = profile(args)
    stacks = inline_stacks(exe, sorted(a for a in costs if a >= 0))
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
        if args.phases:
            line = " > ".join(frames[::-1][: args.phases]) if frames else line
        by_line[line] += n
        by_file[line.split(":")[0]] += n
    if args.time:
        scale, unit = 100.0 / sum(costs.values()), "% of the clock samples"
        print(f"lanes = {args.lanes}: {sum(costs.values())} clock samples of examples/{exe.name}")
    else:
        run_steps = args.runs * args.secs * 1000.0
        scale, unit = 1.0 / run_steps, "instructions per run-step"
        print(f"lanes = {args.lanes}: {sum(costs.values()) * scale:.1f} {unit} in examples/{exe.name}")
    line_title = "by phase" if args.phases else f"callers of {args.callers}" if args.callers else "by line"
    tables = ([] if args.phases else [("by file", by_file)]) + [(line_title, by_line)]
    for title, table in tables:
        if table:
            print(f"\n{title} ({unit}):")
            for key, n in table.most_common(args.top):
                print(f"{n * scale:8.1f}  {key}")


if __name__ == "__main__":
    sys.exit(main())

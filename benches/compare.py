"""fahv against the peers a user would write, in one run, on this machine.

    python benches/compare.py [--quick]

Writes benches/results/compare.json and docs/performance.md. Needs `pip install
'fahv[bench]'` for the Numba peer (numba, sympy) and scipy for the SciPy peer; a missing
peer is reported as skipped.

Every peer is first checked to reproduce fahv's Case 1 trajectory at the same dt
(record_every = 1, 2 s) to relative 1e-6 (error over each signal's largest magnitude);
a peer that fails the check is not timed. Times are process CPU times (min over repeats),
less sensitive than wall time to other jobs on a shared machine; wall times are recorded
too. fahv and the Numba peer run the whole Case 1 (300 s at dt = 1 ms), interleaved; the
NumPy and SciPy peers run a shorter horizon, extrapolated linearly to 300 s (stated).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PEERS = ROOT / "benches" / "peers"
sys.path.insert(0, str(PEERS))

import fahv  # noqa: E402
import peer_common as common  # noqa: E402

CHECK_HORIZON = 2.0
CHECK_TOL = 1e-6


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def versions() -> dict:
    out = {"python": platform.python_version(), "numpy": np.__version__, "fahv": fahv.__version__}
    for mod in ("numba", "scipy", "sympy"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            out[mod] = None
    try:
        out["rustc"] = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        out["rustc"] = None
    return out


def machine() -> dict:
    return {
        "cpu": cpu_model(),
        "logical_cpus": os.cpu_count(),
        "affinity_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "platform": platform.platform(),
        "load_average_at_start": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "fahv_cpu_path": fahv._core.CPU_PATH,
    }


def timed(fn, repeats: int):
    """(min CPU s, min wall s, all CPU s) of `fn()` over `repeats` calls."""
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return min(cpu), min(wall), cpu


def check(name: str, sim) -> dict:
    s, _ = common.case1_setup(duration=CHECK_HORIZON)
    ref = common.fahv_reference(CHECK_HORIZON)
    _, X, U = sim(s)
    err = common.compare_trajectories(X, U, ref.states, ref.inputs)
    ok = bool(err <= CHECK_TOL)
    print(f"  check {name}: max relative error {err:.2e} over {CHECK_HORIZON} s -> {'ok' if ok else 'FAILED'}")
    return {"horizon_s": CHECK_HORIZON, "max_rel_error": float(err), "tolerance": CHECK_TOL, "passed": ok}


def monte_carlo_scaling(n_runs: int, repeats: int) -> dict:
    rng = np.random.default_rng(1)
    base = fahv.scenarios.case1()
    base.record_every = 100
    dicts = []
    for _ in range(n_runs):
        sc = base.copy(uncertainty={k: float(rng.uniform(0.9, 1.1)) for k in base.uncertainty})
        dicts.append(sc.to_native())
    out = {"runs": n_runs, "record_every": 100}
    for w in (1, 2):
        walls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = fahv._core.simulate_many(dicts, w)
            walls.append(time.perf_counter() - t0)
            assert all(isinstance(r, dict) and r["success"] for r in res)
        out[f"wall_s_{w}_workers"] = min(walls)
        out[f"wall_s_{w}_workers_all"] = walls
    out["speedup_2_vs_1"] = out["wall_s_1_workers"] / out["wall_s_2_workers"]
    return out


MEMORY_CHILD = r"""
import json, resource, sys
import numpy as np
import fahv
def status(key):
    try:
        for line in open("/proc/self/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1])
    except OSError:
        return None
base_rss = status("VmRSS") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
rng = np.random.default_rng(2)
base = fahv.scenarios.case1()
base.record_every = 100
n = int(sys.argv[1])
dicts = [base.copy(uncertainty={k: float(rng.uniform(0.9, 1.1)) for k in base.uncertainty}).to_native() for _ in range(n)]
res = fahv._core.simulate_many(dicts, 2)
ok = sum(1 for r in res if isinstance(r, dict) and r["success"])
samples = sum(r["time"].size for r in res if isinstance(r, dict))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
hwm = status("VmHWM")
print(json.dumps({"runs": n, "succeeded": ok, "samples_kept": samples, "rss_after_import_kib": base_rss,
                  "peak_rss_kib": peak, "vm_hwm_kib": hwm}))
"""


def campaign_memory(n_runs: int) -> dict:
    """Peak memory of a campaign in a fresh interpreter. On Linux, ru_maxrss survives
    fork + exec (the child starts with the parent's high-water mark, and this parent holds
    Numba and LLVM), so the child is launched through a small shell and the kernel's
    per-address-space high-water mark VmHWM is recorded next to ru_maxrss."""
    t0 = time.perf_counter()
    p = subprocess.run(["/bin/sh", "-c", 'exec "$0" -c "$1" "$2"', sys.executable, MEMORY_CHILD, str(n_runs)],
                       capture_output=True, text=True, check=True)
    d = json.loads(p.stdout.strip().splitlines()[-1])
    d["peak_rss_mib"] = (d["vm_hwm_kib"] if d.get("vm_hwm_kib") else d["peak_rss_kib"]) / 1024
    d["ru_maxrss_mib"] = d["peak_rss_kib"] / 1024
    d["rss_after_import_mib"] = d["rss_after_import_kib"] / 1024
    d["wall_s"] = time.perf_counter() - t0
    return d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and shorter horizons (smoke test)")
    ap.add_argument("--out", default=str(ROOT / "benches" / "results" / "compare.json"))
    ap.add_argument("--doc", default=str(ROOT / "docs" / "performance.md"))
    ap.add_argument("--render-only", action="store_true", help="rewrite the document from the existing JSON")
    args = ap.parse_args()
    if args.render_only:
        r = json.loads(Path(args.out).read_text())
        instr = ROOT / "benches" / "results" / "instructions.json"
        if instr.exists():
            r["instructions"] = json.loads(instr.read_text())
        Path(args.doc).write_text(render(r))
        return
    quick = args.quick
    reps = 2 if quick else 7
    T = 300.0
    result = {"machine": machine(), "versions": versions(), "case": "Case 1 (fahv.scenarios.case1()), parker2007, 300 s at dt = 1 ms",
              "timing": "process CPU time, min over repeats", "quick": quick, "peers": {}}
    print("machine:", result["machine"]["cpu"], "| load", result["machine"]["load_average_at_start"])

    # --- correctness checks -------------------------------------------------------------
    import numpy_rk4

    peers = result["peers"]
    peers["numpy_rk4"] = {"what": "pure Python/NumPy loop, fixed-step RK4, SymPy-generated Lie derivatives",
                          "check": check("numpy_rk4", lambda s: numpy_rk4.simulate(s))}
    try:
        import scipy_ivp

        peers["scipy_solve_ivp"] = {"what": "solve_ivp (DOP853, rtol 1e-11) between samples, control held",
                                    "check": check("scipy_solve_ivp", lambda s: scipy_ivp.simulate(s))}
    except ImportError as e:
        peers["scipy_solve_ivp"] = {"skipped": str(e)}
    numba_run = None
    try:
        import numba_rk4

        s_full, _ = common.case1_setup()
        t0 = time.perf_counter()
        numba_run = numba_rk4.build(s_full)
        numba_run(10, 10)
        compile_s = time.perf_counter() - t0
        peers["numba_rk4"] = {"what": "@njit fixed-step RK4 loop, preallocated buffers, vehicle constants folded, SymPy-generated CSE'd Lie derivatives",
                              "compile_s": compile_s,
                              "check": check("numba_rk4", lambda s: numba_rk4.simulate(s, 1, run=numba_run))}
    except ImportError as e:
        peers["numba_rk4"] = {"skipped": str(e)}

    # --- timing: fahv and Numba, whole Case 1, interleaved ------------------------------
    native = fahv.scenarios.case1().to_native()
    fahv_cpu, fahv_wall, numba_cpu, numba_wall = [], [], [], []
    use_numba = numba_run is not None and peers["numba_rk4"]["check"]["passed"]
    steps = int(round(T / 1e-3))
    for _ in range(reps):
        c, w, _ = timed(lambda: fahv._core.simulate(native), 1)
        fahv_cpu.append(c)
        fahv_wall.append(w)
        if use_numba:
            c, w, _ = timed(lambda: numba_run(steps, 10), 1)
            numba_cpu.append(c)
            numba_wall.append(w)
    # The full Python API (scenario validation, trim, conversion of the result).
    api_cpu, api_wall, _ = timed(lambda: fahv.simulate(fahv.scenarios.case1()), max(2, reps // 2))
    f = {"cpu_s": min(fahv_cpu), "wall_s": min(fahv_wall), "cpu_s_all": fahv_cpu, "horizon_s": T,
         "real_time_factor": T / min(fahv_cpu), "python_api_cpu_s": api_cpu, "python_api_wall_s": api_wall}
    result["fahv"] = f
    print(f"  fahv: {f['cpu_s']:.3f} s CPU ({f['real_time_factor']:.0f}x real time); fahv.simulate incl. trim {api_cpu:.3f} s")
    if use_numba:
        peers["numba_rk4"].update({"cpu_s": min(numba_cpu), "wall_s": min(numba_wall), "cpu_s_all": numba_cpu,
                                   "horizon_s": T, "extrapolated": False})

    # --- slow peers: shorter horizons, extrapolated linearly ----------------------------
    for name, horizon, mod in (("numpy_rk4", 6.0 if quick else 30.0, "numpy_rk4"),
                               ("scipy_solve_ivp", 1.0 if quick else 5.0, "scipy_ivp")):
        if "check" not in peers[name] or not peers[name]["check"]["passed"]:
            continue
        m = __import__(mod)
        s, _ = common.case1_setup(duration=horizon)
        c, w, _ = timed(lambda: m.simulate(s, record=False), 1)
        peers[name].update({"horizon_s": horizon, "extrapolated": True, "measured_cpu_s": c, "measured_wall_s": w,
                            "cpu_s": c * T / horizon, "wall_s": w * T / horizon})
    for name, p in peers.items():
        if "cpu_s" in p:
            p["real_time_factor"] = T / p["cpu_s"]
            p["ratio_peer_over_fahv"] = p["cpu_s"] / f["cpu_s"]
            how = f"extrapolated from {p['horizon_s']:g} s" if p.get("extrapolated") else "measured"
            print(f"  {name}: {p['cpu_s']:.3f} s CPU for 300 s ({how}); fahv is {p['ratio_peer_over_fahv']:.1f}x faster")

    # --- Monte Carlo ---------------------------------------------------------------------
    result["monte_carlo_scaling"] = mc = monte_carlo_scaling(4 if quick else 8, 1 if quick else 3)
    print(f"  Monte Carlo {mc['runs']} runs: 1 worker {mc['wall_s_1_workers']:.2f} s, 2 workers {mc['wall_s_2_workers']:.2f} s -> {mc['speedup_2_vs_1']:.2f}x")
    result["campaign_memory"] = mem = campaign_memory(20 if quick else 200)
    print(f"  campaign of {mem['runs']} runs (record_every=100): peak RSS {mem['peak_rss_mib']:.0f} MiB")
    result["machine"]["load_average_at_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None

    instr = ROOT / "benches" / "results" / "instructions.json"
    if instr.exists():
        result["instructions"] = json.loads(instr.read_text())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    Path(args.doc).write_text(render(result))
    print(f"wrote {args.out} and {args.doc}")


def render(r: dict) -> str:
    m, v, f = r["machine"], r["versions"], r["fahv"]
    peers = r["peers"]
    la0 = m.get("load_average_at_start")
    la1 = m.get("load_average_at_end")
    fmt_la = lambda la: "n/a" if la is None else ", ".join(f"{x:.1f}" for x in la)  # noqa: E731
    L = []
    L.append("# Performance\n")
    L.append("Generated by `python benches/compare.py`" + (" --quick (smoke run: fewer repeats, shorter horizons)" if r["quick"] else "")
             + " from `benches/results/compare.json`; do not edit by hand. Instruction counts come from "
               "`python benches/instructions.py` (`benches/results/instructions.json`); timing distributions from "
               "`cargo bench -p fahv-core`.\n")
    L.append("## Machine\n")
    L.append(f"- CPU: {m['cpu']}, {m['logical_cpus']} logical CPUs ({m.get('affinity_cpus')} available to this process)")
    L.append(f"- {m['platform']}")
    if m.get("fahv_cpu_path"):
        L.append(f"- fahv's step loop: {m['fahv_cpu_path']} (chosen at run time; `FAHV_CPU=baseline` forces the baseline loop, "
                 "which reproduces it to 4e-10 without fused multiply-adds: docs/reliability.md)")
    L.append(f"- Python {v['python']}, NumPy {v['numpy']}, Numba {v['numba']}, SciPy {v['scipy']}, SymPy {v['sympy']}, fahv {v['fahv']}, {v['rustc']}")
    L.append(f"- Load average (1, 5, 15 min) at start: {fmt_la(la0)}; at end: {fmt_la(la1)}. The machine is shared: "
             "times are process CPU times (min over repeats), which other jobs inflate less than wall times.\n")
    L.append("## Case 1, 300 s at dt = 1 ms\n")
    L.append("Each peer reproduces fahv's closed loop (truth plant, prefilter, integral sliding variables, Hong's law, "
             "SMDO with A in its input, elevator lift frozen at a 1-s low-pass of the command, RK4 with zero-order-hold "
             "control, observer by implicit Euler, top level of Hong's law implicit). Before it is timed, each peer is checked against fahv's trajectory "
             f"(record_every = 1, {CHECK_HORIZON:g} s, same dt): largest error over each state's and input's largest magnitude.\n")
    L.append("| implementation | CPU time for 300 s | real-time factor | fahv faster by | trajectory check | how timed |")
    L.append("|---|---:|---:|---:|---|---|")
    L.append(f"| **fahv** (Rust core, `fahv._core.simulate`) | {f['cpu_s']:.3f} s | {f['real_time_factor']:.0f}x | 1 | reference | measured, min of {len(f['cpu_s_all'])} |")
    names = {"numba_rk4": "Numba `@njit` RK4 loop", "numpy_rk4": "NumPy/pure-Python RK4 loop", "scipy_solve_ivp": "SciPy `solve_ivp` per sample"}
    for key in ("numba_rk4", "numpy_rk4", "scipy_solve_ivp"):
        p = peers.get(key, {})
        if "skipped" in p:
            L.append(f"| {names[key]} | skipped | | | | {p['skipped']} |")
            continue
        ck = p.get("check", {})
        cks = f"{ck.get('max_rel_error', float('nan')):.1e} ({'ok' if ck.get('passed') else 'FAILED'})"
        if "cpu_s" not in p:
            L.append(f"| {names[key]} | not timed | | | {cks} | |")
            continue
        how = (f"{p['horizon_s']:g} s measured ({p['measured_cpu_s']:.2f} s), extrapolated linearly" if p.get("extrapolated")
               else f"measured, min of {len(p['cpu_s_all'])}")
        L.append(f"| {names[key]} | {p['cpu_s']:.3f} s | {p['real_time_factor']:.0f}x | {p['ratio_peer_over_fahv']:.2f}x | {cks} | {how} |")
    L.append("")
    L.append(f"`fahv.simulate(fahv.scenarios.case1())` through the Python API, including the trim, scenario validation and "
             f"result conversion: {f['python_api_cpu_s']:.3f} s CPU ({f['python_api_wall_s']:.3f} s wall). "
             f"fahv's wall time for the core run: {f['wall_s']:.3f} s.")
    if "numba_rk4" in peers and "compile_s" in peers["numba_rk4"]:
        L.append(f"The Numba peer's JIT compilation ({peers['numba_rk4']['compile_s']:.1f} s) is excluded from its time.")
    L.append("")
    L.append("### Targets (issue 9)\n")
    nb = peers.get("numba_rk4", {}).get("ratio_peer_over_fahv")
    slow = [peers[k]["ratio_peer_over_fahv"] for k in ("numpy_rk4", "scipy_solve_ivp") if "ratio_peer_over_fahv" in peers.get(k, {})]
    mc, mem = r["monte_carlo_scaling"], r["campaign_memory"]
    yes = lambda b: "met" if b else "**not met**"  # noqa: E731
    L.append("| target | measured | |")
    L.append("|---|---|---|")
    L.append(f"| fahv >= 2x faster than the Numba peer | {'n/a' if nb is None else f'{nb:.2f}x'} | {'n/a' if nb is None else yes(nb >= 2)} |")
    L.append(f"| fahv >= ~2300x real time on one core | {f['real_time_factor']:.0f}x | {yes(f['real_time_factor'] >= 2300)} |")
    L.append(f"| fahv >= 200x faster than the pure-Python/SciPy peers | {', '.join(f'{x:.0f}x' for x in slow) or 'n/a'} | {yes(bool(slow) and min(slow) >= 200)} |")
    L.append(f"| Monte-Carlo scaling >= 1.8x on 2 cores | {mc['speedup_2_vs_1']:.2f}x | {yes(mc['speedup_2_vs_1'] >= 1.8)} |")
    L.append(f"| 200-run campaign (record_every = 100) < 500 MB | {mem['peak_rss_mib']:.0f} MiB peak RSS ({mem['runs']} runs) | {yes(mem['peak_rss_mib'] < 500 and mem['runs'] >= 200)} |")
    L.append("")
    L.append("## Monte Carlo\n")
    L.append(f"{mc['runs']} Case 1 runs with multipliers drawn uniformly in [0.9, 1.1], record_every = 100, through "
             f"`fahv._core.simulate_many(dicts, workers)` (wall time, min of {len(mc['wall_s_1_workers_all'])}): "
             f"1 worker {mc['wall_s_1_workers']:.2f} s, 2 workers {mc['wall_s_2_workers']:.2f} s, speed-up "
             f"{mc['speedup_2_vs_1']:.2f}x. Scaling is limited by whatever else runs on the two cores (load average above).\n")
    L.append(f"Campaign memory: {mem['runs']} runs in one `simulate_many` call (2 workers, all results kept), measured with "
             f"a fresh subprocess: peak RSS {mem['peak_rss_mib']:.0f} MiB (kernel VmHWM; `resource.getrusage` "
             f"ru_maxrss {mem['ru_maxrss_mib']:.0f} MiB, which on Linux also carries the launching process's "
             f"high-water mark), against {mem['rss_after_import_mib']:.0f} MiB resident for the interpreter with fahv and NumPy "
             f"imported; "
             f"{mem['samples_kept']} samples kept, {mem['succeeded']} runs succeeded.\n")
    ins = r.get("instructions")
    if ins:
        L.append("## Instruction counts (callgrind)\n")
        L.append(f"`valgrind --tool=callgrind` on `crates/fahv-core/examples/ops.rs` (release profile), setup subtracted; "
                 f"independent of machine load. {ins.get('note', '')}\n")
        L.append("| operation | instructions |")
        L.append("|---|---:|")
        for k, val in ins["per_op"].items():
            L.append(f"| {k} | {val:,.0f} |")
        L.append("")
        al = ins.get("heap_allocations_per_run")
        if al:
            L.append("Heap allocations (calls to malloc/calloc/realloc counted by callgrind) per simulate call: "
                     + ", ".join(f"{k}: {v:g}" for k, v in al.items())
                     + ". The count does not grow with the number of steps: the step loop does not allocate.\n")
    L.append("## Where the time goes, and what limits fahv\n")
    L.append(NOTES)
    return "\n".join(L) + "\n"


NOTES = """See the instruction counts above (and `callgrind_annotate` on the files `benches/instructions.py`
leaves in `target/callgrind/`; `perf record -e cpu-clock` works on this VM for time profiles).
What was optimised, in the order it paid:

- The step loop is compiled twice, for the x86-64 baseline and for x86-64-v3 (AVX2, BMI2,
  FMA), and picked at run time as NumPy and polars do; Case 1 takes 15 % less time in the v3
  loop from the instruction set alone. For this the laws are dispatched by a `match` instead
  of a virtual call, and the hot functions are inlined into the loop: an out-of-line
  `array::from_fn` in the implicit law had stayed baseline code and cost 6 %.
- Fused multiply-adds in the v3 loop (a further 10 %): the polynomial and dot-product kernels
  (the density exp, the small-angle sin/cos, the binomial series, the Taylor products, the
  RK4 combinations, the top level's residual) take `a * b + c` through a `MulAdd` type
  parameter, `Fused` in the v3 loop and `Unfused` in the baseline one, where `mul_add` would
  be a slow library call. The loop is bound by instruction throughput (about 4 per cycle),
  so one instruction instead of two pays directly. The baseline loop keeps its bits; the
  two loops now agree to 3e-12 on the states, 1.2e-11 on the inputs and 4e-10 on the
  observer's estimate over a 60-s Case 1 instead of bit for bit (docs/reliability.md). The peers do not fuse
  (Numba compiles without fastmath by default).
- `hosm.rs`: Hong's law is a chain of powers, each waiting for the one before (about 30
  exp and ln calls per sample for the two laws, 40 % of the time). Three changes:
  (1) the two laws are evaluated together, level by level and Halley step by Halley step,
  so that their independent chains overlap; (2) every power follows from the last point
  where it was taken exactly, by a 12-term binomial series, while its argument stays
  within 5 % of that point (`HongState`; the chain states move by about 1e-4 per sample);
  about 1.8 exp-ln pairs per sample remain, taken where an argument jumps; the series
  always starts from an exact power, so its error (a few ulps) does not accumulate;
  (3) the top level's Halley iteration starts from the linear extrapolation of the last
  two roots when that lies in the bracket (1.9 evaluations per law and sample instead
  of 2.1 and 2.7). The peers run the same start (same iteration); their powers are plain
  `**`.
- The recorded traces reach NumPy without a copy: each group of signals is recorded
  channel-major in one buffer (`sim::Trace`), which the NumPy array takes over. Before,
  every signal was its own vector and `from_vec2` copied them into a new array: 8.6 MB and
  2,100 page faults more per Case 1 at record_every = 10, 8 ms of its 0.13 s (6 %); the
  recording now costs 2.4 ms, mostly the first touch of its fresh pages.
- `plant.rs`: the groups of terms a vehicle does not have are skipped (parker2007 has no
  elastic coupling, modal forcing or canard: its N, eta and canard coefficients are 0),
  found once per run; skipping a zero term gives the same bits (tested). 8 % of Case 1.
- `iolin.rs`: one incremental Taylor pass instead of four generic `Jet<4>` passes plus a
  dual-number force evaluation (5,560 -> about 900 instructions per call).
- The density exp and the sin/cos of alpha and gamma come from short series on their
  envelope ranges (within an ulp of libm, tested), evaluated by Estrin's scheme.
- Tried and dropped (measured slower or no faster): inline exp/ln without tables (twice
  libm's latency), batched two-lane exp/ln (10 % faster than libm, too little),
  reusing the first RK4 stage's exp and sin_cos in the later stages, six-term series for
  small arguments (the branch costs more), a 0.02 or 0.1 series radius, quadratic
  extrapolation of the roots, AVX-512 for the loop, reciprocals of the constants, and a
  new base set ahead of an argument that leaves its series range, in the
  direction it moved: 40 % fewer exact powers, no measurable gain.
- Where Case 1 spends its exact powers: after about 170 s the chain states are near 1e-7
  and move by 1-2 % per sample, so a power leaves its 5 % range every few samples (about
  3 exp-ln pairs per sample against 0.3 before); those last 100 s take 30 % more time per
  sample than the first 200 s.
- What is left (perf, Case 1, v3 loop, before the fused multiply-adds): the two laws about
  30 %, the plant's four evaluations about 25 %, the series exp/sin_cos and Taylor products
  18 %, libm 8 % (the exact powers), `io_linearization` 5 %, the step loop and metrics 9 %;
  no single line above 5 %. With them, the fused kernels (which perf attributes to
  `f64::mul_add`) take 22 % and the rest keeps its proportions.
- The Numba peer is compiled with Numba's default `fastmath=False`, which is also why it
  reproduces fahv's unfused loop to 1e-13. Compiled with `fastmath=True` (contraction, but
  also reassociation and no NaN or infinity) it took 0.253 s against its 0.270 s in one
  interleaved run (min of 9), where fahv took 0.122 s: fahv is then 2.07x faster, not 2.21x.
- Monte-Carlo scaling on this 2-core machine depends on what the other users run at the same
  time: the same measurement gave 1.96x and 1.03x in two runs an hour apart.
"""


if __name__ == "__main__":
    main()

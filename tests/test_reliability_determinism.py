"""Determinism: the same inputs give bitwise identical outputs across repeated runs, thread
counts and the order of a batch."""

from __future__ import annotations

import fahv
import numpy as np
import pytest
from fahv import _core

ARRAYS = ("time", "states", "inputs", "ref_V", "ref_h", "chain_V", "chain_h", "d_hat", "surface")


def natives():
    """Four different short runs: Case 1, uncertainty corners and another controller."""
    base = fahv.scenarios.case1().copy(duration=3.0, record_every=7)
    scs = [
        base,
        base.copy(uncertainty={"C_L": 0.9, "C_D": 1.1, "C_M": 0.9, "C_T": 1.1}),
        base.copy(uncertainty={"C_L": 1.1, "C_D": 0.9, "C_M": 1.1, "C_T": 0.9}, dV=-50.0),
        base.copy(controller="smc_sat", dh=-1000.0),
    ]
    return [s.native_args() for s in scs]


def assert_bitwise_equal(a: dict, b: dict):
    for k in ARRAYS:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.shape == y.shape, k
        assert x.dtype == y.dtype == np.float64, k
        assert x.tobytes() == y.tobytes(), f"{k} differs"
    for k in a["metrics"]:
        assert np.float64(a["metrics"][k]).tobytes() == np.float64(b["metrics"][k]).tobytes(), k
    for k in ("success", "message", "t_end", "steps", "interrupted"):
        assert a[k] == b[k], k


def test_the_four_runs_differ():
    """Otherwise the order test below could not catch a mix-up."""
    outs = _core.simulate_many(natives(), 1)
    for i in range(len(outs)):
        for j in range(i):
            assert outs[i]["states"].tobytes() != outs[j]["states"].tobytes()


def test_repeated_runs_are_bitwise_identical():
    n = natives()[1]
    first = _core.simulate(*n)
    for _ in range(2):
        assert_bitwise_equal(first, _core.simulate(*n))
    r1, r2 = fahv.simulate(fahv.scenarios.case1().copy(duration=1.0)), fahv.simulate(fahv.scenarios.case1().copy(duration=1.0))
    assert r1.states.tobytes() == r2.states.tobytes()
    assert r1.metrics.keys() == r2.metrics.keys()
    for k in r1.metrics:  # NaN (windows not reached) compares by its bits
        assert np.float64(r1.metrics[k]).tobytes() == np.float64(r2.metrics[k]).tobytes(), k


@pytest.mark.parametrize("workers", [1, 2, 4])
def test_thread_count_and_order_do_not_change_results(workers):
    ns = natives()
    serial = [_core.simulate(*n) for n in ns]
    batch = _core.simulate_many(ns, workers)
    for a, b in zip(serial, batch):
        assert_bitwise_equal(a, b)
    order = [2, 0, 3, 1]
    shuffled = _core.simulate_many([ns[i] for i in order], workers)
    for k, i in enumerate(order):
        assert_bitwise_equal(serial[i], shuffled[k])
    # The same scenario several times in one batch, run concurrently.
    dup = _core.simulate_many([ns[0]] * 3, workers)
    for d in dup:
        assert_bitwise_equal(serial[0], d)


def test_plant_and_trim_are_deterministic():
    t1, t2 = fahv.trim("parker2007", 7800.0, 86000.0), fahv.trim("parker2007", 7800.0, 86000.0)
    assert t1.state.tobytes() == t2.state.tobytes() and t1.inputs.tobytes() == t2.inputs.tobytes()
    p = fahv.Plant("parker2007")
    assert p.derivatives(t1.state, t1.inputs).tobytes() == p.derivatives(t1.state, t1.inputs).tobytes()


_RUN_IN_CHILD = """
import sys, numpy as np, fahv
from fahv import _core
from test_reliability_determinism import natives, ARRAYS
# Eight runs that share a batch (eight lanes with AVX-512, else two batches of four) and a
# longer Case 1 alone.
base = fahv.scenarios.case1().copy(duration=3.0, record_every=7)
more = [base.copy(uncertainty={"C_L": 0.95 + 0.03 * i, "C_M": 1.05 - 0.02 * i}).native_args() for i in range(4)]
long = fahv.scenarios.case1().copy(duration=60.0, record_every=1).native_args()
outs = _core.simulate_many(natives() + more + [long], 1)
np.savez(sys.argv[1], path=_core.CPU_PATH, batch=_core.BATCH_PATH,
         **{f"{i}_{k}": np.asarray(o[k]) for i, o in enumerate(outs) for k in ARRAYS},
         **{f"{i}_m": np.array([o["metrics"][k] for k in sorted(o["metrics"])]) for i, o in enumerate(outs)})
"""


def _run_in_child(tmp_path, name: str, fahv_cpu):
    """`_RUN_IN_CHILD` in a fresh process with FAHV_CPU set to `fahv_cpu` (None: unset)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(here), os.environ.get("PYTHONPATH", "")]))
    env.pop("FAHV_CPU", None)
    if fahv_cpu is not None:
        env["FAHV_CPU"] = fahv_cpu
    out = tmp_path / f"{name}.npz"
    subprocess.run([sys.executable, "-c", _RUN_IN_CHILD, str(out)], check=True, env=env, cwd=here)
    return np.load(out)


def test_baseline_and_vector_loops_reproduce_each_other(tmp_path):
    """The x86-64-v3 step loop, whose kernels use fused multiply-adds, and the baseline one
    (FAHV_CPU=baseline), which rounds products and sums separately, give the same
    trajectories by the criterion the benchmark peers are held to: every recorded signal
    within 1e-6 of its largest magnitude (measured on a 60-s Case 1 at every step: 4e-10
    on the observer's estimate, 1.2e-11 or less on the states and inputs).
    They are not bitwise equal: the closed loop carries the saved roundings along. Each
    loop on its own is bitwise repeatable (the other tests here). Where the processor lacks
    AVX2 both runs take the baseline loop and the trajectories must be bitwise equal."""
    files = {path: _run_in_child(tmp_path, path, "baseline" if path == "baseline" else None)
             for path in ("default", "baseline")}
    a, b = files["default"], files["baseline"]
    assert str(b["path"]) == "baseline"
    assert str(a["path"]) == _core.CPU_PATH
    assert sorted(a.files) == sorted(b.files)
    worst = {}
    for k in a.files:
        if k in ("path", "batch") or k.endswith("_m"):
            continue
        if str(a["path"]) == "baseline":
            assert a[k].tobytes() == b[k].tobytes(), k
        assert a[k].shape == b[k].shape, k
        for i, (ra, rb) in enumerate(zip(np.atleast_2d(a[k]), np.atleast_2d(b[k]))):
            scale = np.max(np.abs(rb))
            err = np.max(np.abs(ra - rb))
            worst[f"{k}[{i}]"] = err / scale if scale > 0 else (0.0 if err == 0 else np.inf)
    assert max(worst.values()) < 1e-6, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


def _has_avx512() -> bool:
    """Whether the processor has the AVX-512 subsets of fahv's x86-64-v4 batch (Linux)."""
    from pathlib import Path

    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    flags = next((line.split(":", 1)[1].split() for line in text.splitlines() if line.startswith("flags")), [])
    return all(f in flags for f in ("avx512f", "avx512vl", "avx512dq", "avx512bw", "avx512cd"))


def test_the_avx512_batch_gives_the_bits_of_the_avx2_one(tmp_path):
    """The batched loop runs as compiled for x86-64-v4 where the processor has AVX-512, and
    gives the bits of the x86-64-v3 copy that FAHV_CPU=v3 forces (eight runs of
    `_RUN_IN_CHILD` share a batch: `simulate_many` batches by default, eight lanes wide in
    the x86-64-v4 copy and four in the x86-64-v3 one)."""
    default, v3 = _run_in_child(tmp_path, "default", None), _run_in_child(tmp_path, "v3", "v3")
    if str(default["path"]) == "x86-64-v3":
        assert str(default["batch"]) == ("x86-64-v4" if _has_avx512() else "x86-64-v3")
        assert str(v3["batch"]) == "x86-64-v3"
    else:
        assert str(default["batch"]) == str(v3["batch"]) == str(default["path"])
    assert sorted(default.files) == sorted(v3.files)
    for k in default.files:
        if k not in ("path", "batch"):
            assert default[k].tobytes() == v3[k].tobytes(), k

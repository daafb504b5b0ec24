"""Batched lanes (issue 22): `monte_carlo`, `sweep` and `_core.simulate_many` run several runs
per core in SIMD lanes by default; every run's result is bitwise the one it has alone, whatever
the width, the workers and the chunks, and `lanes=1` is the single-run loop."""

import math

import fahv
import numpy as np
import pytest
from fahv import _core
from fahv.errors import InvalidInputError


def short(duration=1.5):
    return fahv.scenarios.case2().copy(duration=duration, tracking_from=0.5, chatter_from=0.5, final_window=0.2)


def same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def test_monte_carlo_gives_the_same_runs_at_any_width():
    sc = short()
    base = fahv.monte_carlo(sc, runs=6, seed=3, workers=1, progress=False, lanes=1)
    assert base.n_success == 6
    for kw in ({}, {"lanes": 4, "workers": 2}, {"lanes": 3, "chunk_size": 5}, {"lanes": 2, "workers": 2},
               {"lanes": 8}, {"lanes": 5, "chunk_size": 6}):
        got = fahv.monte_carlo(sc, runs=6, seed=3, progress=False, **{"workers": 1, **kw})
        for a, b in zip(base.summary, got.summary):
            assert a.keys() == b.keys()
            assert all(same(a[k], b[k]) for k in a), kw
        for a, b in zip(base.records, got.records):
            assert np.array_equal(a["time"], b["time"])
            assert all(np.array_equal(a["traces"][k], b["traces"][k]) for k in a["traces"])


def test_simulate_many_batches_bitwise_and_in_order():
    sc = short(1.0)
    scs = [sc.copy(uncertainty={**sc.uncertainty, "C_L": 0.9 + 0.04 * i}) for i in range(5)]
    scs.insert(2, sc.copy(controller="smc_sat"))  # another law: shares a batch, with its own law
    scs.insert(4, sc.copy(controller_options={"elevator_lift": "removed"}))  # another linearization: alone
    args = [s.native_args() for s in scs]
    alone = _core.simulate_many(args, 1, 1)
    for lanes in (None, 8, 4, 2):
        for out, want in zip(_core.simulate_many(args, 2, lanes), alone):
            assert out["metrics"].keys() == want["metrics"].keys()
            assert all(same(out["metrics"][k], want["metrics"][k]) for k in want["metrics"])
            assert np.array_equal(out["states"], want["states"]) and np.array_equal(out["inputs"], want["inputs"])
            assert out["message"] == want["message"]


@pytest.mark.parametrize("fields", [
    {"uncertainty.C_D": [0.9, 1.0, 1.1], "mass_scale": [0.95, 1.05]},
    # Runs of different gains share batches too (each lane runs its own law).
    {"controller_options.lambda_h": [0.3, 0.5, 0.8], "controller_options.smdo_L": [2.0, 3.0]},
])
def test_sweep_in_lanes_is_the_single_run_sweep(fields):
    pytest.importorskip("pandas")
    sc = short(1.0)
    a = fahv.sweep(sc, fields, workers=1, progress=False, lanes=1)
    b = fahv.sweep(sc, fields, workers=2, progress=False)
    assert a.equals(b)


def test_comparison_in_lanes_is_the_single_run_one():
    """Runs of different laws share batches (each lane runs its own law)."""
    sc = short(1.0)
    laws = ("hosm_smdo", "smc_sign", "hosm_red")
    one = fahv.compare(sc, laws, workers=2, lanes=1)
    four = fahv.compare(sc, laws, workers=2)
    for key, r in one.results.items():
        assert np.array_equal(r.states, four.results[key].states), key
        assert np.array_equal(r.inputs, four.results[key].inputs), key


def test_the_default_width_is_the_batch_loops_vector():
    """Eight lanes where the x86-64-v4 batch runs (one AVX-512 register), else four."""
    assert _core.lane_width() == (8 if _core.BATCH_PATH == "x86-64-v4" else 4)
    assert [_core.lane_width(n) for n in (1, 5, 8)] == [1, 5, 8]


def test_campaign_chunks_follow_the_batch_rule():
    """`monte_carlo`'s chunks are the batches `simulate_many` makes: the width, narrowed so that
    every worker has one; a Python count past any machine word saturates."""
    width = _core.lane_width()
    assert _core.batch_width(None, 2 * width, 2) == width
    assert _core.batch_width(None, width, 2) == -(-width // 2)
    assert _core.batch_width(None, 3, 8) == 1
    assert _core.batch_width(8, 12, 2) == 6
    assert _core.batch_width(1, 200, 1) == 1
    assert _core.batch_width(None, 10**30, 10**30) == 1
    assert _core.batch_width(None, 10**30, 1) == width
    with pytest.raises(InvalidInputError) as e:
        _core.batch_width(9, 10, 1)
    assert e.value.field == "lanes"


@pytest.mark.parametrize("bad", [0, 9, -1, 1.5, "4", True])
def test_bad_lanes_are_invalid_inputs(bad):
    with pytest.raises(InvalidInputError) as e:
        fahv.monte_carlo(short(), runs=1, progress=False, lanes=bad)
    assert e.value.field == "lanes"
    with pytest.raises(InvalidInputError) as e:
        _core.simulate_many([], 1, 0)
    assert e.value.field == "lanes"

"""Bounded resources (issue 21, class 1): what a run or a campaign would hold is estimated
before anything is allocated and refused beyond the limit (`fahv.set_limits`,
FAHV_MAX_RECORD_BYTES) with an `InvalidInputError` naming the fields and the estimate.

The cases that once killed the interpreter (SIGABRT from a failed 100-GB allocation) or ran
out of memory run in a child process, so that a regression fails the test instead of the
test run."""

from __future__ import annotations

import time

import fahv
import pytest
from _support import child_result

CHILD = """
import json, fahv
def report(f):
    t0 = time.perf_counter()
    try:
        f()
        out = {"ok": True}
    except BaseException as e:
        out = {"cls": type(e).__name__, "msg": str(e), "field": getattr(e, "field", None)}
    out["seconds"] = time.perf_counter() - t0
    print(json.dumps(out), flush=True)
import time
case1 = fahv.scenarios.case1()
"""

# (label, the call in the child, .field, parts of the message)
RUN_CASES = [
    ("duration 1e6, record_every 1", "fahv.simulate(case1.copy(duration=1e6, record_every=1))", "record_every",
     ["duration = 1000000 s", "dt = 0.001 s", "every 1 step", "296.0 GB", "limit of 2.1 GB"]),
    ("tiny dt", "fahv.simulate(case1.copy(dt=1e-7, duration=50.0))", "record_every",
     ["dt = 0.0000001 s", "every 10 step", "14.8 GB"]),
    ("validate refuses without running", "case1.copy(duration=1e6, record_every=1).validate()", "record_every",
     ["296.0 GB"]),
    ("simulate_many returns the refusal", """
r = fahv._core.simulate_many([case1.copy(duration=1e6, record_every=1).native_args()], 1)[0]
raise r""", "record_every", ["296.0 GB"]),
]

CAMPAIGN_CASES = [
    ("a billion runs", "fahv.monte_carlo(case1.copy(duration=2.0), runs=10**9, progress=False)", "runs",
     ["1000000000 runs", "record_every = 100", "in memory", "fahv.set_limits"]),
    ("10**30 runs", "fahv.monte_carlo(case1.copy(duration=2.0), runs=10**30, progress=False)", "runs",
     ["runs of", "more than the limit"]),
    ("every step of 200 long runs", "fahv.monte_carlo(case1, runs=200, record_every=1, progress=False)", "runs",
     ["200 runs of 300001 recorded samples", "record_every = 1", "GB"]),
]


@pytest.mark.parametrize("label,call,field,parts", RUN_CASES + CAMPAIGN_CASES,
                         ids=[c[0] for c in RUN_CASES + CAMPAIGN_CASES])
def test_oversized_runs_and_campaigns_are_refused_up_front(label, call, field, parts):
    got = child_result(CHILD + f"report(lambda: exec({call!r}))", timeout=120)
    assert got.get("cls") == "InvalidInputError", got  # not a SIGABRT (returncode -6), not MemoryError
    assert got["field"] == field and got["msg"].startswith(f"{field}: "), got
    for part in parts:
        assert part in got["msg"], (part, got["msg"])
    assert got["seconds"] < 10, "refused before any work"


def test_the_limit_is_adjustable_at_run_time_and_by_environment():
    sc = fahv.scenarios.case1().copy(duration=0.5, record_every=7)
    need = sc.recorded_bytes()
    res = fahv.simulate(sc)
    assert need == res.time.size * fahv._core.RECORD_CHANNELS * 8  # the estimate is the record
    before = fahv.set_limits(max_record_bytes=need - 1)
    try:
        assert fahv.limits() == {"max_record_bytes": need - 1}
        with pytest.raises(fahv.InvalidInputError, match="more than the limit") as info:
            fahv.simulate(sc)
        assert info.value.field == "record_every"
        fahv.set_limits(max_record_bytes=need)
        assert fahv.simulate(sc).success
    finally:
        fahv.set_limits(max_record_bytes=before["max_record_bytes"])
    assert fahv.limits() == before
    # The environment variable sets it for a process (and the processes it starts).
    code = CHILD + "report(lambda: fahv.simulate(case1.copy(duration=1.0)))"
    got = child_result(code, env={"FAHV_MAX_RECORD_BYTES": "1000"})
    assert got.get("cls") == "InvalidInputError" and "(1000 bytes;" in got["msg"], got
    got = child_result(code, env={"FAHV_MAX_RECORD_BYTES": "lots"})
    assert got.get("field") == "FAHV_MAX_RECORD_BYTES" and "whole number of bytes" in got["msg"], got
    got = child_result(CHILD + "fahv.set_limits(max_record_bytes=2**40)\n"
                       "report(lambda: fahv.simulate(case1.copy(duration=1.0)))", env={"FAHV_MAX_RECORD_BYTES": "x"})
    assert got.get("ok"), got  # set_limits overrides a malformed variable


def test_a_batch_holds_its_records_together():
    sc = fahv.scenarios.case1().copy(duration=0.5)
    before = fahv.set_limits(max_record_bytes=sc.recorded_bytes())
    try:
        one = fahv._core.simulate_many([sc.native_args()], 1)
        two = fahv._core.simulate_many([sc.native_args()] * 2, 2)
    finally:
        fahv.set_limits(max_record_bytes=before["max_record_bytes"])
    assert isinstance(one[0], dict)
    assert all(isinstance(r, fahv.InvalidInputError) and "the batch's 2 runs would record" in str(r) for r in two)


@pytest.mark.parametrize("value", [0, -1, 1.5, True, "2GB", 2**64])
def test_set_limits_checks_its_argument(value):
    before = fahv.limits()
    with pytest.raises(fahv.InvalidInputError, match="max_record_bytes"):
        fahv.set_limits(max_record_bytes=value)
    assert fahv.limits() == before


def test_a_campaign_checks_its_own_record_every():
    """The campaign's record_every (not the scenario's) is checked before any run: 2**70 used
    to be accepted and every run rejected, a campaign with nothing in it."""
    sc = fahv.scenarios.case2().copy(duration=2.0)
    t0 = time.perf_counter()
    with pytest.raises(fahv.InvalidInputError) as info:
        fahv.monte_carlo(sc, runs=3, record_every=2**70, progress=False)
    assert info.value.field == "record_every" and time.perf_counter() - t0 < 5


def test_a_campaign_that_fits_runs():
    sc = fahv.scenarios.case2().copy(duration=2.0)
    camp = fahv.monte_carlo(sc, runs=3, record_every=1, progress=False)
    assert camp.n_success == 3 and camp.time.size == 2001

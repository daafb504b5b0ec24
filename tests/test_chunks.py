"""`fahv._chunks.run_chunks`, the scheduling of `monte_carlo` and `sweep`: every chunk's result
reaches `finish` once, threads do not wait for each other, and on an error the chunks still
running are cancelled and the finished ones kept."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest
from fahv._chunks import run_chunks


def squares(chunk, threads=1, cancel=None):
    assert threads == 1
    return [c * c for c in chunk]


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_every_chunk_is_finished_once(workers):
    chunks = [list(range(i, i + 3)) for i in range(0, 30, 3)]
    got = []
    run_chunks(squares, chunks, workers, None, lambda chunk, r: got.append((chunk[0], r)))
    assert sorted(got) == [(c[0], [x * x for x in c]) for c in chunks]


def test_on_an_executor_every_chunk_is_finished_once():
    got = []
    with ThreadPoolExecutor(2) as ex:
        run_chunks(squares, [[1], [2], [3]], 8, ex, lambda chunk, r: got.append(r))
    assert sorted(got) == [[1], [4], [9]]


def test_a_thread_takes_the_next_chunk_without_waiting_for_the_others():
    # One slow chunk holds its thread until the other thread has run every quick chunk; a
    # scheduler that waited for the slow one before handing out more would time it out.
    ran = []
    quick_done = threading.Event()

    def work(chunk, threads=1, cancel=None):
        if chunk == "slow":
            return quick_done.wait(5)
        ran.append(chunk)
        if len(ran) == 4:
            quick_done.set()
        return True

    results = {}
    run_chunks(work, ["slow", "a", "b", "c", "d"], 2, None, results.__setitem__)
    assert results == dict.fromkeys(["slow", "a", "b", "c", "d"], True)


def test_an_error_cancels_the_running_chunks_and_keeps_the_finished_ones():
    both_running = threading.Barrier(2)

    def work(chunk, threads=1, cancel=None):
        if chunk == "fails":
            both_running.wait(5)
            raise ValueError("this chunk failed")
        if chunk == "waits":
            both_running.wait(5)
        return "cancelled" if cancel.wait(5) else "not cancelled"

    got = []
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="this chunk failed"):
        run_chunks(work, ["fails", "waits", "queued"], 2, None, lambda chunk, r: got.append((chunk, r)))
    assert time.monotonic() - t0 < 4, "the running chunk was not cancelled"
    # The running chunk saw the cancel and its result was kept; the queued one was cancelled
    # before it started, or started, saw the cancel at once and was kept too.
    assert ("waits", "cancelled") in got
    assert set(got) <= {("waits", "cancelled"), ("queued", "cancelled")}

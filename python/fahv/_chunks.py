"""Chunks of runs on this process's threads or on an executor: how `monte_carlo` and `sweep`
schedule their work."""

from __future__ import annotations

import itertools
import threading
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, ThreadPoolExecutor, as_completed, wait
from typing import Any, Callable, Optional

__all__ = ["run_chunks"]


def run_chunks(fn: Callable[..., Any], chunks: Sequence, workers: int, executor: Optional[Executor],
               finish: Callable[[Any, Any], None]) -> None:
    """Call ``fn(chunk, threads=1, cancel=...)`` for every chunk and ``finish(chunk, result)``
    with each result, in the order they finish.

    - On an executor every chunk is submitted at once (`fn` and the chunks must pickle).
    - On `workers` threads each thread takes the next chunk as soon as it is done with one,
      so no thread waits for another's slowest run (one native call per chunk on all the
      threads left cores idle at every chunk's end). On Ctrl-C, or an error, the chunks still
      running are cancelled through `cancel`, a `threading.Event` that the native calls poll,
      and the results of those that finished are passed to `finish` before the exception
      goes on.
    - On one worker the chunks run in order on the calling thread, where Ctrl-C reaches the
      native call itself.
    """
    if executor is not None:
        _on_executor(fn, chunks, executor, finish)
    elif workers == 1:
        for chunk in chunks:
            finish(chunk, fn(chunk, threads=1, cancel=None))
    else:
        _on_threads(fn, chunks, workers, finish)


def _on_threads(fn: Callable[..., Any], chunks: Sequence, workers: int, finish: Callable[[Any, Any], None]) -> None:
    cancel = threading.Event()
    left = iter(chunks)
    pending: dict = {}
    with ThreadPoolExecutor(workers, thread_name_prefix="fahv-chunks") as pool:
        try:
            while True:
                # Two chunks queued per thread: a thread never waits for this one to hand it one.
                for chunk in itertools.islice(left, 2 * workers - len(pending)):
                    pending[pool.submit(fn, chunk, threads=1, cancel=cancel)] = chunk
                if not pending:
                    return
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    finish(pending.pop(fut), fut.result())
        except BaseException:
            cancel.set()
            for fut in pending:
                fut.cancel()
            for fut in wait(pending).done:
                if not fut.cancelled() and fut.exception() is None:
                    finish(pending[fut], fut.result())
            raise


def _on_executor(fn: Callable[..., Any], chunks: Sequence, executor: Executor,
                 finish: Callable[[Any, Any], None]) -> None:
    futures = {executor.submit(fn, chunk, threads=1): chunk for chunk in chunks}
    try:
        for fut in as_completed(futures):
            finish(futures[fut], fut.result())
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise

"""Wall and CPU time of each stage of a reproduction (`fahv reproduce --timings`).

A stage run in the main thread is charged the process's CPU time over its span: that
includes the Monte-Carlo's native worker threads, and also whatever a concurrent stage
used. A stage run in the figure thread is charged that thread's own CPU time (the native
threads of a run it starts are not in it). `start` tells which stages overlapped.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Stage:
    name: str
    #: Seconds from the clock's start to the stage's start.
    start: float
    wall: float
    cpu: float
    thread: str


class StageClock:
    """Collects `Stage`s; `with clock.stage("case 1"): ...` times one. Thread-safe."""

    def __init__(self) -> None:
        self._t0, self._cpu0 = time.perf_counter(), time.process_time()
        self._lock = threading.Lock()
        self.stages: list[Stage] = []

    @contextmanager
    def stage(self, name: str):
        main = threading.current_thread() is threading.main_thread()
        cpu_clock = time.process_time if main else time.thread_time
        t0, c0 = time.perf_counter(), cpu_clock()
        try:
            yield
        finally:
            stage = Stage(name, t0 - self._t0, time.perf_counter() - t0, cpu_clock() - c0,
                          "main" if main else threading.current_thread().name)
            with self._lock:
                self.stages.append(stage)

    def total(self) -> tuple[float, float]:
        """(wall, process CPU) since the clock started."""
        return time.perf_counter() - self._t0, time.process_time() - self._cpu0

    def wall(self, name: str) -> float:
        """Wall time of the stage `name` (0 if it did not run)."""
        return sum(s.wall for s in self.stages if s.name == name)

    def as_dict(self) -> dict:
        wall, cpu = self.total()
        return {"stages": [asdict(s) for s in sorted(self.stages, key=lambda s: s.start)],
                "total": {"wall": wall, "cpu": cpu}}

    def table(self) -> str:
        """The stages in order of start, as a Markdown table, and the total."""
        wall, cpu = self.total()
        lines = ["| stage | thread | start [s] | wall [s] | CPU [s] |", "|---|---|---:|---:|---:|"]
        for s in sorted(self.stages, key=lambda s: s.start):
            lines.append(f"| {s.name} | {s.thread} | {s.start:.2f} | {s.wall:.2f} | {s.cpu:.2f} |")
        lines.append(f"| **total** | process | 0 | {wall:.2f} | {cpu:.2f} |")
        return "\n".join(lines)

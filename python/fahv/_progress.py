"""Progress of long batches (`monte_carlo`, `sweep`): a tqdm bar with rate and ETA.

`tqdm.auto` picks a notebook widget in Jupyter and a text bar elsewhere. The bar is off by
default when stderr is not a terminal (logs, CI), on when `progress=True`; a callable
`progress(done, total)` is called after every finished chunk instead.
"""

from __future__ import annotations

import sys
from typing import Any, Callable, Union

ProgressArg = Union[bool, Callable[[int, int], Any], None]


def bar_enabled(progress: ProgressArg) -> bool:
    """Whether `progress` asks for a bar: True, or None with stderr on a terminal."""
    if progress is True:
        return True
    if progress is None:
        isatty = getattr(sys.stderr, "isatty", None)
        return bool(isatty and isatty())
    return False


class Progress:
    """Counts finished items; drives a tqdm bar and/or a user callback."""

    def __init__(self, total: int, progress: ProgressArg, desc: str, unit: str = "run") -> None:
        self.total, self.done = total, 0
        self.callback = progress if callable(progress) and progress is not True else None
        self.bar = None
        if bar_enabled(progress):
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)

    def update(self, n: int) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        if self.callback is not None:
            self.callback(self.done, self.total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

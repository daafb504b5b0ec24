"""Resource limits: how much memory one run, or one campaign, may fill with recorded samples.

A run records `samples = steps // record_every + 1` (+ 1 for a last partial step) samples of
`fahv._core.RECORD_CHANNELS` (37) float64 channels (18 more with disturbances, an actuator or
a sensor model: `SimulationResult.exogenous` and `.measured`). A Monte-Carlo campaign's runs
record only 9 of them (time and `montecarlo.TRACE_SIGNALS`, plus any exogenous channels), and
it keeps those for every run. A run or a campaign that would hold more
than the limit is refused before anything is allocated, with an `InvalidInputError` that names
the fields and gives the estimate.

The limit is 2 GiB (`fahv._core.DEFAULT_MAX_RECORD_BYTES`) unless the environment variable
`FAHV_MAX_RECORD_BYTES` (a whole number of bytes, read when fahv first checks a run) or
`set_limits(max_record_bytes=...)` says otherwise.
"""

from __future__ import annotations

import os
from typing import Any, Optional

import numpy as np

from . import _core
from .errors import InvalidInputError

ENV = "FAHV_MAX_RECORD_BYTES"
DEFAULT_MAX_RECORD_BYTES: int = _core.DEFAULT_MAX_RECORD_BYTES
_UNSET = object()


def limits() -> dict:
    """The limits in force: {"max_record_bytes": bytes}."""
    return {"max_record_bytes": int(_core.max_record_bytes())}


def set_limits(max_record_bytes: Any = _UNSET) -> dict:
    """Change the limits for this process and the processes it starts (process pools inherit
    `FAHV_MAX_RECORD_BYTES`); returns the previous ones. `None` restores the default.

        fahv.set_limits(max_record_bytes=8 * 2**30)   # allow 8 GiB per run or campaign
    """
    try:
        before = limits()
    except InvalidInputError:  # a malformed FAHV_MAX_RECORD_BYTES, which this call may fix
        before = {"max_record_bytes": None}
    if max_record_bytes is _UNSET:
        return before
    if max_record_bytes is None:
        n = DEFAULT_MAX_RECORD_BYTES
        os.environ.pop(ENV, None)
    else:
        n = whole(max_record_bytes, "max_record_bytes", minimum=1)
        if n >= 2**64:
            raise InvalidInputError(f"max_record_bytes: must be < 2**64, got {n}", field="max_record_bytes")
        os.environ[ENV] = str(n)
    _core.set_max_record_bytes(n)
    return before


def whole(value: Any, field: str, minimum: Optional[int] = None) -> int:
    """An int (NumPy integers too; not bool, not float) >= minimum, or `InvalidInputError`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidInputError(f"{field}: expected a whole number, got {type(value).__name__} {value!r}",
                                field=field)
    n = int(value)
    if minimum is not None and n < minimum:
        raise InvalidInputError(f"{field}: must be >= {minimum}, got {n}", field=field)
    return n


def human_bytes(n: float) -> str:
    """`n` bytes for people, in powers of 1000 as the core writes them ("88.8 MB")."""
    units = ("B", "kB", "MB", "GB", "TB", "PB", "EB", "ZB", "YB")
    v, unit = float(n), 0
    while v >= 1000 and unit + 1 < len(units):
        v, unit = v / 1000, unit + 1
    return f"{v:.0f} B" if unit == 0 else f"{v:.1f} {units[unit]}"


__all__ = ["DEFAULT_MAX_RECORD_BYTES", "limits", "set_limits"]

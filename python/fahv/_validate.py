"""Argument checks shared by the public functions (messages name the field)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InvalidInputError


def vector(value: Any, n: int, field: str) -> np.ndarray:
    """A finite float vector of length `n`."""
    try:
        if np.iscomplexobj(value):
            raise InvalidInputError(f"{field}: complex values are not accepted", field=field)
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as e:
        if isinstance(e, InvalidInputError):
            raise
        raise InvalidInputError(f"{field}: not convertible to a float array ({e})", field=field) from None
    if arr.shape != (n,):
        raise InvalidInputError(f"{field}: expected shape ({n},), got {arr.shape}", field=field)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InvalidInputError(f"{field}: element {bad[0]} is not finite ({arr[bad[0]]})", field=field)
    return np.ascontiguousarray(arr)


def number(value: Any, field: str, *, positive: bool = False, minimum: float | None = None) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{field}: expected a number, got {value!r}", field=field) from None
    if not math.isfinite(x):
        raise InvalidInputError(f"{field}: must be finite, got {x}", field=field)
    if positive and not x > 0:
        raise InvalidInputError(f"{field}: must be > 0, got {x}", field=field)
    if minimum is not None and x < minimum:
        raise InvalidInputError(f"{field}: must be >= {minimum}, got {x}", field=field)
    return x

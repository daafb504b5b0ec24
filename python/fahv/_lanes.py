"""The `lanes` argument of the batch runners (`monte_carlo`, `sweep`, `compare`)."""

from __future__ import annotations

from typing import Any, Optional

from . import _core
from .limits import whole


def check_lanes(lanes: Any) -> Optional[int]:
    """`lanes` as the core takes it: None (the core's default width) or a whole number the
    core accepts (1 runs one at a time); else InvalidInputError with field "lanes"."""
    if lanes is not None:
        lanes = whole(lanes, "lanes", minimum=1)
    _core.lane_width(lanes)  # the core checks the width
    return lanes

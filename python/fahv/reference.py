"""Commands the vehicle tracks: the paper's steps, piecewise-linear tables through the same
prefilter, or a reference given as a function of time with its derivatives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from .errors import InvalidInputError

#: The keys a reference function returns: V_d, h_d and their first four derivatives.
REFERENCE_KEYS = tuple(f"{ch}_d{sfx}" for ch in ("V", "h") for sfx in ("", "_dot", "_ddot", "_dddot", "_ddddot"))


@dataclass(frozen=True)
class Reference:
    """A scenario's command (``scenario.reference``).

    Use the constructors: `Reference.step` (the paper's, the default), `Reference.table` and
    `Reference.function`.
    """

    kind: str = "step"
    timepts: Optional[tuple] = None
    V: Optional[tuple] = None
    h: Optional[tuple] = None
    fn: Optional[Callable[[np.ndarray], Any]] = None

    @classmethod
    def step(cls) -> Reference:
        """The paper's steps ``dV`` and ``dh`` at t = 0 through the prefilter (§4)."""
        return cls()

    @classmethod
    def table(cls, timepts, V=None, h=None) -> Reference:
        """A piecewise-linear command through the scenario's prefilter.

        Parameters
        ----------
        timepts : array_like
            Strictly increasing knot times, s. Before the first knot the command is the
            first value, after the last the last.
        V, h : array_like, optional
            The commanded speed (ft/s) and altitude (ft) at the knots; one omitted is held at
            its initial value. The prefilter starts at rest at the initial state, so a first
            value away from it is a step at t = 0.

        Returns
        -------
        Reference
        """
        t = tuple(float(x) for x in np.asarray(timepts, dtype=float).ravel())
        vals = {k: None if v is None else tuple(float(x) for x in np.asarray(v, dtype=float).ravel())
                for k, v in (("V", V), ("h", h))}
        for k, v in vals.items():
            if v is not None and len(v) != len(t):
                raise InvalidInputError(f"reference.{k}: {len(v)} values for {len(t)} timepts",
                                        field=f"reference.{k}")
        return cls(kind="table", timepts=t, **vals)

    @classmethod
    def function(cls, fn: Callable[[np.ndarray], Any]) -> Reference:
        """The reference itself, given with its derivatives (no prefilter).

        Parameters
        ----------
        fn : callable
            ``fn(t)`` with ``t`` an array of times (s) returns a mapping with the keys
            `REFERENCE_KEYS` (``V_d`` ... ``V_d_ddddot``, ``h_d`` ... ``h_d_ddddot``), each
            an array like ``t`` (or a scalar). It is evaluated once, at every sample
            ``k * dt`` of the run; between samples the loop takes the Taylor polynomial of
            the given derivatives, and after the last sample the last value, held.

        Returns
        -------
        Reference
        """
        if not callable(fn):
            raise InvalidInputError(f"reference: Reference.function needs a callable, got {type(fn).__name__}",
                                    field="reference")
        return cls(kind="function", fn=fn)

    def to_spec(self, dt: float, duration: float, initial: Callable[[], tuple]) -> dict:
        """The core schema's ``reference`` of a run with step ``dt`` (s) and horizon
        ``duration`` (s); ``initial()`` gives the (V, h) it starts from (for a held channel)."""
        if self.kind == "step":
            return {"kind": "step"}
        if self.kind == "table":
            n = len(self.timepts)
            start = initial() if None in (self.V, self.h) else (None, None)
            held = {k: (getattr(self, k) if getattr(self, k) is not None else (start[i],) * n)
                    for i, k in enumerate(("V", "h"))}
            return {"kind": "table", "timepts": list(self.timepts), "V": list(held["V"]), "h": list(held["h"])}
        return self._sampled(dt, duration)

    def _sampled(self, dt: float, duration: float) -> dict:
        # Every sample of the horizon, whichever way the core rounds duration / dt (one more
        # sample past it is held unused).
        t = np.arange(int(np.ceil(duration / dt)) + 1) * dt
        try:
            got = self.fn(t)
        except Exception as e:
            raise InvalidInputError(f"reference: the reference function raised {type(e).__name__}: {e}",
                                    field="reference") from e
        missing = [k for k in REFERENCE_KEYS if k not in got] if hasattr(got, "__contains__") else REFERENCE_KEYS
        if missing:
            raise InvalidInputError(f"reference: the reference function must return the keys {REFERENCE_KEYS}; "
                                    f"missing {tuple(missing)}", field="reference")
        cols = {k: np.broadcast_to(np.asarray(got[k], dtype=float), t.shape) for k in REFERENCE_KEYS}
        out = {"kind": "samples", "dt": float(dt)}
        for ch in ("V", "h"):
            block = np.stack([cols[k] for k in REFERENCE_KEYS if k.startswith(ch + "_")], axis=1)
            out[ch] = block.ravel().tolist()
        return out


def reference_spec(value: Any, dt: float, duration: float, initial: Callable[[], tuple]) -> Any:
    """A scenario's ``reference`` field as the core's schema takes it (dicts pass through)."""
    if isinstance(value, Reference):
        return value.to_spec(dt, duration, initial)
    return value

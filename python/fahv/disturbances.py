"""Time profiles of the disturbances and the gust (``scenario.disturbances``): piecewise-linear
signals, built from steps, pulses, sines, tables or seeded random noise.

The loop adds ``V`` (ft/s^2) to V', ``gamma`` (rad/s) to gamma' and ``Q`` (rad/s^2) to Q'; ``gust``
is a vertical gust (ft/s, up positive) whose angle of attack atan(w / V) the aerodynamic forces
see. Example: ``scenario.disturbances = {"Q": Profile.pulse(50, 52, 1e-3), "gust": Profile.random(
5.0, 0.5, 300, seed=1)}``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

#: The disturbance channels and their units.
DISTURBANCE_UNITS = {"V": "ft/s^2", "gamma": "rad/s", "Q": "rad/s^2", "gust": "ft/s"}


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear signal through knots, held outside them."""

    timepts: tuple
    values: tuple

    def __post_init__(self):
        t, v = np.asarray(self.timepts, dtype=float), np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size == 0:
            raise InvalidInputError(f"disturbances: a profile needs as many values as timepts, at least one "
                                    f"(got {t.shape} and {v.shape})", field="disturbances")
        object.__setattr__(self, "timepts", tuple(t.tolist()))
        object.__setattr__(self, "values", tuple(v.tolist()))

    def __call__(self, t) -> np.ndarray:
        """The profile at times ``t`` (what the loop applies)."""
        return np.interp(np.asarray(t, dtype=float), self.timepts, self.values)

    def to_spec(self) -> dict:
        return {"timepts": list(self.timepts), "values": list(self.values)}

    @classmethod
    def table(cls, timepts, values) -> Profile:
        """Given knots (s) and values."""
        return cls(tuple(np.ravel(timepts)), tuple(np.ravel(values)))

    @classmethod
    def step(cls, t0: float, value: float) -> Profile:
        """0 before ``t0`` (s), ``value`` after."""
        return cls((t0, np.nextafter(t0, np.inf)), (0.0, value))

    @classmethod
    def pulse(cls, t0: float, t1: float, value: float) -> Profile:
        """``value`` between ``t0`` and ``t1`` (s), 0 elsewhere."""
        if not t1 > t0:
            raise InvalidInputError(f"disturbances: a pulse needs t1 > t0, got {t0}, {t1}", field="disturbances")
        eps = np.nextafter
        return cls((t0, eps(t0, np.inf), t1, eps(t1, np.inf)), (0.0, value, value, 0.0))

    @classmethod
    def sine(cls, amplitude: float, frequency_hz: float, duration: float, t0: float = 0.0,
             points_per_period: int = 64) -> Profile:
        """``amplitude sin(2 pi f (t - t0))`` from ``t0`` for ``duration`` s, knots every
        1/``points_per_period`` of a period (the linear interpolation's error is below
        (pi / points_per_period)^2 / 2 of the amplitude: 0.12 % at 64)."""
        n = max(2, int(np.ceil(duration * frequency_hz * points_per_period)) + 1)
        t = np.linspace(0.0, duration, n)
        return cls(tuple(t + t0), tuple(amplitude * np.sin(2 * np.pi * frequency_hz * t)))

    @classmethod
    def random(cls, sigma: float, bandwidth_hz: float, duration: float, seed: int, t0: float = 0.0) -> Profile:
        """Seeded Gaussian noise of standard deviation ``sigma`` at the knots, spaced
        1 / (2 ``bandwidth_hz``) s apart over ``duration`` s from ``t0`` (linear between them:
        most of its power below ``bandwidth_hz``). The same seed gives the same profile
        (NumPy's PCG64)."""
        if not (sigma >= 0 and bandwidth_hz > 0 and duration > 0):
            raise InvalidInputError("disturbances: Profile.random needs sigma >= 0, bandwidth_hz > 0 and "
                                    f"duration > 0, got {sigma}, {bandwidth_hz}, {duration}", field="disturbances")
        n = int(np.ceil(duration * 2 * bandwidth_hz)) + 1
        t = t0 + np.arange(n) / (2 * bandwidth_hz)
        v = sigma * np.random.default_rng(seed).standard_normal(n)
        return cls(tuple(t), tuple(v))


def disturbances_spec(value) -> dict:
    """``scenario.disturbances`` as the core's schema takes it (profiles to plain data)."""
    if not isinstance(value, dict):
        return value
    return {k: (p.to_spec() if isinstance(p, Profile) else p) for k, p in value.items()}

"""Linear ramps of float parameters between two values over a time span."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Ramp:
    """Value goes linearly from v0 at t0 to v1 at t0 + duration (s), then stays at v1."""

    t0: float
    v0: float
    v1: float
    duration: float

    def value(self, t: float) -> float:
        """The ramp's value at time t."""
        if self.duration <= 0.0 or t >= self.t0 + self.duration:
            return self.v1
        if t <= self.t0:
            return self.v0
        return self.v0 + (self.v1 - self.v0) * (t - self.t0) / self.duration

    def done(self, t: float) -> bool:
        """True once the ramp has reached v1."""
        return t >= self.t0 + self.duration - 1e-12

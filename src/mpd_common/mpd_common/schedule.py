"""Timed parameter changes (scenario events), applied at the first sample at or after their time."""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass, field

from .parameters import Value

#: tolerance (s) when comparing an event time with a sample time.
TIME_EPS = 1e-9


@dataclass(frozen=True, order=True)
class Event:
    """Set ``node``'s ``parameter`` to ``value`` at sim time ``t`` (s), optionally ramped."""

    t: float
    seq: int = field(compare=True)
    node: str = field(compare=False)
    parameter: str = field(compare=False)
    value: Value = field(compare=False)
    ramp_time: float = field(default=0.0, compare=False)
    source: str = field(default="", compare=False)


class EventSchedule:
    """Events waiting for their time, kept sorted; :meth:`due` pops those whose time has come."""

    def __init__(self) -> None:
        self._events: list[Event] = []
        self._seq = itertools.count()

    def add(self, t: float, node: str, parameter: str, value: Value, ramp_time: float = 0.0,
            source: str = "", now: float | None = None) -> Event:
        """Schedule an event; refuse times in the past of ``now`` or a bad ramp time."""
        if not math.isfinite(t):
            raise ValueError(f"event time must be finite, got {t}")
        if now is not None and t < now - TIME_EPS:
            raise ValueError(f"event at t = {t} s is in the past (now {now:.3f} s)")
        if not (math.isfinite(ramp_time) and ramp_time >= 0.0):
            raise ValueError(f"ramp_time must be finite and >= 0, got {ramp_time}")
        event = Event(t, next(self._seq), node, parameter, value, ramp_time, source)
        bisect.insort(self._events, event)
        return event

    def due(self, t: float) -> list[Event]:
        """Remove and return the events with time <= t (s), in time order."""
        if not self._events or self._events[0].t > t + TIME_EPS:
            return []
        n = 0
        while n < len(self._events) and self._events[n].t <= t + TIME_EPS:
            n += 1
        due, self._events = self._events[:n], self._events[n:]
        return due

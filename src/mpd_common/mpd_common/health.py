"""Health bookkeeping of a node: rejected-input counters, input ages, alarms that latch.

Pure: the ROS side (:mod:`mpd_common.ros.health`) publishes what these hold.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field


@dataclass
class InputHealth:
    """Counters and the latest accepted sample time of each named input (a topic)."""

    accepted: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    last_reason: dict[str, str] = field(default_factory=dict)
    last_time: dict[str, float] = field(default_factory=dict)

    def accept(self, name: str, t: float) -> None:
        """An input sample stamped t (s sim) was taken."""
        self.accepted[name] += 1
        self.last_time[name] = t

    def reject(self, name: str, reason: str) -> int:
        """An input sample was refused for ``reason``; return the count for this input."""
        self.rejected[name] += 1
        self.last_reason[name] = reason
        return self.rejected[name]

    def age(self, name: str, now: float) -> float:
        """Sim time since the newest accepted sample of ``name`` (s); inf if none yet. 0 for a
        sample stamped after ``now``: a node's /clock lags the streams it reads by up to the
        plant's ``clock_period``."""
        t = self.last_time.get(name)
        return math.inf if t is None else max(now - t, 0.0)


@dataclass(frozen=True)
class AlarmChange:
    """An alarm that was raised (active) or cleared."""

    code: str
    active: bool
    message: str
    level: int
    value: float
    limit: float


class Alarms:
    """Latching alarms: :meth:`set` reports a change only when an alarm's state changes."""

    WARN, ERROR = 1, 2

    def __init__(self) -> None:
        self.active: dict[str, AlarmChange] = {}

    def set(self, code: str, active: bool, message: str = "", level: int = WARN,
            value: float = math.nan, limit: float = math.nan) -> AlarmChange | None:
        """Raise or clear ``code``; return the change, or None if its state is unchanged."""
        if active == (code in self.active):
            return None
        change = AlarmChange(code, active, message, level, value, limit)
        if active:
            self.active[code] = change
        else:
            del self.active[code]
        return change

    @property
    def level(self) -> int:
        """The highest level among active alarms (0 when none)."""
        return max((a.level for a in self.active.values()), default=0)

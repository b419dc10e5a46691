"""Simulation time (float seconds) to and from builtin_interfaces/Time."""

from __future__ import annotations

from builtin_interfaces.msg import Time


def to_time_msg(t: float) -> Time:
    """Float seconds (>= 0) to a Time message, rounded to the nanosecond."""
    ns = round(t * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time_msg(stamp: Time) -> float:
    """A Time message to float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


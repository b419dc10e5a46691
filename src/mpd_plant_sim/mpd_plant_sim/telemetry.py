"""Mud-pulse telemetry of the bottomhole pressure and flow: slow, delayed, lost without flow."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class TelemetrySample:
    """One telemetry word: p_bit (bar) and q_bit (m³/s) taken downhole at sample_time (s)."""

    sequence: int
    sample_time: float
    arrival_time: float
    p_bit: float
    q_bit: float


class MudPulseTelemetry:
    """Sample-and-hold every ``period`` s, delivered ``latency`` s later.

    Pulses need circulation: a word is sampled only while q_pump >= ``min_flow``, and a word in
    transit is lost if the flow drops below ``min_flow`` before it has arrived (as in a
    connection or a pump shutdown). Sample times are multiples of ``period``.
    """

    def __init__(self, period: float = 10.0, latency: float = 3.0, min_flow: float = 0.002,
                 enabled: bool = True) -> None:
        self.configure(period, latency, min_flow, enabled)
        self._in_transit: deque[TelemetrySample] = deque()
        self._next_sample = 0.0
        self._sequence = 0
        self.lost = 0

    def configure(self, period: float, latency: float, min_flow: float, enabled: bool) -> None:
        """Change the telemetry settings from now on (period, latency in s; min_flow m³/s)."""
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"telemetry period must be positive, got {period}")
        if not (math.isfinite(latency) and latency >= 0.0):
            raise ValueError(f"telemetry latency must be >= 0, got {latency}")
        if not (math.isfinite(min_flow) and min_flow >= 0.0):
            raise ValueError(f"telemetry min_flow must be >= 0, got {min_flow}")
        self.period, self.latency, self.min_flow, self.enabled = period, latency, min_flow, enabled

    def update(self, t: float, p_bit: float, q_bit: float, q_pump: float) -> list[TelemetrySample]:
        """Advance to sim time t (s) and return the words that arrive at t."""
        flowing = q_pump >= self.min_flow
        if not flowing and self._in_transit:
            self.lost += len(self._in_transit)
            self._in_transit.clear()
        if t + 1e-9 >= self._next_sample:
            if self.enabled and flowing:
                self._in_transit.append(TelemetrySample(
                    self._sequence, t, t + self.latency, p_bit, q_bit))
                self._sequence += 1
            self._next_sample = (math.floor(t / self.period + 1e-9) + 1) * self.period
        arrived = []
        while self._in_transit and self._in_transit[0].arrival_time <= t + 1e-9:
            arrived.append(self._in_transit.popleft())
        return arrived

"""Pure input delay e^{−τs} on a piecewise-constant signal (the choke command u_c)."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from mpd_common.batch import all_finite, is_batch, smallest


class InputDelay:
    """Returns u(t − τ) for a signal that changes only at the times it is pushed (ZOH).

    τ may change at run time; a shorter τ releases queued values at once, a longer one holds
    the current value until the delayed time catches up. In a batch τ is an array (one delay
    per run) and each run sees the last value pushed at or before its own t − τ.
    """

    def __init__(self, tau: float, u0: float) -> None:
        self.tau = tau
        self._queue: deque[tuple[float, float]] = deque()
        self._current = u0
        self._last_push = -math.inf

    @property
    def tau(self) -> float:
        """Delay (s)."""
        return self._tau

    @tau.setter
    def tau(self, tau: float) -> None:
        if not (all_finite(tau) and smallest(tau) >= 0.0):
            raise ValueError(f"input delay tau must be finite and >= 0, got {tau}")
        self._tau = tau

    def push(self, t: float, u: float) -> None:
        """Record that the input became u at time t (s); times must not decrease."""
        if t < self._last_push:
            raise ValueError(f"delay line input at t = {t} s is older than the last one")
        self._last_push = t
        self._queue.append((t, u))

    def value(self, t: float) -> float:
        """The delayed input at time t, u(t − τ)."""
        horizon = t - self._tau + 1e-9
        queue = self._queue
        if not is_batch(horizon):
            while queue and queue[0][0] <= horizon:
                self._current = queue.popleft()[1]
            return self._current
        while queue and queue[0][0] <= horizon.min():  # due for every run
            self._current = queue.popleft()[1]
        current = self._current
        for t_push, u in queue:  # due for some runs; times increase along the queue
            due = t_push <= horizon
            if not due.any():
                break
            current = np.where(due, u, current)
        return current

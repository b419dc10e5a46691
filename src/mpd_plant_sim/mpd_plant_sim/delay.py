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
        self._released = None  # batch: per run, how many entries at the queue's head are due
        self._stacked = None  # batch: (times, values) of the queue as arrays, until it changes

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
        self._stacked = None

    def value(self, t: float) -> float:
        """The delayed input at time t, u(t − τ)."""
        horizon = t - self._tau + 1e-9
        queue = self._queue
        if not is_batch(horizon):
            while queue and queue[0][0] <= horizon:
                self._current = queue.popleft()[1]
                self._released = self._stacked = None
            return self._current
        return self._batch_value(horizon)

    def _batch_value(self, horizon: np.ndarray) -> np.ndarray:
        """u(t − τ) per run: the last entry pushed at or before each run's horizon; an entry once
        released stays released when τ grows (as in a single run)."""
        queue = self._queue
        if not queue:
            return self._current
        if self._stacked is None:
            times = np.fromiter((entry[0] for entry in queue), float, len(queue))
            rows = [np.asarray(entry[1], float).ravel() for entry in queue]
            width = max(row.size for row in rows)  # a scalar serves every run
            self._stacked = times, np.array([row if row.size == width else
                                             np.broadcast_to(row, (width,)) for row in rows])
        times, values = self._stacked
        due = np.searchsorted(times, horizon, side="right")  # times increase along the queue
        if self._released is not None:
            due = np.maximum(due, self._released)
        for_all = int(due.min())
        if for_all:  # due for every run: leaves the queue
            for _ in range(for_all - 1):
                queue.popleft()
            self._current = queue.popleft()[1]
            due = due - for_all
            times, values = self._stacked = times[for_all:], values[for_all:]
        self._released = due
        if not due.any():
            return np.broadcast_to(self._current, horizon.shape).astype(float)
        runs = np.arange(horizon.size)
        if values.shape[1] == 1:
            runs = np.zeros_like(runs)
        held = values[np.maximum(due - 1, 0), runs]
        return np.where(due > 0, held, self._current)

"""Bias correction of p̄_bit from slow bottomhole telemetry (beyond the paper).

Drill-string parameter errors (F_d, ρ_d) bias p̄_bit by a few bar, since the estimator trusts
them by design. Each telemetry word p_bit(t_s), taken downhole at t_s and arriving seconds
later, is compared with the *uncorrected* estimate at t_s (not at arrival); the difference
is the bias. The applied correction follows the latest bias through a first-order blend
(time constant ``blend_time``), since a step in the fed-back pressure would excite the
lightly damped adaptation loop of the controller. For the same reason switching the
correction on or off does not step it: switched off, the applied correction blends out to
zero (the bias is still tracked), switched on it blends in again from where it is.
"""

from __future__ import annotations

import bisect
import math
from collections import deque


class TelemetryBiasCorrector:
    """Keeps a history of p̄_bit and blends in bias corrections from telemetry."""

    def __init__(self, T: float, blend_time: float, history: float,
                 enabled: bool = True) -> None:
        self.T = T
        self.enabled = enabled  #: False: the applied correction blends to zero
        self.set_blend_time(blend_time)
        self._times: deque[float] = deque(maxlen=max(2, int(history / T) + 1))
        self._values: deque[float] = deque(maxlen=self._times.maxlen)
        self.target = 0.0  #: the latest bias (bar)
        self.correction = 0.0  #: the applied correction (bar)
        self.last_sample_time = math.nan
        self.used = 0
        self.rejected = 0

    def set_blend_time(self, blend_time: float) -> None:
        """Time constant (s) of the first-order blend towards the latest bias."""
        if not (blend_time > 0.0 and math.isfinite(blend_time)):
            raise ValueError(f"telemetry blend time must be positive, got {blend_time}")
        self.blend_time = blend_time
        self._alpha = 1.0 - math.exp(-self.T / blend_time)

    def record(self, t: float, p_bit_raw: float) -> float:
        """Store the uncorrected estimate at t (s), advance the blend towards the bias (towards
        zero when disabled); return the applied correction (bar)."""
        self._times.append(t)
        self._values.append(p_bit_raw)
        goal = self.target if self.enabled else 0.0
        self.correction += self._alpha * (goal - self.correction)
        return self.correction

    def estimate_at(self, t: float) -> float | None:
        """The recorded uncorrected estimate at time t (linear interpolation), if covered."""
        times = self._times
        if not times or t < times[0] - 1e-9 or t > times[-1] + 1e-9:
            return None
        i = bisect.bisect_left(times, t - 1e-9)
        if i >= len(times) or abs(times[i] - t) <= 1e-9 or i == 0:
            return self._values[min(i, len(times) - 1)]
        t0, t1 = times[i - 1], times[i]
        w = (t - t0) / (t1 - t0)
        return self._values[i - 1] * (1.0 - w) + self._values[i] * w

    def telemetry(self, sample_time: float, p_bit: float) -> bool:
        """Use a telemetry word taken at sample_time (s); False if it is outside the history."""
        reference = self.estimate_at(sample_time)
        if reference is None:
            self.rejected += 1
            return False
        self.target = p_bit - reference
        self.last_sample_time = sample_time
        self.used += 1
        return True

    def reset(self) -> None:
        """Forget history and correction."""
        self._times.clear()
        self._values.clear()
        self.target = self.correction = 0.0
        self.last_sample_time = math.nan

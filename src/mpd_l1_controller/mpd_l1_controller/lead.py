"""The lead part of the control law's filter D(s) = L(s)/s (eq. 12), L(s) = d_F(s)/(wn² (τs+1)²).

d_F(s) = s² + 2ζ wn s + wn² is the denominator of the actuator model F(s) = wn²/d_F(s), so
F(s) D(s) = 1/(s (τs + 1)²): the lead cancels the modelled actuator lag and replaces it by a
double pole at −1/τ. L(0) = 1, so the DC behaviour of D(s) = 1/s (C(0) = 1) is unchanged. The
loop filter C(s) = kω/(s (τs+1)² + kω) can then be made fast enough for condition (9) over
the whole ω envelope (docs/model.md, 'Condition (9)').

L is biproper; it is stepped exactly (zero-order hold of its input over T) in controllable
canonical form, written out element by element so that one run and a batch of runs give
bit-identical results.
"""

from __future__ import annotations

import math

import numpy as np
from mpd_common.discretize import zoh


class Lead:
    """L(s) = (s² + 2ζ wn s + wn²) / (wn² (τ s + 1)²) sampled at T (s)."""

    def __init__(self, tau: float, wn: float, zeta: float, T: float) -> None:
        if not (tau > 0.0 and wn > 0.0 and zeta > 0.0 and math.isfinite(tau + wn + zeta)):
            raise ValueError(f"lead needs tau, wn, zeta > 0, got {tau}, {wn}, {zeta}")
        # L(s) = d + (c1 s + c0) / (s² + a1 s + a0), monic denominator (τs + 1)²/τ²
        a1, a0 = 2.0 / tau, 1.0 / tau ** 2
        n2, n1, n0 = (np.array([1.0, 2.0 * zeta * wn, wn ** 2]) / (wn ** 2 * tau ** 2))
        self.d = n2
        self.c1, self.c0 = n1 - n2 * a1, n0 - n2 * a0
        ad, bd = zoh([[0.0, 1.0], [-a0, -a1]], [[0.0], [1.0]], T)
        self._ad = ad.tolist()
        self._bd = bd[:, 0].tolist()
        self.x0 = self.x1 = 0.0

    def reset(self, shape: tuple[int, ...] = ()) -> None:
        """Zero state: no error signal seen yet (floats, or arrays of that shape)."""
        self.x0 = np.zeros(shape) if shape else 0.0
        self.x1 = np.zeros(shape) if shape else 0.0

    def step(self, e):
        """Output L[e] at this sample for the input e held over the next T, then advance."""
        y = self.d * e + self.c0 * self.x0 + self.c1 * self.x1
        (a00, a01), (a10, a11) = self._ad
        b0, b1 = self._bd
        self.x0, self.x1 = (a00 * self.x0 + a01 * self.x1 + b0 * e,
                            a10 * self.x0 + a11 * self.x1 + b1 * e)
        return y

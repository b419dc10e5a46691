"""The design actuator model F̂(s) = wn²/(s² + 2ζ wn s + wn²) inside the predictor (10).

With ``predictor_input: actuator_model`` the predictor, the regressor of ω̂ (11a) and η̂ of
the control law (12) see the opening the actuator model predicts, v = F̂(s) u_c, rather than
the command u_c itself: the plant's opening z_c lags the command through F(s) (eq. 1,
docs/model.md), and a predictor fed with u_c makes ω̂ learn that lag instead of the input
gain. η̂ must use F̂ u_c too: with ω̂ u_c in η̂ the loop through η̂ becomes a Smith predictor
of F, which changes the set-point response (overshoot 1.2-3.7 bar, measured).

F̂ is stepped exactly (zero-order hold of u_c over T). The predictor needs, over the same
period, the integral ∫₀ᵀ e^{a (T − s)} v(s) ds of the predicted opening, with a the
predictor's pole; it is linear in (v, v̇) at the start of the period and the held u_c, so its
three coefficients come from one augmented matrix exponential: for the system
[p, v, v̇]' = [[a, 1, 0], [0, 0, 1], [0, −wn², −2ζ wn]] [p, v, v̇] + [0, 0, wn²] u, the first
row of the ZOH map gives them. Everything is written element by element so that one run and a
batch of runs (arrays) give bit-identical results.
"""

from __future__ import annotations

import math

import numpy as np
from mpd_common.discretize import zoh


class ActuatorModel:
    """F̂(s) = wn²/(s² + 2ζ wn s + wn²) sampled at T (s), with the predictor integral for the
    predictor pole a (1/s)."""

    def __init__(self, wn: float, zeta: float, a: float, T: float) -> None:
        if not (wn > 0.0 and zeta > 0.0 and math.isfinite(wn + zeta + a)):
            raise ValueError(f"actuator model needs wn > 0 and zeta > 0, got {wn}, {zeta}")
        ad, bd = zoh([[a, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -wn ** 2, -2.0 * zeta * wn]],
                     [[0.0], [0.0], [wn ** 2]], T)
        #: ∫₀ᵀ e^{a (T − s)} v(s) ds = g_v v + g_d v̇ + g_u u over one period
        self.g_v, self.g_d, self.g_u = float(ad[0, 1]), float(ad[0, 2]), float(bd[0, 0])
        (self._a11, self._a12), (self._a21, self._a22) = ad[1:, 1:].tolist()
        self._b1, self._b2 = float(bd[1, 0]), float(bd[2, 0])
        self.v = 0.0  #: predicted opening F̂ u_c
        self.v_dot = 0.0  #: its rate (1/s)

    def reset(self, u_c) -> None:
        """At rest at the opening u_c (a float, or an array for a batch)."""
        self.v = u_c.copy() if isinstance(u_c, np.ndarray) else u_c
        self.v_dot = np.zeros_like(u_c) if isinstance(u_c, np.ndarray) else 0.0

    def integral(self, u_c):
        """∫₀ᵀ e^{a (T − s)} v(s) ds over the coming period with u_c held."""
        return self.g_v * self.v + self.g_d * self.v_dot + self.g_u * u_c

    def step(self, u_c) -> None:
        """Advance over one period with u_c held."""
        self.v, self.v_dot = (self._a11 * self.v + self._a12 * self.v_dot + self._b1 * u_c,
                              self._a21 * self.v + self._a22 * self.v_dot + self._b2 * u_c)

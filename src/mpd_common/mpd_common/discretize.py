"""Exact zero-order-hold discretisation of the first-order systems the cores use.

For ẋ = a x + b u with u held over a sample of length T:

    x[k+1] = e^{aT} x[k] + Φ(a, T) b u[k],   Φ(a, T) = ∫₀ᵀ e^{aτ} dτ = (e^{aT} − 1)/a

(Φ(0, T) = T). Every filter coefficient of the estimator and the controller is computed from
the actual sample time through these functions; none is hard-coded.
"""

from __future__ import annotations

import math


def phi(a: float, T: float) -> float:
    """Φ(a, T) = (e^{aT} − 1)/a, the ZOH input integral of ẋ = a x + u (s)."""
    if abs(a * T) < 1e-9:
        return T
    return math.expm1(a * T) / a


class LowPass:
    """C(s) = c/(s + c) (c in rad/s) discretised exactly (ZOH) at sample time T (s).

    y[k+1] = α y[k] + (1 − α) u[k] with α = e^{−cT}.
    """

    __slots__ = ("c", "T", "alpha")

    def __init__(self, c: float, T: float) -> None:
        if not (c > 0.0 and math.isfinite(c)):
            raise ValueError(f"low-pass bandwidth c must be positive and finite, got {c}")
        if not (T > 0.0 and math.isfinite(T)):
            raise ValueError(f"sample time T must be positive and finite, got {T}")
        self.c = c
        self.T = T
        self.alpha = math.exp(-c * T)

    def step(self, y, u):
        """Return the next filter output given the current output y and held input u."""
        return self.alpha * y + (1.0 - self.alpha) * u


def zoh(a, b, T: float):
    """(A_d, B_d) of ẋ = A x + B u with u held over T (s): A_d = e^{AT}, B_d = ∫₀ᵀ e^{Aτ} dτ B.

    Computed from the augmented matrix exponential exp([[A, B], [0, 0]] T) (Van Loan), exact for
    any A, singular ones included. Example: A = [[0]], B = [[1]] gives A_d = 1, B_d = T.
    """
    import numpy as np
    from scipy.linalg import expm

    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.asarray(b, dtype=float).reshape(a.shape[0], -1)
    if not (T > 0.0 and math.isfinite(T)):
        raise ValueError(f"sample time T must be positive and finite, got {T}")
    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = expm(aug * T)
    return e[:n, :n], e[:n, n:]

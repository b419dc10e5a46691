"""The L1 norm of a stable SISO transfer function: ||G||_L1 = ∫₀^∞ |g(t)| dt.

g is the impulse response. It is evaluated on a uniform grid by exact state-space stepping
(x[k+1] = e^{A h} x[k], g = C x), integrated with the trapezoid rule over a horizon of 40
time constants of the slowest pole; the grid step resolves the fastest pole and oscillation.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg, signal


def l1_norm(num, den) -> float:
    """||num/den||_L1 for a stable, strictly proper transfer function (coefficients high first).

    Example: 1/(s + 2) has L1 norm 1/2; ω²/(s² + 2ζωs + ω²) with ζ < 1 has
    coth(πζ / (2 sqrt(1 − ζ²))).
    """
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if len(num) >= len(den):
        raise ValueError("l1_norm needs a strictly proper transfer function "
                         f"(numerator degree {len(num) - 1}, denominator {len(den) - 1})")
    poles = np.roots(den)
    if np.any(poles.real >= 0.0):
        raise ValueError(f"transfer function is not stable: poles {poles}")
    slowest = float(np.min(-poles.real))
    fastest = float(np.max(np.abs(poles)))
    horizon = 40.0 / slowest
    h = min(horizon / 2e5, 0.02 / fastest)
    n = int(np.ceil(horizon / h)) + 1
    a, b, c, _ = signal.tf2ss(num, den)
    ad = linalg.expm(a * h)
    block = 1000
    rows = np.empty((block, len(den) - 1))  # rows[j] = C e^{A h j}
    rows[0] = c[0]
    for j in range(1, block):
        rows[j] = rows[j - 1] @ ad
    jump = np.linalg.matrix_power(ad, block)
    x = b[:, 0].copy()
    chunks = []
    for _ in range(-(-n // block)):
        chunks.append(rows @ x)
        x = jump @ x
    g = np.concatenate(chunks)[:n]
    return float(np.trapezoid(np.abs(g), dx=h))

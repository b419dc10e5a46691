"""The L1 norm of a stable SISO transfer function: ||G||_L1 = ∫₀^∞ |g(t)| dt.

g is the impulse response. It is evaluated on a uniform grid by exact state-space stepping
(x[k+1] = e^{A h} x[k], g = C x), integrated with the trapezoid rule over a horizon of 40
time constants of the slowest pole; the grid step resolves the fastest pole and oscillation.
The sum runs block by block, so memory does not grow with the horizon; a pole so near the
imaginary axis that the grid would exceed MAX_SAMPLES points is refused (ValueError).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

#: most grid points an L1 norm may take (about 1 s of work): poles nearer the imaginary axis
#: are refused instead
MAX_SAMPLES = 20_000_000


def controllable_form(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of a strictly proper num/den in controllable canonical form (as
    scipy.signal.tf2ss gives it): A's first row is −den[1:]/den[0], B = e₁, C the numerator
    over den[0], right-aligned to the state's order."""
    n = len(den) - 1
    a = np.eye(n, k=-1)
    a[0] = -np.asarray(den[1:], dtype=float) / den[0]
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, n))
    c[0, n - len(num):] = np.asarray(num, dtype=float) / den[0]
    return a, b, c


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
    if n > MAX_SAMPLES:
        raise ValueError(f"transfer function too close to the stability boundary for its L1 "
                         f"norm: its slowest pole decays at {slowest:.3g} 1/s and its fastest "
                         f"is {fastest:.3g} rad/s, {n:.3g} samples needed (limit "
                         f"{MAX_SAMPLES:.0e})")
    a, b, c = controllable_form(num, den)
    ad = linalg.expm(a * h)
    block = 1000
    rows = np.empty((block, len(den) - 1))  # rows[j] = C e^{A h j}
    rows[0] = c[0]
    for j in range(1, block):
        rows[j] = rows[j - 1] @ ad
    jump = np.linalg.matrix_power(ad, block)
    x = b[:, 0].copy()
    first = abs(float(rows[0] @ x))  # |g(0)|
    total = 0.0  # sum of |g| over the grid, block by block (memory stays one block)
    for start in range(0, n, block):
        g = np.abs(rows[:min(block, n - start)] @ x)
        total += float(g.sum())
        x = jump @ x
    return (total - 0.5 * (first + float(g[-1]))) * h  # the trapezoid rule (n >= 2)

"""The projection operator of Pomet and Praly (1992) for box-bounded scalar estimates.

Continuous form (Hovakimyan and Cao, 2010, Definition B.3) for a scalar estimate θ kept in
[lo, hi] with centre c = (lo + hi)/2 and half width h = (hi − lo)/2:

    f(θ) = ((1 + ε)(θ − c)² − h²) / (ε h²)
    Proj(θ, y) = y (1 − f(θ))   if f(θ) > 0 and y (θ − c) > 0
               = y              otherwise

f is 0 on the inner boundary |θ − c| = h/sqrt(1 + ε) and 1 on the bound itself, so the update
fades out inside a boundary layer of relative width ε and turns inward beyond the bound.
"""

from __future__ import annotations

import numpy as np

from .batch import clip, is_batch


def proj(theta, y, lo: float, hi: float, eps: float = 0.1):
    """Return Proj(θ, y) for scalar or array θ, y (bounds scalar, lo < hi, 0 < ε < 1)."""
    c = 0.5 * (lo + hi)
    h = 0.5 * (hi - lo)
    d = theta - c
    f = ((1.0 + eps) * d * d - h * h) / (eps * h * h)
    if not is_batch(f, y):
        return y * (1.0 - f) if f > 0.0 and y * d > 0.0 else y
    return np.where((f > 0.0) & (y * d > 0.0), y * (1.0 - f), y)


def proj_step(theta, y, gain_dt: float, lo: float, hi: float, eps: float = 0.1):
    """One sampled update θ ← θ + Γ T Proj(θ, y), then clipped to [lo, hi].

    The continuous operator keeps θ in its bounds exactly; a finite step can overshoot the
    boundary layer, and the clip is the discrete-time guarantee of the same invariant.
    """
    return clip(theta + gain_dt * proj(theta, y, lo, hi, eps), lo, hi)

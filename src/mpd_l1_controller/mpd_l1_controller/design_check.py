"""The L1-norm condition (9) of the controller design: ||G(s)||_L1 · L < 1.

G(s) = (1 − C(s)) (s − a_m)⁻¹ and C(s) = kωF(s)D(s) / (1 + kωF(s)D(s)) with the actuator model
F(s) = wn²/d_F(s), d_F(s) = s² + 2ζ wn s + wn². With D(s) = 1/s, 1/(F D) = P(s) = s d_F(s)/wn²;
with the lead of :mod:`.lead` (lead_tau = τ > 0), P(s) = s (τs + 1)². Then C = kω/(P + kω) and
1 − C(s) = P(s)/(P(s) + kω).
ω is the plant's unknown input gain, so the condition is evaluated at every ω given (the
bounds of ω̂ and the nominal value). L is the bound Θ on |θ|. The condition is sufficient,
not necessary: a design that fails it is not necessarily unstable, and the report says so.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .l1_norm import l1_norm
from .params import L1Params


@dataclass(frozen=True)
class DesignPoint:
    """Condition (9) at one input gain ω (bar/s per unit opening)."""

    omega: float
    k_omega: float  #: loop gain kω of C(s) (1/s)
    c_stable: bool  #: C(s) is stable (s d_F(s) + kω wn² Hurwitz)
    c_norm: float  #: ||C||_L1 (NaN if unstable)
    g_norm: float  #: ||G||_L1 (s; NaN if unstable)
    L: float  #: bound L = Θ (1/s)

    @property
    def product(self) -> float:
        """||G||_L1 · L."""
        return self.g_norm * self.L

    @property
    def satisfied(self) -> bool:
        """Condition (9) holds at this ω."""
        return self.c_stable and self.product < 1.0


def condition_9(params: L1Params, omegas: Iterable[float], L: float | None = None
                ) -> list[DesignPoint]:
    """Evaluate (9) for each ω in ``omegas``; L defaults to Θ of the θ̂ projection bounds.

    The actuator model is the design's (``design_actuator_wn``, ``design_actuator_zeta``).
    """
    L = params.theta_bound if L is None else L
    wn, zeta = params.design_actuator_wn, params.design_actuator_zeta
    if params.lead_tau > 0.0:
        tau = params.lead_tau
        loop = np.polymul([1.0, 0.0], np.polymul([tau, 1.0], [tau, 1.0]))
    else:
        loop = np.polymul([1.0, 0.0], np.array([1.0, 2.0 * zeta * wn, wn ** 2]) / wn ** 2)
    points = []
    for omega in omegas:
        k_omega = params.k * omega
        c_den = np.polyadd(loop, [k_omega])
        stable = bool(np.all(np.roots(c_den).real < 0.0))
        if stable:
            try:
                c_norm = l1_norm([k_omega], c_den)
                g_norm = l1_norm(loop, np.polymul(c_den, [1.0, -params.a_m]))
            except ValueError:  # C(s) at the stability boundary: its norms are unbounded
                c_norm = g_norm = float("inf")
        else:
            c_norm = g_norm = float("nan")
        points.append(DesignPoint(float(omega), k_omega, stable, c_norm, g_norm, L))
    return points


def format_report(points: list[DesignPoint]) -> str:
    """A human-readable table of condition (9)."""
    lines = ["L1-norm condition (9): ||G||_L1 * L < 1  (sufficient, not necessary)",
             f"{'omega':>8} {'k*omega':>8} {'||C||':>7} {'||G||':>7} {'L':>6} "
             f"{'||G||*L':>8}  verdict"]
    for p in points:
        verdict = ("holds" if p.satisfied else
                   ("C(s) unstable" if not p.c_stable else "not met"))
        lines.append(f"{p.omega:8.3f} {p.k_omega:8.3f} {p.c_norm:7.3f} {p.g_norm:7.3f} "
                     f"{p.L:6.3f} {p.product:8.3f}  {verdict}")
    return "\n".join(lines)

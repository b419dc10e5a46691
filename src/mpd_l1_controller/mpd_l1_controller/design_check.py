"""The L1-norm condition (9) of the controller design: ||G(s)||_L1 · L < 1.

G(s) = (1 − C(s)) (s − a_m)⁻¹ and C(s) = kωF(s)D(s) / (1 + kωF(s)D(s)), where F(s) =
wn²/d_F(s), d_F(s) = s² + 2ζ wn s + wn², is the *plant's* actuator and D(s) the design's
filter: D(s) = 1/s, or with the lead of :mod:`.lead` (lead_tau = τ > 0) D(s) =
d̂_F(s)/(ŵn² s (τs + 1)²) built on the design's actuator model d̂_F. Writing F(s)D(s) =
N(s)/P(s), C = kωN/(P + kωN) and 1 − C(s) = P(s)/(P(s) + kωN(s)). When the design model is
the plant's actuator the lead cancels it and F D = 1/(s (τs + 1)²); when it is not, nothing
cancels and the condition is evaluated on the loop the plant really has.
ω is the plant's unknown input gain, so the condition is evaluated at every ω given (the
bounds of ω̂ and the nominal value). L is the bound Θ on |θ|. The condition is sufficient,
not necessary: a design that fails it is not necessarily unstable, and the report says so.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from .designs import DESIGN_KEYS, DESIGNS, NINE_HOLDS, NINE_NOT_REQUIRED
from .l1_norm import l1_norm
from .params import L1Params


@dataclass(frozen=True)
class DesignPoint:
    """Condition (9) at one input gain ω (bar/s per unit opening)."""

    omega: float
    k_omega: float  #: loop gain kω of C(s) (1/s)
    c_stable: bool  #: C(s) is stable (P(s) + kω N(s) Hurwitz)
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


def loop_polynomials(params: L1Params, actuator: tuple[float, float] | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """F(s)D(s) = N(s)/P(s) for the plant actuator (wn, ζ) (default: the design's model)."""
    wn_d, zeta_d = params.design_actuator_wn, params.design_actuator_zeta
    wn, zeta = actuator if actuator is not None else (wn_d, zeta_d)
    d_f = np.array([1.0, 2.0 * zeta * wn, wn ** 2])
    if params.lead_tau > 0.0:
        tau = params.lead_tau
        num = wn ** 2 * np.array([1.0, 2.0 * zeta_d * wn_d, wn_d ** 2])
        den = wn_d ** 2 * np.polymul(np.polymul([1.0, 0.0], d_f),
                                     np.polymul([tau, 1.0], [tau, 1.0]))
    else:
        num, den = np.array([wn ** 2]), np.polymul([1.0, 0.0], d_f)
    return num, den


def condition_9(params: L1Params, omegas: Iterable[float], L: float | None = None,
                actuator: tuple[float, float] | None = None) -> list[DesignPoint]:
    """Evaluate (9) for each ω in ``omegas``; L defaults to Θ of the θ̂ projection bounds.

    ``actuator`` is the plant's F(s) as (wn (rad/s), ζ); by default the design's model
    (``design_actuator_wn``, ``design_actuator_zeta``), that is, a plant matching it.
    """
    L = params.theta_bound if L is None else L
    num, loop = loop_polynomials(params, actuator)
    points = []
    for omega in omegas:
        k_omega = params.k * omega
        c_den = np.polyadd(loop, k_omega * num)
        stable = bool(np.all(np.roots(c_den).real < 0.0))
        if stable:
            try:
                c_norm = l1_norm(k_omega * num, c_den)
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


def startup_report(values: Mapping[str, object], points: list[DesignPoint]) -> str:
    """What the controller logs at its start about condition (9), as ``mpd-l1-check`` says
    it: the design, whether it requires (9) and whether the check over the plant envelope
    (L = max |θ| of the plant) holds for it, then ``points`` (at ω̂'s projection bounds and
    ω_0, L = Θ: :meth:`ControllerRuntime.design_check`, mpd-l1-check's first table)."""
    name = str(values["design"])
    design = DESIGNS[name]
    changed = [k for k in DESIGN_KEYS if values[k] != design.values[k]]
    head = f"condition (9), design {name}: "
    if changed:
        verb = "differs" if len(changed) == 1 else "differ"
        head += (f"{', '.join(changed)} {verb} from the design's values, so the design's "
                 "verdict does not apply; `mpd-l1-check --params FILE` checks these values "
                 "over the plant envelope (L = max |theta| of the plant)")
    elif design.condition_9 == NINE_NOT_REQUIRED:
        head += ("the design does not require (9) (it rests on its margins and the simulated "
                 "envelope: tests and Monte Carlo), and mpd-l1-check's check over the plant "
                 "envelope (L = max |theta| of the plant) does not hold for it")
    elif design.condition_9 == NINE_HOLDS:
        head += ("the design requires (9), and mpd-l1-check's check over the plant envelope "
                 "(L = max |theta| of the plant) holds, at the well's and the Monte Carlo's "
                 "actuator damping")
    else:
        head += ("the design requires (9); mpd-l1-check's check over the plant envelope "
                 "(L = max |theta| of the plant) holds with the well's actuator, not at every "
                 "actuator damping of the Monte Carlo")
    L = points[0].L if points else float("nan")
    rows = (f"the rows below take L = Theta = {L:g}, the bound of theta_hat's projection set "
            "(Theorem 3's L), at omega_hat's projection bounds and omega_0; they are not the "
            "envelope check")
    return f"{head}\n{rows}\n{format_report(points)}"

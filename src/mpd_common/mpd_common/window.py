"""The operating window of the well: between the pore and the fracture pressure (bar).

Below the pore pressure the formation flows into the well (a kick); above the fracture
pressure the well fractures and mud is lost. The controller keeps its set-point inside the
window shrunk by a margin, and the rig raises alarms when p_bit or p̄_bit leaves the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class OperatingWindow:
    """Pore and fracture pressure (bar) and the set-point margin inside them (bar)."""

    p_pore: float
    p_frac: float
    margin: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.p_pore) and math.isfinite(self.p_frac)):
            raise ValueError("p_pore and p_frac must be finite")
        if self.p_frac - self.p_pore <= 2.0 * self.margin:
            raise ValueError(f"the window [p_pore + margin, p_frac - margin] = "
                             f"[{self.p_pore + self.margin:g}, {self.p_frac - self.margin:g}] "
                             "bar is empty")

    def clamp(self, r: float) -> float:
        """The set-point r (bar) clamped into [p_pore + margin, p_frac - margin]."""
        return min(max(r, self.p_pore + self.margin), self.p_frac - self.margin)

    def violation(self, p: float) -> str:
        """"below_pore" or "above_frac" when p (bar) is outside the window, else ""."""
        if p < self.p_pore:
            return "below_pore"
        if p > self.p_frac:
            return "above_frac"
        return ""

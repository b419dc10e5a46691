"""The plant's alarms: the true p_bit outside the operating window, top-side dropout.

Raised and cleared on change only (``mpd/alarms``), so a recording shows when each began
and ended.
"""

from __future__ import annotations

from mpd_common.health import Alarms
from mpd_common.ros.health import NodeHealth

from .runtime import PlantRuntime, PlantSample


class PlantAlarms:
    """Checks every plant sample against [p_pore, p_frac] and the top-side dropout."""

    def __init__(self, health: NodeHealth, runtime: PlantRuntime) -> None:
        self.health = health
        self.runtime = runtime

    def check(self, s: PlantSample) -> None:
        """Raise or clear the alarms for sample ``s``."""
        p = self.runtime.params
        active = self.health.alarms.active
        for code, out, limit in (("p_bit_below_pore", s.p_bit < p["p_pore"], p["p_pore"]),
                                 ("p_bit_above_frac", s.p_bit > p["p_frac"], p["p_frac"])):
            if out != (code in active):
                self.health.alarm(code, out, f"p_bit = {s.p_bit:.2f} bar, limit {limit:g} bar",
                                  Alarms.ERROR, s.p_bit, float(limit), s.t)
        lost = self.runtime.topside_lost
        if lost != ("topside_dropout" in active):
            self.health.alarm("topside_dropout", lost, "fault injection: top-side "
                              "measurements are not published", Alarms.WARN, t=s.t)

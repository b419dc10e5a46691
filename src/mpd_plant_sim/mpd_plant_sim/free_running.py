"""Free-running time: the plant runs ``time_scale`` times faster than the wall clock.

Commands are applied when they arrive (between frames, when the plant lets its executor
run). Without a valid command for ``command_timeout`` s of wall time (a cut link, a dead
controller) the plant keeps the last one, as a PLC's watchdog would, and raises
``command_stale`` until commands come back. When the plant falls far behind (more than 200
samples) it re-anchors its clock instead of bursting forever; the rig status reports the
real-time factor achieved.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from mpd_common.health import Alarms
from mpd_common.ros.main import shutdown_requested
from mpd_common.schedule import TIME_EPS

from .frames import FrameEnd

if TYPE_CHECKING:
    from .node import PlantNode

_MAX_BURST = 200  # samples integrated without waiting before the clock is re-anchored


class FreeRunningDriver:
    """Advances the plant to where the scaled wall clock says it should be."""

    def __init__(self, node: PlantNode) -> None:
        self.node = node
        self._wall0 = self._sim0 = 0.0
        self._last_command_wall = 0.0

    def commanded(self, t: float) -> None:
        """A valid command arrived (sim time ``t`` of the plant): feed the watchdog."""
        self._last_command_wall = time.monotonic()
        if "command_stale" in self.node.health.alarms.active:
            self.node.health.alarm("command_stale", False, t=t)

    def _watchdog(self) -> None:
        """Raise ``command_stale`` once no command has come for ``command_timeout`` s."""
        timeout = float(self.node.cfg["command_timeout"])
        age = time.monotonic() - self._last_command_wall
        if age > timeout and "command_stale" not in self.node.health.alarms.active:
            rt = self.node.runtime
            self.node.health.alarm(
                "command_stale", True, f"no choke command for {age:.2f} s (wall): holding "
                f"the last opening {rt.plant.u_c:.4f}", Alarms.ERROR, age, timeout, t=rt.t)

    def anchor(self) -> None:
        """Start the scaled clock (and the watchdog) from now and the plant's sim time."""
        self._wall0, self._sim0 = time.monotonic(), self.node.runtime.t
        self._last_command_wall = self._wall0

    def run(self, executor) -> None:
        """Integrate the samples that are due, then wait (at most 50 ms) for the next one."""
        node, rt = self.node, self.node.runtime
        dt = rt.plant.dt
        scale = float(node.cfg["time_scale"])
        now = time.monotonic()
        target = self._sim0 + scale * (now - self._wall0)
        burst = 0
        while rt.t + dt <= target + TIME_EPS and burst < _MAX_BURST and not shutdown_requested():
            if node.pause_due():
                node.frames.publish()
                return
            node.finish_if_done()
            _, end = node.take_sample()
            rt.end_step()
            burst += 1
            if end is not FrameEnd.OPEN:
                executor.spin_once(timeout_sec=0.0)
        if burst >= _MAX_BURST:  # far behind: re-anchor instead of bursting forever
            self._wall0, self._sim0 = now, rt.t
        wait = (rt.t + dt - target) / scale
        executor.spin_once(timeout_sec=max(0.0, min(wait, 0.05)))
        self._watchdog()

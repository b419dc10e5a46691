"""Lock-step flow control: hold simulated time while an observer falls too far behind.

A lock-step run goes as fast as the estimator and controller allow; the monitor and the
recorder are not in the loop and, on a loaded machine, can fall behind by more than their
deep queues hold (then samples would be lost). They report their progress
(``ObserverProgress``); the plant waits before step k while an observer that reported in the
last ``silence`` wall seconds (the plant's ``observer_silence``) is more than ``max_lag`` steps
behind. One that stops reporting (killed) is forgotten after ``silence`` seconds, with a
warning, so it cannot stall the rig.
"""

from __future__ import annotations

import time

from mpd_common.ros import topics
from mpd_interfaces.msg import ObserverProgress
from rclpy.node import Node


class ObserverPacer:
    """Tracks observer progress reports; says which observer, if any, the plant must await."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self._seen: dict[str, tuple[int, float]] = {}  # node -> (step, wall time of report)
        node.create_subscription(ObserverProgress, topics.PROGRESS.name, self._on_progress,
                                 topics.PROGRESS.qos)

    def _on_progress(self, msg: ObserverProgress) -> None:
        if msg.node not in self._seen:
            self.node.get_logger().info(f"observer {msg.node!r} reports progress "
                                        f"(step {msg.step})")
        self._seen[msg.node] = (msg.step, time.monotonic())

    def lagging(self, step: int, max_lag: int, silence: float) -> str | None:
        """The name of an observer more than ``max_lag`` steps behind ``step`` that reported
        within the last ``silence`` s (wall), if any; one silent for longer is forgotten."""
        if not self._seen:
            return None
        now = time.monotonic()
        for name, (seen, wall) in list(self._seen.items()):
            if step - seen <= max_lag:
                continue
            if now - wall > silence:
                del self._seen[name]
                self.node.get_logger().warning(
                    f"observer {name!r} silent for {now - wall:.0f} s at step {seen}; "
                    "no longer waiting for it")
                continue
            return name
        return None

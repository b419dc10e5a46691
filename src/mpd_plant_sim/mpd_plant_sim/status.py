"""The plant's rig status (``mpd/rig_status``): time mode, sim time, achieved real-time factor.

Published once a wall second (and on start and end); the real-time factor is measured over
the last wall second. A free-running plant that cannot keep its ``time_scale`` says so.
"""

from __future__ import annotations

import time

from mpd_common.ros import topics
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import RigStatus
from rclpy.node import Node


class StatusReporter:
    """Publishes RigStatus and measures the real-time factor."""

    def __init__(self, node: Node, time_mode: str) -> None:
        self.node = node
        self.time_mode = time_mode
        self.pub = node.create_publisher(RigStatus, topics.RIG_STATUS.name,
                                         topics.RIG_STATUS.qos)
        self.rtf = 0.0
        self._wall = 0.0
        self._window = (time.monotonic(), 0.0)

    def restart(self, sim_time: float) -> None:
        """Measure the real-time factor from now on (time starts, or the scale changed)."""
        self._window = (time.monotonic(), sim_time)

    def publish(self, step: int, sim_time: float, running: bool, paused: bool,
                time_scale: float, force: bool = False) -> None:
        """Publish the status if a wall second has passed (or ``force``).

        ``time_scale`` is 0 in lock-step (as fast as the nodes go).
        """
        now = time.monotonic()
        if not force and now - self._wall < 1.0:
            return
        w0, s0 = self._window
        full_window = now - w0 >= 0.9
        if full_window:  # the real-time factor over the last wall second
            self.rtf = (sim_time - s0) / (now - w0)
            self._window = (now, sim_time)
        self._wall = now
        msg = RigStatus()
        msg.header.stamp = to_time_msg(sim_time)
        msg.step = step
        msg.sim_time = sim_time
        msg.real_time_factor = self.rtf
        msg.time_scale = time_scale
        msg.time_mode = self.time_mode
        msg.running = running
        msg.paused = paused
        self.pub.publish(msg)
        if (time_scale > 0.0 and running and full_window and not paused and step > 0
                and self.rtf < 0.9 * time_scale):
            self.node.get_logger().warning(
                f"cannot keep time_scale {time_scale:g}: achieved {self.rtf:.1f}x",
                throttle_duration_sec=10.0)

"""Start-up gate of an observer (monitor, recorder): subscribe to the top-side stream last.

The plant starts time once its top-side topic has a subscriber per awaited node. An observer
that subscribes to the top-side stream only after its other subscriptions are matched to
every publisher the graph shows (and the rig's publishers exist) therefore cannot miss the
first samples of a volatile topic such as the controller state.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.subscription import Subscription

#: topics whose publishers must exist and be matched before the gate opens.
REQUIRED = ("/mpd/truth", "/mpd/estimate", "/mpd/choke_command", "/mpd/controller_state",
            "/mpd/rig_status", "/clock")


class TopsideGate:
    """Calls ``open_gate()`` once ``subscriptions`` are matched (or after ``timeout`` s)."""

    def __init__(self, node: Node, subscriptions: Mapping[str, Subscription],
                 open_gate: Callable[[], None], timeout: float = 30.0) -> None:
        self.node = node
        self.subs = {n: s for n, s in subscriptions.items() if n in REQUIRED}
        self.open_gate = open_gate
        self.deadline = time.monotonic() + timeout
        self.timer = node.create_timer(0.05, self._check,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _matched(self) -> bool:
        for name, sub in self.subs.items():
            in_graph = self.node.count_publishers(name)
            if in_graph == 0 or sub.get_publisher_count() < in_graph:
                return False
        return True

    def _check(self) -> None:
        late = time.monotonic() > self.deadline
        if not (self._matched() or late):
            return
        if late:
            self.node.get_logger().warning("not all rig publishers matched in time; "
                                           "subscribing to the top-side stream anyway")
        self.timer.cancel()
        self.node.destroy_timer(self.timer)
        self.open_gate()

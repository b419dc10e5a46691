"""Observers (monitor, recorder): start-up gate, and progress reports for lock-step pacing.

Start-up: subscribe to the top-side stream last.

The plant starts time once its top-side topic has a subscriber per awaited node. An observer
that subscribes to the top-side stream only after its other subscriptions are matched to
every publisher the graph shows (and the rig's publishers exist) therefore cannot miss the
first samples of a volatile topic such as the controller state.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

from mpd_common.ros import topics
from mpd_interfaces.msg import ObserverProgress
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.subscription import Subscription

#: topics whose publishers must exist and be matched before the gate opens (names as the
#: nodes create them: a namespace and remappings apply, see :class:`TopsideGate`)
REQUIRED = tuple(t.name for t in (topics.TRUTH, topics.ESTIMATE, topics.COMMAND,
                                  topics.CONTROLLER_STATE, topics.RIG_STATUS, topics.CLOCK))
#: the observers' option for a controller that publishes no ControllerState (one of your own)
NO_STATE_OPTION = "--no-controller-state"


def required(controller_state: bool = True) -> tuple[str, ...]:
    """The topics the gate waits for; without the controller state if the controller
    publishes none."""
    return REQUIRED if controller_state else tuple(
        t for t in REQUIRED if t != topics.CONTROLLER_STATE.name)


#: wall time the match must hold before the gate opens: this node's readers see a writer
#: before that writer has matched them (discovery is not symmetric)
_SETTLE = 0.5


class TopsideGate:
    """Calls ``open_gate()`` once those of ``subscriptions`` (by resolved topic name) that are
    ``awaited`` are matched, or after ``timeout`` s. ``awaited`` names are resolved by the
    node, so a rig under a namespace (``__ns``, ``/clock`` remapped) waits for its own
    topics."""

    def __init__(self, node: Node, subscriptions: Mapping[str, Subscription],
                 open_gate: Callable[[], None], timeout: float = 30.0,
                 awaited: Sequence[str] = REQUIRED) -> None:
        self.node = node
        wanted = {node.resolve_topic_name(n) for n in awaited}
        self.subs = {n: s for n, s in subscriptions.items() if n in wanted}
        if not self.subs:
            node.get_logger().warning(f"none of the awaited topics {sorted(wanted)} is among "
                                      f"this node's subscriptions: the gate waits for nothing")
        self.open_gate = open_gate
        self.deadline = time.monotonic() + timeout
        self._matched_at: float | None = None
        self.timer = node.create_timer(0.05, self._check,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _matched(self) -> bool:
        for name, sub in self.subs.items():
            in_graph = self.node.count_publishers(name)
            if in_graph == 0 or sub.get_publisher_count() < in_graph:
                return False
        return True

    def _check(self) -> None:
        now = time.monotonic()
        late = now > self.deadline
        if not late:
            if not self._matched():
                self._matched_at = None
                return
            if self._matched_at is None:
                self._matched_at = now
            if now - self._matched_at < _SETTLE:
                return
        if late:
            self.node.get_logger().warning("not all rig publishers matched in time; "
                                           "subscribing to the top-side stream anyway")
        self.timer.cancel()
        self.node.destroy_timer(self.timer)
        self.open_gate()


class ProgressReporter:
    """Tells the plant how far this observer has got (``ObserverProgress``).

    Reported from the top-side callback every ``every`` steps or ``period`` wall seconds, so
    the lock-step plant can hold time while this observer lags (see the plant's
    ``observer_max_lag``).
    """

    def __init__(self, node: Node, every: int = 100, period: float = 0.2) -> None:
        self.pub = node.create_publisher(ObserverProgress, topics.PROGRESS.name,
                                         topics.PROGRESS.qos)
        self.msg = ObserverProgress(node=node.get_name())
        self.every = every
        self.period = period
        self._next_step = 0
        self._next_wall = 0.0

    def saw(self, step: int, stamp, received: int) -> None:
        """A top-side sample of ``step`` (stamped ``stamp``) was taken; report if due."""
        now = time.monotonic()
        if step < self._next_step and now < self._next_wall:
            return
        self.msg.header.stamp = stamp
        self.msg.step = step
        self.msg.received = received
        self.pub.publish(self.msg)
        self._next_step = step + self.every
        self._next_wall = now + self.period

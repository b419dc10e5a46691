"""Observers (monitor, recorder): start-up gate, and progress reports for lock-step pacing.

Start-up: subscribe to the top-side stream last.

The plant starts time once its top-side topic has a subscriber per awaited node. An observer
that subscribes to the top-side stream only after its other subscriptions are matched to
every publisher the graph shows (and the rig's publishers exist) misses none of the first
samples of a volatile topic, as long as each publisher has matched it as well. Discovery is
not symmetric: over a lossy link a writer may learn of the observer's reader seconds after
the reader learnt of the writer (a monitor lost the first 11 estimate frames so). The
streams of :data:`AS_OFFERED` (truth, estimate, command, controller state) therefore keep a
history (TRANSIENT_LOCAL) that a late match still delivers, and the gate subscribes to them
once their publishers are in the graph, with the durability they offer: with history from
the rig's nodes, without it from an estimator or controller of your own that publishes
volatile (a transient-local reader would not match it). A history is taken only while the
rig's status says its time has not started (step 0, not running), or when no status has come
within :data:`_STATUS_WAIT` of the publishers appearing (a replay that waits for its
subscribers publishes none before): an observer that joins a running rig subscribes to them
volatile, as to the top side, and gets no rows of old frames or old commands.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

from mpd_common.ros import topics
from mpd_interfaces.msg import ObserverProgress, RigStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.subscription import Subscription

#: topics whose publishers must exist and be matched before the gate opens (names as the
#: nodes create them: a namespace and remappings apply, see :class:`TopsideGate`)
REQUIRED = tuple(t.name for t in (topics.TRUTH, topics.ESTIMATE, topics.COMMAND,
                                  topics.CONTROLLER_STATE, topics.RIG_STATUS, topics.CLOCK))
#: topics an observer subscribes to with the durability their publishers offer (see above)
AS_OFFERED = (topics.TRUTH, topics.ESTIMATE, topics.COMMAND, topics.CONTROLLER_STATE)
#: wall time (s) to wait for the rig's status (latched, sent every wall second) once an
#: offered topic's publishers are in the graph, before taking its history without one
_STATUS_WAIT = 2.0
#: the observers' option for a controller that publishes no ControllerState (one of your own)
NO_STATE_OPTION = "--no-controller-state"


def required(controller_state: bool = True) -> tuple[str, ...]:
    """The topics the gate waits for; without the controller state if the controller
    publishes none."""
    return REQUIRED if controller_state else tuple(
        t for t in REQUIRED if t != topics.CONTROLLER_STATE.name)


def offered_qos(node: Node, topic: topics.Topic) -> QoSProfile | None:
    """The profile to subscribe to ``topic`` (one of :data:`AS_OFFERED`, whose own profile
    keeps a history) with: its own if every publisher the graph shows offers that history,
    else :attr:`~mpd_common.ros.topics.Topic.live_qos`; None while there is no publisher."""
    name = node.resolve_topic_name(topic.name)
    offered = [info.qos_profile.durability for info in node.get_publishers_info_by_topic(name)]
    if not offered:
        return None
    history = all(d == DurabilityPolicy.TRANSIENT_LOCAL for d in offered)
    return topic.qos if history else topic.live_qos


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
                 awaited: Sequence[str] = REQUIRED,
                 as_offered: Mapping[str, Callable[[QoSProfile], Subscription]] | None = None,
                 ) -> None:
        """``as_offered`` maps a resolved topic name of :data:`AS_OFFERED` to a function that
        subscribes to it with a given profile; the gate calls it once the topic's publishers
        are in the graph (:func:`offered_qos`), or volatile when it opens without them."""
        self.node = node
        wanted = {node.resolve_topic_name(n) for n in awaited}
        self.subs = {n: s for n, s in subscriptions.items() if n in wanted}
        spec = {node.resolve_topic_name(t.name): t for t in AS_OFFERED}
        self.pending = {n: (make, spec[n]) for n, make in (as_offered or {}).items()}
        self.awaited_pending = wanted & set(self.pending)
        if not self.subs and not self.awaited_pending:
            node.get_logger().warning(f"none of the awaited topics {sorted(wanted)} is among "
                                      f"this node's subscriptions: the gate waits for nothing")
        self.open_gate = open_gate
        self.deadline = time.monotonic() + timeout
        self._matched_at: float | None = None
        self.started: bool | None = None  #: has the rig's time started (None: no status yet)
        self._offered_since: float | None = None  # when an offered topic's publishers appeared
        self._status_sub = node.create_subscription(RigStatus, topics.RIG_STATUS.name,
                                                    self._on_status, topics.RIG_STATUS.qos)
        self.timer = node.create_timer(0.05, self._check,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_status(self, m: RigStatus) -> None:
        self.started = m.step > 0 or m.running

    def _subscribe_offered(self) -> None:
        """Subscribe to the pending topics whose publishers are now in the graph (with a
        history only if the rig's time has not started, see the module's docstring)."""
        for name, (make, topic) in list(self.pending.items()):
            profile = offered_qos(self.node, topic)
            if profile is None:
                continue
            if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
                now = time.monotonic()
                self._offered_since = self._offered_since or now
                if self.started is None and now - self._offered_since < _STATUS_WAIT:
                    continue
                if self.started:
                    profile = topic.live_qos
            sub = make(profile)
            del self.pending[name]
            if name in self.awaited_pending:
                self.subs[name] = sub

    def _matched(self) -> bool:
        if any(n in self.pending for n in self.awaited_pending):
            return False
        for name, sub in self.subs.items():
            in_graph = self.node.count_publishers(name)
            if in_graph == 0 or sub.get_publisher_count() < in_graph:
                return False
        return True

    def _check(self) -> None:
        now = time.monotonic()
        late = now > self.deadline
        self._subscribe_offered()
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
        self.node.destroy_subscription(self._status_sub)
        # no publisher (or no status) yet: volatile matches any
        for make, topic in self.pending.values():
            make(topic.live_qos)
        self.pending.clear()
        self.open_gate()


class ProgressReporter:
    """Tells the plant how far this observer has got (``ObserverProgress``).

    Reported from the top-side callback every ``every`` steps or ``period`` wall seconds, so
    the lock-step plant can hold time while this observer lags (see the plant's
    ``observer_max_lag``, default 2000 steps: a report at most 500 steps old keeps it
    conservative) and knows it is alive (it forgets one silent for 10 s). Each report wakes
    the plant: at x1, 1 a second instead of the 5 of a 0.2 s period.
    """

    def __init__(self, node: Node, every: int = 500, period: float = 1.0) -> None:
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

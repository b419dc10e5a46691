"""The replay's publishers, renewed at each loop so that a history holds one loop only.

A topic that keeps a history (TRANSIENT_LOCAL: truth, estimate, command, state, status,
alarms, applied changes) hands a subscriber that joins late what was published before it.
Replayed in a loop, that would be the end of earlier loops before the current one. At each
loop's end :meth:`LoopPublishers.renew` gives those topics new publishers:

- the next loop starts once every new publisher has matched as many subscribers as its old
  one had (at most ``rematch_wait`` s), so a subscriber without history loses nothing;
- an old publisher nobody subscribes to goes at once; one with subscribers stays until they
  have acknowledged what it sent (the writer's heartbeat: about 3 s here) or ``retire_after``
  s, one per topic. A newer one first waits for the older's acknowledgement (at most until
  the older's ``retire_after`` is over): destroyed earlier, the older would take what it had
  not yet delivered with it, so loops faster than the acknowledgements (``--rate 0``) slow
  down to them instead of losing messages. A subscriber that joins in that window may still
  be handed the old history.
"""

from __future__ import annotations

import time

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile


class LoopPublishers:
    """One publisher per replayed topic of ``node``, renewed at each loop."""

    def __init__(self, node: Node, rematch_wait: float = 2.0, retire_after: float = 5.0
                 ) -> None:
        self.node = node
        self.rematch_wait = rematch_wait  # s wall
        self.retire_after = retire_after  # s wall
        self.by_topic: dict[str, Publisher] = {}
        self._kinds: dict[str, tuple[type, str, QoSProfile]] = {}
        self._retiring: dict[str, tuple[Publisher, float]] = {}  # topic -> (old, deadline)
        self._awaited: dict[str, int] = {}  # topic -> subscribers its new publisher awaits
        self._await_until = 0.0

    def add(self, topic: str, kind: type, name: str, qos: QoSProfile) -> None:
        """A publisher of ``kind`` for the bag's ``topic``, published as ``name``."""
        if topic not in self._kinds:
            self._kinds[topic] = (kind, name, qos)
            self.by_topic[topic] = self.node.create_publisher(kind, name, qos)

    def renew(self) -> None:
        """New publishers for the topics with a history (at a loop's end)."""
        for topic, (kind, name, qos) in self._kinds.items():
            if qos.durability != DurabilityPolicy.TRANSIENT_LOCAL:
                continue
            old = self.by_topic[topic]
            subscribers = old.get_subscription_count()
            if subscribers == 0:
                self.node.destroy_publisher(old)
            else:
                if topic in self._retiring:
                    older, deadline = self._retiring.pop(topic)
                    older.wait_for_all_acked(
                        Duration(seconds=max(0.0, deadline - time.monotonic())))
                    self.node.destroy_publisher(older)
                self._retiring[topic] = (old, time.monotonic() + self.retire_after)
                self._awaited[topic] = subscribers
            self.by_topic[topic] = self.node.create_publisher(kind, name, qos)
        self._await_until = time.monotonic() + self.rematch_wait

    def matched(self) -> bool:
        """True once the new publishers have their old ones' subscribers (or the wait is
        over, with a warning)."""
        self._awaited = {t: n for t, n in self._awaited.items()
                         if self.by_topic[t].get_subscription_count() < n}
        if self._awaited and time.monotonic() > self._await_until:
            self.node.get_logger().warning(
                f"the next loop starts before every subscriber has matched the new publishers "
                f"of {sorted(self._awaited)} (waited {self.rematch_wait:g} s)")
            self._awaited.clear()
        return not self._awaited

    def retire(self) -> None:
        """Destroy the old publishers whose messages are acknowledged (or that waited long
        enough)."""
        now = time.monotonic()
        for topic, (old, deadline) in list(self._retiring.items()):
            if now > deadline or old.wait_for_all_acked(Duration(seconds=0)):
                self.node.destroy_publisher(old)
                del self._retiring[topic]

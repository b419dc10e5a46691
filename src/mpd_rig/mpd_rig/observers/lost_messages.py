"""Messages that DDS reports lost to a reliable subscription of the recorder.

A reliable reader still loses messages when its writer no longer holds what it missed: the
reader's transport queue overflowed (it lagged or was suspended) and, by the time it asked
for a repair, the writer's history (depth 2000 frames on the rig's frame topics) had moved
on. DDS then sends a GAP and rmw reports the ``message_lost`` event. The recorder polls
those counts with its subscriptions' messages (``PolledSubscription.take_lost``), counts
them per topic, logs them, and names the totals when it closes, so a bag with holes says
so. Messages a reader's own queue drops (KEEP_LAST, when the node does not take them fast
enough) raise no such event in Fast DDS; the recorder's queues are as deep as the
writers' histories.
"""

from __future__ import annotations

from rclpy.node import Node


class LostMessages:
    """Per-topic counts of the messages DDS reported lost to a node's subscriptions."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.counts: dict[str, int] = {}

    def add(self, topic: str, n: int) -> None:
        """``n`` more messages reported lost on ``topic``: count them and log it."""
        if n <= 0:
            return
        self.counts[topic] = self.counts.get(topic, 0) + n
        self.node.get_logger().error(
            f"lost {n} messages on {topic} ({self.counts[topic]} so far): the publisher no "
            f"longer held them when this node asked for them", throttle_duration_sec=1.0)

    def summary(self) -> str:
        """"" if nothing was lost, else "LOST 12 messages on /mpd/estimate; ..."."""
        return "; ".join(f"LOST {n} messages on {topic}"
                         for topic, n in sorted(self.counts.items()))

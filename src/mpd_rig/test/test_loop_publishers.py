"""LoopPublishers on a fake node: an old publisher with subscribers is destroyed only once what
it sent is acknowledged (or its time is up), however fast the loops come."""

from __future__ import annotations

import pytest
from mpd_interfaces.msg import BottomholeTruthFrame
from mpd_rig.bags.loop_publishers import LoopPublishers
from rclpy.qos import DurabilityPolicy, QoSProfile


class FakePublisher:
    """Subscribers that acknowledge what was sent when the writer waits for them."""

    def __init__(self, subscribers: int) -> None:
        self.subscribers = subscribers
        self.acked = False
        self.waited: list[float] = []  # the timeouts waited with (s)

    def get_subscription_count(self) -> int:
        return self.subscribers

    def wait_for_all_acked(self, timeout) -> bool:
        self.waited.append(timeout.nanoseconds * 1e-9)
        self.acked = self.acked or timeout.nanoseconds > 0
        return self.acked


class FakeNode:
    """Creates FakePublishers; records what was destroyed and whether it was acknowledged."""

    def __init__(self, subscribers: int) -> None:
        self.subscribers = subscribers
        self.made: list[FakePublisher] = []
        self.destroyed: list[tuple[FakePublisher, bool]] = []

    def create_publisher(self, kind, name, qos) -> FakePublisher:
        self.made.append(FakePublisher(self.subscribers))
        return self.made[-1]

    def destroy_publisher(self, pub: FakePublisher) -> None:
        self.destroyed.append((pub, pub.acked))


def _outputs(subscribers: int) -> tuple[FakeNode, LoopPublishers]:
    node = FakeNode(subscribers)
    outputs = LoopPublishers(node, retire_after=5.0)
    outputs.add("/mpd/truth", BottomholeTruthFrame, "mpd/truth",
                QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    outputs.add("/mpd/topside", BottomholeTruthFrame, "mpd/topside", QoSProfile(depth=10))
    return node, outputs


def test_loops_faster_than_the_acknowledgements_wait_for_them_instead_of_losing_messages():
    node, outputs = _outputs(subscribers=1)
    for _ in range(3):  # three loop ends in a row, nothing acknowledged in between
        outputs.renew()
    assert len(node.made) == 1 + 1 + 3  # the volatile topic keeps its one publisher
    assert len(node.destroyed) == 2
    for pub, acked in node.destroyed:
        assert acked, "an old publisher destroyed before its subscribers acknowledged it"
        assert pub.waited and 4.0 < pub.waited[-1] <= 5.0  # waited for at most retire_after


def test_an_old_publisher_goes_at_once_without_subscribers_and_once_acknowledged_with_them():
    node, outputs = _outputs(subscribers=0)
    outputs.renew()
    assert [pub for pub, _ in node.destroyed] == [node.made[0]]
    assert outputs.matched()

    node, outputs = _outputs(subscribers=1)
    old = outputs.by_topic["/mpd/truth"]
    outputs.renew()
    outputs.retire()  # polled without waiting: nothing acknowledged yet
    assert node.destroyed == [] and old.waited == [0.0]
    old.acked = True
    outputs.retire()
    assert node.destroyed == [(old, True)]


@pytest.mark.parametrize("joined", [0, 1])
def test_the_next_loop_waits_until_the_new_publisher_has_the_old_subscribers(joined):
    node, outputs = _outputs(subscribers=1)
    outputs.renew()
    outputs.by_topic["/mpd/truth"].subscribers = joined
    assert outputs.matched() is bool(joined)

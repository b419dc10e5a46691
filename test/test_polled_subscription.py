"""PolledSubscription: a subscription the executor does not dispatch, whose messages come out
when the node asks, in order, each with the time it arrived."""

import time

from mpd_common.ros import topics
from mpd_common.ros.polled import PolledSubscription
from mpd_interfaces.msg import ChokeCommand
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message


def test_messages_wait_for_take_in_order_with_their_arrival_time(ros, spin_until):
    node, executor = ros
    sub = PolledSubscription(node, ChokeCommand, topics.COMMAND.name, topics.COMMAND.live_qos)
    pub = node.create_publisher(ChokeCommand, topics.COMMAND.name, topics.COMMAND.qos)
    try:
        spin_until(lambda: sub.get_publisher_count() == 1, "the publisher to match", 30.0)
        sent = []
        for step in range(5):
            sent.append(time.monotonic())
            pub.publish(ChokeCommand(step=step, u_c=0.1 * step))
            time.sleep(0.02)
        for _ in range(20):  # the executor does not take them: no callback, none lost
            executor.spin_once(timeout_sec=0.01)
        taken_at = time.monotonic()
        taken = list(sub.take())
        assert [m.step for m, _ in taken] == [0, 1, 2, 3, 4]
        assert [m.u_c for m, _ in taken] == [0.1 * k for k in range(5)]
        # each arrived when it was sent (not when it was taken, 0.3 s later); 5 ms for the
        # delivery on a loaded machine
        for (_, arrival), at in zip(taken, sent, strict=True):
            assert at - 1e-3 <= arrival <= at + 5e-3
        assert taken_at - taken[0][1] > 0.2
        assert list(sub.take()) == []
        # it is the node's subscription, as the stock tools show it
        infos = node.get_subscriptions_info_by_topic(topics.COMMAND.name)
        assert [i.node_name for i in infos] == [node.get_name()]
    finally:
        sub.destroy()
        node.destroy_publisher(pub)


def test_a_publisher_with_an_incompatible_qos_is_warned_about(ros, capfd):
    """As for any rclpy subscription: a reliable reader, a best-effort writer."""
    node, executor = ros
    sub = PolledSubscription(node, ChokeCommand, topics.COMMAND.name, topics.COMMAND.live_qos)
    pub = node.create_publisher(ChokeCommand, topics.COMMAND.name,
                                QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    try:
        deadline, err = time.monotonic() + 30.0, ""
        while "offering incompatible QoS" not in err:
            assert time.monotonic() < deadline, f"no warning; stderr: {err[-2000:]}"
            executor.spin_once(timeout_sec=0.05)
            err += capfd.readouterr().err
        assert "mpd/choke_command'" in err and "RELIABILITY" in err, err
        assert sub.get_publisher_count() == 0
        handlers = list(sub._events)
        assert handlers and all(h in node.waitables for h in handlers)
    finally:
        sub.destroy()
        node.destroy_publisher(pub)
    assert not any(h in node.waitables for h in handlers)  # destroyed with it


def test_raw_messages_come_as_their_cdr_bytes_and_lost_ones_reach_the_given_callback(
        ros, spin_until):
    # the recorder's subscriptions: the bytes to write to the bag, undecoded; its own
    # message_lost handler (rclpy's default would only log)
    node, executor = ros
    given = SubscriptionEventCallbacks(message_lost=lambda info: None)
    sub = PolledSubscription(node, ChokeCommand, topics.COMMAND.name, topics.COMMAND.live_qos,
                             raw=True, event_callbacks=given)
    pub = node.create_publisher(ChokeCommand, topics.COMMAND.name, topics.COMMAND.qos)
    try:
        spin_until(lambda: sub.get_publisher_count() == 1, "the publisher to match", 30.0)
        sent = [ChokeCommand(step=step, u_c=0.1 * step, law="l1") for step in range(3)]
        for m in sent:
            pub.publish(m)
        deadline = time.monotonic() + 10.0
        taken = []
        while len(taken) < 3 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
            taken += [data for data, _ in sub.take()]
        # the CDR of each (its padding bytes may differ from a serialization of our own)
        assert all(isinstance(data, bytes) for data in taken)
        assert [len(d) for d in taken] == [len(serialize_message(m)) for m in sent]
        assert [deserialize_message(d, ChokeCommand) for d in taken] == sent
        assert given.message_lost in [h.callback for h in sub._events]  # the given handler
    finally:
        sub.destroy()
        node.destroy_publisher(pub)

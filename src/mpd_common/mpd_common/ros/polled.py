"""A subscription that no executor dispatches: its messages are taken when the node asks,
each with the wall time it arrived.

A node that sleeps between its own deadlines (the free-running plant between frames) would
otherwise be woken by every message, and a wake-up costs CPU (cold caches after the sleep,
the executor's dispatch: 0.2-0.3 ms on this machine). With this subscription the message
waits in the middleware's queue until the node next wakes for its own reasons, and the
middleware's reception time (``MessageInfo.received_timestamp``) says when it came, so the
node can still act as if it had woken for it.

rclpy's ``Node.create_subscription`` registers every subscription with the node's executor,
and the EventsExecutor of this build fails (SystemError) on a callback that takes a
``MessageInfo``. This class therefore holds rclpy's subscription handle
(``rclpy_implementation.Subscription``, the object ``create_subscription`` wraps) without the
wrapper. The subscription belongs to the node (it
is listed under it by ``ros2 topic info -v``) and is destroyed with :meth:`destroy`, before the
node. Its middleware events get rclpy's default handlers, so a publisher offering an
incompatible QoS or type is warned about, as for any subscription (they are the node's
waitables: the executor wakes for those events only). With ``poll_lost`` the count of
messages the middleware reports lost (``message_lost``) is polled too (:meth:`take_lost`),
not dispatched: a burst of such reports needs no executor turn per report, and the count is
complete whenever it is taken.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from rclpy.event_handler import QoSSubscriptionEventType, SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.type_support import check_is_valid_msg_type


class PolledSubscription:
    """Subscription of ``node`` to ``topic`` whose messages :meth:`take` returns (with
    ``raw``: as their CDR bytes, undecoded)."""

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile,
                 raw: bool = False,
                 event_callbacks: SubscriptionEventCallbacks | None = None,
                 poll_lost: bool = False) -> None:
        """``event_callbacks``: for the middleware's events (default: rclpy's handlers; with
        ``poll_lost`` none for ``message_lost``, which :meth:`take_lost` takes)."""
        check_is_valid_msg_type(msg_type)  # also loads the type support
        self.msg_type = msg_type
        self.raw = raw
        self._node = node
        with node.handle:
            # the name as given: rcl resolves it and applies the remappings, as for rclpy's
            self._handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                               qos.get_c_qos_profile(), None)
        self._lost = None
        try:
            with self._handle:
                resolved = self._handle.get_topic_name()
                if poll_lost:
                    if event_callbacks is not None and event_callbacks.message_lost:
                        raise ValueError("message_lost is polled (poll_lost): no callback")
                    self._lost = _rclpy.EventHandle(
                        self._handle, QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST)
            self._events = (event_callbacks or SubscriptionEventCallbacks()
                            ).create_event_handlers(node.default_callback_group, self._handle,
                                                    resolved)
        except Exception:
            self._handle.destroy_when_not_in_use()
            raise
        for handler in self._events:
            node.add_waitable(handler)

    def take(self) -> Iterator[tuple[Any, float]]:
        """Every message queued so far, oldest first, each with its arrival (s, on the
        ``time.monotonic`` clock): the reception time the middleware stamped on it (system
        clock), or now if it stamped none."""
        while (taken := self._handle.take_message(self.msg_type, self.raw)) is not None:
            msg, info = taken
            received = int(info.get("received_timestamp") or 0)
            now = time.monotonic()
            age = (time.time_ns() - received) * 1e-9 if received > 0 else 0.0
            yield msg, now - min(max(age, 0.0), 1.0)  # a stepped system clock moves it ≤ 1 s

    def take_lost(self) -> int:
        """Messages the middleware reported lost since the last call (``poll_lost``)."""
        if self._lost is None:
            raise ValueError("this subscription does not poll its lost messages (poll_lost)")
        with self._lost:
            return self._lost.take_event().total_count_change

    def get_publisher_count(self) -> int:
        """Publishers matched to this subscription."""
        return self._handle.get_publisher_count()

    def destroy(self) -> None:
        """Destroy the subscription and its event handlers (before its node)."""
        for handler in self._events:
            self._node.remove_waitable(handler)
            handler.destroy()
        self._events = []
        if self._lost is not None:
            self._lost.destroy_when_not_in_use()
            self._lost = None
        self._handle.destroy_when_not_in_use()

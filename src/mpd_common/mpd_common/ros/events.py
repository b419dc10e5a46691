"""The event topic: parameter changes for a node, optionally scheduled for a sim time.

The plant alone takes the event topic: it refuses events addressed to a node that does not
exist and re-publishes every other one on the relayed-events topic (reliable,
transient-local), from which the estimator and the controller take theirs. So a publisher
that sends once, on its first match (the stock ``ros2 topic pub --once``), has matched the
one subscriber that serves them all. Each node hands its own events (``ScenarioEvent.node``)
to its :class:`~mpd_common.ros.parameters.RuntimeBridge`, which checks them against the
runtime at once and applies them at the first sample at or after ``stamp_apply`` (zero: the
next sample).
"""

from __future__ import annotations

import math

import yaml
from mpd_interfaces.msg import ScenarioEvent
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from .. import yamlio
from ..changes import AppliedChange
from ..scenario import NODES
from . import topics
from .parameters import RuntimeBridge
from .time import from_time_msg, to_time_msg


def _key(msg: ScenarioEvent) -> tuple:
    """What makes two deliveries the same event (the ramp time by its text: two copies of a
    NaN are the same event, though NaN != NaN)."""
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.stamp_apply.sec,
            msg.stamp_apply.nanosec, msg.node, msg.parameter, msg.value, repr(msg.ramp_time),
            msg.source, msg.note)


class EventListener:
    """The plant: subscribes to the event topic, relays the events and schedules its own;
    the other nodes: take theirs from the relay.

    The plant subscribes twice: a volatile subscription, which the stock ``ros2 topic pub``
    (volatile) matches, and a transient-local one, which delivers the recent history of a
    transient-local publisher (``mpd-event``) to a plant that starts late. A
    transient-local publisher matches both, so an event that arrives on one of them while an
    identical one from the other is still unpaired is the second copy and is dropped.

    A node subscribes to the relay with its history: an event relayed while the node's
    subscription was not matched yet still reaches it, and a node started again mid-run
    takes the run's recent events again (up to the topic's depth), each checked against its
    state and scheduled as any event.
    """

    def __init__(self, node: Node, bridge: RuntimeBridge, relay: bool = False) -> None:
        self.bridge = bridge
        self._relay = None
        if not relay:
            relayed = topics.RELAYED_EVENTS
            node.create_subscription(ScenarioEvent, relayed.name, self._on_event, relayed.qos)
            return
        self._relay = node.create_publisher(ScenarioEvent, topics.RELAYED_EVENTS.name,
                                            topics.RELAYED_EVENTS.qos)
        self._unpaired: dict[str, dict[tuple, int]] = {"volatile": {}, "latched": {}}
        events = topics.EVENTS
        for kind, qos in (("volatile", events.qos), ("latched", events.latched_qos)):
            # a volatile publisher cannot match the transient-local subscription, by design:
            # it reaches the volatile one, so rclpy's incompatible-QoS warning is not wanted
            quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _e: None) \
                if kind == "latched" else None
            node.create_subscription(ScenarioEvent, events.name,
                                     lambda msg, kind=kind: self._on_copy(kind, msg),
                                     qos, event_callbacks=quiet)

    def _on_copy(self, kind: str, msg: ScenarioEvent) -> None:
        other = self._unpaired["latched" if kind == "volatile" else "volatile"]
        key = _key(msg)
        if other.get(key):  # the copy of one already handled
            other[key] -= 1
            if not other[key]:
                del other[key]
            return
        mine = self._unpaired[kind]
        mine[key] = mine.get(key, 0) + 1
        while len(mine) > 10 * topics.EVENTS.depth:  # a volatile-only publisher never pairs
            del mine[next(iter(mine))]
        self._take(msg)

    def _take(self, msg: ScenarioEvent) -> None:
        """The plant: refuse an event for an unknown node, relay the others (stamped with the
        plant's sim time now) and schedule its own."""
        if msg.node not in NODES:
            self._refuse(msg, f"unknown node {msg.node!r}; expected one of {list(NODES)}")
            return
        relayed = ScenarioEvent(stamp_apply=msg.stamp_apply, node=msg.node,
                                parameter=msg.parameter, value=msg.value,
                                ramp_time=msg.ramp_time, source=msg.source, note=msg.note)
        relayed.header.stamp = to_time_msg(max(self.bridge.runtime.t, 0.0))
        self._relay.publish(relayed)
        self._on_event(msg)

    def _refuse(self, msg: ScenarioEvent, reason: str) -> None:
        rt = self.bridge.runtime
        self.bridge.report(AppliedChange.refused(rt.t, msg.node or "?", msg.parameter, None,
                                                 reason, msg.ramp_time, msg.source or "event"))

    def _on_event(self, msg: ScenarioEvent) -> None:
        if msg.node != self.bridge.runtime.node:
            return
        try:
            value = yamlio.load(msg.value) if msg.value.strip() else None
        except yaml.YAMLError as exc:
            self._refuse(msg, f"value {msg.value!r} is not a YAML scalar: {exc}")
            return
        if value is None or isinstance(value, dict | list):
            self._refuse(msg, f"value {msg.value!r} is not a scalar")
            return
        if not (math.isfinite(msg.ramp_time) and msg.ramp_time >= 0.0):
            self._refuse(msg, f"ramp_time must be finite and >= 0, got {msg.ramp_time}")
            return
        stamp = from_time_msg(msg.stamp_apply)
        self.bridge.receive_event(stamp if stamp > 0.0 else None, msg.parameter, value,
                                  msg.ramp_time, msg.source or "event")

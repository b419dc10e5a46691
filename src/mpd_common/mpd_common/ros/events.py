"""The event topic: parameter changes for a node, optionally scheduled for a sim time.

Each node takes the events addressed to it (``ScenarioEvent.node``) and hands them to its
:class:`~mpd_common.ros.parameters.RuntimeBridge`, which checks them against the runtime at
once and applies them at the first sample at or after ``stamp_apply`` (zero: the next
sample). The plant also refuses events addressed to a node that does not exist.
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
from .time import from_time_msg


def _key(msg: ScenarioEvent) -> tuple:
    """What makes two deliveries the same event (the ramp time by its text: two copies of a
    NaN are the same event, though NaN != NaN)."""
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.stamp_apply.sec,
            msg.stamp_apply.nanosec, msg.node, msg.parameter, msg.value, repr(msg.ramp_time),
            msg.source, msg.note)


class EventListener:
    """Subscribes to the event topic and schedules this node's events.

    Two subscriptions: a volatile one, which the stock ``ros2 topic pub`` (volatile) matches,
    and a transient-local one, which delivers the recent history of a transient-local
    publisher (``mpd-event``) to a node that starts late. A transient-local publisher
    matches both, so an event that arrives on one of them while an identical one from the
    other is still unpaired is the second copy and is dropped.
    """

    def __init__(self, node: Node, bridge: RuntimeBridge, check_nodes: bool = False) -> None:
        self.bridge = bridge
        self.check_nodes = check_nodes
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
        self._on_event(msg)

    def _refuse(self, msg: ScenarioEvent, reason: str) -> None:
        rt = self.bridge.runtime
        self.bridge.report(AppliedChange.refused(rt.t, msg.node or "?", msg.parameter, None,
                                                 reason, msg.ramp_time, msg.source or "event"))

    def _on_event(self, msg: ScenarioEvent) -> None:
        if msg.node != self.bridge.runtime.node:
            if self.check_nodes and msg.node not in NODES:
                self._refuse(msg, f"unknown node {msg.node!r}; expected one of {list(NODES)}")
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

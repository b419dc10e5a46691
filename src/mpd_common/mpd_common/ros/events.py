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
from rclpy.node import Node

from .. import yamlio
from ..changes import AppliedChange
from ..scenario import NODES
from . import topics
from .parameters import RuntimeBridge
from .time import from_time_msg


class EventListener:
    """Subscribes to the event topic and schedules this node's events."""

    def __init__(self, node: Node, bridge: RuntimeBridge, check_nodes: bool = False) -> None:
        self.bridge = bridge
        self.check_nodes = check_nodes
        node.create_subscription(ScenarioEvent, topics.EVENTS.name, self._on_event,
                                 topics.EVENTS.qos)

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

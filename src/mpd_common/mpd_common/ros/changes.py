"""Publishing and logging applied and refused parameter changes."""

from __future__ import annotations

import math
import time

import yaml
from mpd_interfaces.msg import AppliedChange as AppliedChangeMsg
from rclpy.node import Node

from ..changes import AppliedChange
from . import topics
from .time import to_time_msg


def _text(value: object) -> str:
    if value is None:
        return ""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def to_msg(change: AppliedChange) -> AppliedChangeMsg:
    """The AppliedChange message of a change record."""
    msg = AppliedChangeMsg()
    msg.header.stamp = to_time_msg(max(change.t, 0.0))
    msg.node = change.node
    msg.parameter = change.parameter
    msg.old_value = _text(change.old)
    msg.new_value = _text(change.new)
    ramp = float(change.ramp_time)
    msg.ramp_time = ramp if math.isfinite(ramp) else 0.0  # a refused NaN: the reason says it
    msg.accepted = change.accepted
    msg.reason = change.reason
    msg.source = change.source
    return msg


_LOG_PERIOD = 1.0  #: s wall: at most one refusal logged per period, the rest counted


class ChangeReporter:
    """Logs every applied change and publishes it on the applied-changes topic; publishes
    every refused one on the refused-changes topic and logs refusals throttled (the first
    at once, then at most one a second with the number left out)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.applied = node.create_publisher(AppliedChangeMsg, topics.APPLIED.name,
                                             topics.APPLIED.qos)
        self.refused = node.create_publisher(AppliedChangeMsg, topics.REFUSED.name,
                                             topics.REFUSED.qos)
        self._next_log = 0.0
        self._unlogged = 0

    def __call__(self, change: AppliedChange) -> None:
        msg = to_msg(change)
        if msg.accepted:
            self.node.get_logger().info(f"applied {change}")
            self.applied.publish(msg)
            return
        now = time.monotonic()
        if now >= self._next_log:
            more = f" ({self._unlogged} more refused since the last one logged)" \
                if self._unlogged else ""
            self.node.get_logger().warning(
                f"refused {change.node}.{change.parameter} at t={change.t:.3f}s: "
                f"{msg.reason}{more}")
            self._next_log, self._unlogged = now + _LOG_PERIOD, 0
        else:
            self._unlogged += 1
        self.refused.publish(msg)

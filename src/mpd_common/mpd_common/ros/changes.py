"""Publishing and logging applied parameter changes."""

from __future__ import annotations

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
    msg.ramp_time = float(change.ramp_time)
    msg.accepted = change.accepted
    msg.reason = change.reason
    msg.source = change.source
    return msg


class ChangeReporter:
    """Logs every applied or refused change and publishes it on the applied-changes topic."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.publisher = node.create_publisher(AppliedChangeMsg, topics.APPLIED.name,
                                               topics.APPLIED.qos)

    def __call__(self, change: AppliedChange) -> None:
        msg = to_msg(change)
        if msg.accepted:
            self.node.get_logger().info(f"applied {change}")
        else:
            self.node.get_logger().warning(
                f"refused {change.node}.{change.parameter} at t={change.t:.3f}s: {msg.reason}")
        self.publisher.publish(msg)

"""Simulation time (float seconds) to and from builtin_interfaces/Time."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.parameter import Parameter


def to_time_msg(t: float) -> Time:
    """Float seconds (>= 0) to a Time message, rounded to the nanosecond."""
    ns = round(t * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time_msg(stamp: Time) -> float:
    """A Time message to float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def require_sim_time(node: Node) -> None:
    """The rig's nodes follow the plant's /clock: one started without ``use_sim_time`` sets it,
    with a warning, so that its timers and stale-data checks run on sim time."""
    if not node.get_parameter("use_sim_time").value:
        node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        node.get_logger().warning(
            "use_sim_time was false: set to true (the rig's nodes follow the plant's /clock; "
            "config/<node>.yaml sets it)")

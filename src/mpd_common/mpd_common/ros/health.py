"""A node's health on ROS: throttled rejection logs, ``/mpd/alarms`` and ``/diagnostics``.

:class:`NodeHealth` wraps the pure :class:`~mpd_common.health.InputHealth` and
:class:`~mpd_common.health.Alarms`. Once a wall second it publishes one
``diagnostic_msgs/DiagnosticStatus`` named ``mpd/<node>`` (level from the active alarms,
per-input accepted/rejected counts and ages, and whatever the node adds), which Foxglove's
diagnostics panel and ``rqt_runtime_monitor`` show as they are.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mpd_interfaces.msg import Alarm
from rclpy.clock import Clock, ClockType, JumpThreshold, TimeJump
from rclpy.duration import Duration
from rclpy.node import Node

from ..health import Alarms, InputHealth
from . import topics
from .time import to_time_msg

_LEVEL = {0: DiagnosticStatus.OK, Alarms.WARN: DiagnosticStatus.WARN,
          Alarms.ERROR: DiagnosticStatus.ERROR}
#: a /clock step ahead larger than this (s of sim time) is logged; /clock goes out every
#: clock_period (0.25 s), so only a healed partition or a second /clock source makes one
CLOCK_JUMP_AHEAD = 10.0


class NodeHealth:
    """Rejections, input ages and alarms of one node, published as it goes."""

    def __init__(self, node: Node, extra: Callable[[], Mapping[str, object]] | None = None,
                 period: float = 1.0) -> None:
        self.node = node
        self.inputs = InputHealth()
        self.alarms = Alarms()
        self._stamps: dict[str, float] = {}  # code -> stamp of its last change
        self.extra = extra
        self.pub_alarm = node.create_publisher(Alarm, topics.ALARMS.name, topics.ALARMS.qos)
        self.pub_diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name,
                                              topics.DIAGNOSTICS.qos)
        node.create_timer(period, self.publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.clock_jumps = {"back": 0, "ahead": 0}
        self._jumps = node.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(seconds=CLOCK_JUMP_AHEAD),
                          min_backward=Duration(nanoseconds=-1), on_clock_change=False),
            post_callback=self._clock_jumped)

    def _clock_jumped(self, jump: TimeJump) -> None:
        """Log a /clock that went back, or far ahead (not its first message)."""
        now = self.now() or 0.0
        delta = jump.delta.nanoseconds * 1e-9
        if now - delta <= 0.0:  # the first /clock message sets the time
            return
        kind = "back" if delta < 0.0 else "ahead"
        self.clock_jumps[kind] += 1
        text = (f"/clock jumped {kind} by {abs(delta):.3f} s, from t = {now - delta:.3f} s to "
                f"{now:.3f} s: ")
        log = self.node.get_logger()
        if delta < 0.0:  # one call site per kind: rclpy throttles per call site
            log.warning(text + f"is another node publishing /clock? ({self.clock_jumps[kind]} "
                        "so far)", throttle_duration_sec=1.0)
        else:
            log.warning(text + "a partition that healed, or another node publishing /clock "
                        f"({self.clock_jumps[kind]} so far)", throttle_duration_sec=1.0)

    def now(self) -> float | None:
        """The node's sim time (s); None before the first /clock message."""
        ns = self.node.get_clock().now().nanoseconds
        return ns * 1e-9 if ns > 0 else None

    def accept(self, topic: str, t: float) -> None:
        """A sample of ``topic`` stamped t (s) was taken."""
        self.inputs.accept(topic, t)

    def reject(self, topic: str, what: str, reason: str) -> None:
        """Count and log (throttled) a refused message: "rejected <what>: <reason>"."""
        n = self.inputs.reject(topic, reason)
        self.node.get_logger().warning(f"rejected {what}: {reason} ({n} rejected so far)",
                                       throttle_duration_sec=5.0)

    def alarm(self, code: str, active: bool, message: str = "", level: int = Alarms.WARN,
              value: float = math.nan, limit: float = math.nan, t: float | None = None) -> None:
        """Raise or clear an alarm; publish and log it when its state changes.

        The stamp is ``t`` (default: now), but never before the alarm's previous change: a
        node working through a backlog of older samples (after a partition) clears an alarm
        raised at the current time, and a clear stamped before its raise would read, in a
        bag ordered by stamp, as an alarm that never cleared.
        """
        change = self.alarms.set(code, active, message, level, value, limit)
        if change is None:
            return
        msg = Alarm(node=self.node.get_name(), code=code, level=level, active=active,
                    value=float(value), limit=float(limit), message=message)
        stamp = t if t is not None else (self.now() or 0.0)
        stamp = self._stamps[code] = max(stamp, self._stamps.get(code, stamp))
        msg.header.stamp = to_time_msg(stamp)
        self.pub_alarm.publish(msg)
        log = self.node.get_logger()
        text = f"ALARM {code} raised at t = {stamp:.2f} s: {message}"
        if active and level >= Alarms.ERROR:  # one call site per severity (rclpy requires it)
            log.error(text)
        elif active:
            log.warning(text)
        else:
            log.info(f"alarm {code} cleared at t = {stamp:.2f} s")

    def summary(self) -> str:
        """The inputs accepted and rejected so far, one line: "inputs: mpd/topside 100
        accepted, 0 rejected; ..." (rejected counts are also on /diagnostics)."""
        names = sorted(set(self.inputs.accepted) | set(self.inputs.rejected))
        return "inputs: " + ("; ".join(f"{n} {self.inputs.accepted[n]} accepted, "
                                       f"{self.inputs.rejected[n]} rejected" for n in names)
                             or "none")

    def publish_diagnostics(self) -> None:
        """One DiagnosticArray with this node's status (called once a wall second)."""
        now = self.now()
        status = DiagnosticStatus(name=f"mpd/{self.node.get_name()}", hardware_id="mpd_rig")
        status.level = _LEVEL[self.alarms.level]
        active = sorted(self.alarms.active)
        status.message = ("alarms: " + ", ".join(active)) if active else "ok"
        values: dict[str, object] = {}
        names = sorted(set(self.inputs.accepted) | set(self.inputs.rejected))
        for name in names:
            values[f"{name} accepted"] = self.inputs.accepted[name]
            values[f"{name} rejected"] = self.inputs.rejected[name]
            if now is not None and name in self.inputs.last_time:
                values[f"{name} age [s]"] = f"{self.inputs.age(name, now):.3f}"
            if name in self.inputs.last_reason:
                values[f"{name} last rejection"] = self.inputs.last_reason[name]
        for kind, n in self.clock_jumps.items():
            if n:
                values[f"/clock jumps {kind}"] = n
        if self.extra is not None:
            values.update(self.extra())
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = to_time_msg(now or 0.0)
        self.pub_diag.publish(msg)

"""The estimator node: p̄_bit and q̄_bit from top-side measurements (eqs. 2-5).

Thin ROS shell over :class:`mpd_estimator.runtime.EstimatorRuntime`. Driven by the
measurements it receives, not by timers: every top-side sample produces one estimate. A
sample is processed only once every telemetry word the plant published up to it has arrived
(TopsideMeasurement.telemetry_count), so the order of the two topics cannot change results.
"""

from __future__ import annotations

import copy
import math
import time
from collections import deque

from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.main import run
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import from_time_msg
from mpd_interfaces.msg import BottomholeEstimate, BottomholeTelemetry, TopsideMeasurement
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .parameters import SPECS
from .runtime import EstimatorRuntime

NODE_SPECS = {s.name: s for s in (
    ParamSpec("scenario_file", "", "scenario YAML whose estimator section and events this "
              "node applies", read_only=True),
    ParamSpec("first_subscriber_wait", 5.0, "wall time to hold the first samples until the "
              "estimate has a subscriber", "s", 0.0, 600.0, read_only=True),
    ParamSpec("max_telemetry_wait", 2000, "top-side samples to hold back waiting for telemetry "
              "words announced but not yet received, before going on without them", "", 1,
              100000),
)}


class EstimatorNode(Node):
    """ROS shell of the estimator runtime."""

    def __init__(self) -> None:
        super().__init__("estimator")
        self.cfg, self.runtime, self.bridge = attach_runtime(self, "estimator", SPECS, NODE_SPECS,
                                                             EstimatorRuntime)
        self.pub = self.create_publisher(BottomholeEstimate, topics.ESTIMATE.name,
                                         topics.ESTIMATE.qos)
        self.create_subscription(TopsideMeasurement, topics.TOPSIDE.name, self._on_topside,
                                 topics.TOPSIDE.qos)
        self.create_subscription(BottomholeTelemetry, topics.TELEMETRY.name,
                                 self._on_telemetry, topics.TELEMETRY.qos)
        self.last_step: int | None = None
        self._last_msg: BottomholeEstimate | None = None
        self._waiting: deque[TopsideMeasurement] = deque()
        self._words: dict[int, BottomholeTelemetry] = {}
        self._words_used = 0  # telemetry words consumed so far (by sequence)
        self._count_base: int | None = None  # words published before this node started
        self._hold_until: float | None = None
        self._hold_timer = None
        self.rejected = 0
        self.get_logger().info(
            f"estimator ready: T = {self.runtime.T} s, telemetry correction "
            f"{'on' if self.runtime.params['telemetry_correction'] else 'off'}")

    def _on_telemetry(self, msg: BottomholeTelemetry) -> None:
        self._words[msg.sequence] = msg
        self._drain()

    def _on_topside(self, msg: TopsideMeasurement) -> None:
        if self._waiting and msg.step <= self._waiting[-1].step:
            return  # a re-sent sample not processed yet
        if self.last_step is not None and msg.step <= self.last_step:
            if msg.step == self.last_step and self._last_msg is not None:
                self.pub.publish(self._last_msg)  # a re-sent sample: answer again
            return
        if self._count_base is None:
            self._count_base = msg.telemetry_count
            self._words_used = msg.telemetry_count
        self._waiting.append(msg)
        self._drain()

    def _drain(self) -> None:
        if self.last_step is None and self.pub.get_subscription_count() == 0:
            # nobody listens yet: hold the first samples (bounded) instead of losing estimates
            if self._hold_until is None:
                self._hold_until = time.monotonic() + float(self.cfg["first_subscriber_wait"])
                self._hold_timer = self.create_timer(0.05, self._drain,
                                                     clock=Clock(clock_type=ClockType.STEADY_TIME))
            if time.monotonic() < self._hold_until:
                return
        if self._hold_timer is not None:
            self._hold_timer.cancel()
            self._hold_timer = None
        while self._waiting:
            msg = self._waiting[0]
            missing = any(seq not in self._words
                          for seq in range(self._words_used, msg.telemetry_count))
            if missing and len(self._waiting) <= int(self.cfg["max_telemetry_wait"]):
                return
            if missing:
                self.get_logger().warning(
                    f"telemetry words {self._words_used}..{msg.telemetry_count - 1} never "
                    f"arrived; going on without them", throttle_duration_sec=10.0)
            self._waiting.popleft()
            words = [self._words.pop(seq) for seq in range(self._words_used,
                                                         msg.telemetry_count)
                     if seq in self._words]
            self._words_used = max(self._words_used, msg.telemetry_count)
            self._process(msg, words)

    def _process(self, msg: TopsideMeasurement, words: list[BottomholeTelemetry]) -> None:
        t = from_time_msg(msg.header.stamp)
        self.last_step = msg.step
        problem = _bad_topside(msg)
        if problem:
            self.rejected += 1
            self.get_logger().warning(f"rejected top-side sample {msg.step}: {problem} "
                                      f"({self.rejected} rejected so far)",
                                      throttle_duration_sec=5.0)
            if self._last_msg is not None:  # answer, marked invalid, so the chain keeps time
                out = copy.copy(self._last_msg)
                out.header.stamp, out.step = msg.header.stamp, msg.step
                out.valid, out.status = False, f"rejected input: {problem}"
                self.pub.publish(out)
            return
        result = self.runtime.process(t, msg.p_pump, msg.q_pump,
                                      [(from_time_msg(w.sample_stamp), w.p_bit) for w in words])
        self.bridge.record(result.applied)
        self.bridge.flush()
        e = result.estimate
        out = BottomholeEstimate()
        out.header.stamp = msg.header.stamp
        out.step = msg.step
        out.p_bit_est = e.p_bit
        out.q_bit_est = e.q_bit
        out.zeta_est = e.raw.zeta
        out.q_bit_hat = e.raw.q_bit_hat
        out.zeta_hat = e.raw.zeta_hat
        out.p_pump_err = e.raw.p_pump_err
        out.q_bit_residual = e.raw.q_bit_residual
        out.p_bit_correction = e.correction
        out.telemetry_age = e.telemetry_age
        out.valid = True
        out.status = "ok"
        self._last_msg = out
        self.pub.publish(out)


def _bad_topside(msg: TopsideMeasurement) -> str:
    """Why a top-side sample cannot be used (empty if it can)."""
    for name, low, high in (("p_pump", -10.0, 2000.0), ("q_pump", -0.01, 1.0)):
        value = getattr(msg, name)
        if not math.isfinite(value):
            return f"{name} = {value!r} is not finite"
        if not low <= value <= high:
            return f"{name} = {value!r} is outside [{low}, {high}]"
    return ""


def main(args: list[str] | None = None) -> int:
    """Console entry point ``estimator_node``."""
    return run(EstimatorNode, args)

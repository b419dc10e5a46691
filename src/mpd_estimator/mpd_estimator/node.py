"""The estimator node: p̄_bit and q̄_bit from top-side measurements (eqs. 2-5).

Thin ROS shell over :class:`mpd_estimator.runtime.EstimatorRuntime`. Driven by the
measurements it receives, not by timers: every top-side sample produces one estimate, and
every top-side frame one estimate frame (its samples in order), which also carries each
sample's measured p_choke for a controller that scales its input by it. A sample is processed only
once every telemetry word the plant published up to it has arrived
(TopsideFrame.telemetry_count), so the order of the two topics cannot change results; a word
that came and was refused is not waited for.

Every message is checked before it reaches the core (:mod:`mpd_common.validation`): values
finite and inside the configured envelope, the step matching its stamp, no stamp from the
future or going back (the next sample or word of a stream is not held to the node's clock,
which can lag the stream after a partition). Refused messages are counted, logged
(throttled) and reported on ``/diagnostics``; an unusable next sample is answered with an
estimate marked invalid, so the controller holds. Without top-side samples for
``topside_timeout`` s (sim) the node raises the ``topside_stale`` alarm; it clears, and the
estimator re-initialises, when samples return.
"""

from __future__ import annotations

import time
from collections import deque
from typing import NamedTuple

from mpd_common.health import Alarms
from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.frames import admit_frame, per_sample_fields
from mpd_common.ros.health import NodeHealth
from mpd_common.ros.main import run
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import from_time_msg, to_time_msg
from mpd_common.validation import SampleGuard
from mpd_interfaces.msg import BottomholeEstimateFrame, BottomholeTelemetry, TopsideFrame
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .runtime import EstimatorRuntime
from .specs import SPECS, WELL

NODE_SPECS = {s.name: s for s in (
    ParamSpec("scenario_file", "", "scenario YAML whose estimator section and events this "
              "node applies", read_only=True),
    ParamSpec("first_subscriber_wait", 5.0, "wall time to hold the first samples until the "
              "estimate has a subscriber", "s", 0.0, 600.0, read_only=True),
    ParamSpec("max_telemetry_wait", 2000, "top-side samples to hold back waiting for telemetry "
              "words announced but not yet received, before going on without them", "", 1,
              100000),
)}

_WORDS_AHEAD = 16  # telemetry words that may arrive before the top-side sample announcing them
_TOPSIDE_FIELDS = per_sample_fields(TopsideFrame)  # every array must be as long as step
#: the estimate frame's per-sample fields, in the order of the rows of
#: :meth:`EstimatorNode._add_row`
_FIELDS = ("step", "t", "p_choke", "p_bit_est", "q_bit_est", "zeta_est", "q_bit_hat", "zeta_hat",
           "p_pump_err", "q_bit_residual", "p_bit_correction", "telemetry_age", "valid")


class _Sample(NamedTuple):
    """One top-side sample of a frame, as the estimator uses it."""

    step: int
    t: float
    p_pump: float
    p_choke: float
    q_pump: float
    telemetry_count: int


class EstimatorNode(Node):
    """ROS shell of the estimator runtime."""

    def __init__(self) -> None:
        super().__init__("estimator")
        self.cfg, self.runtime, self.bridge = attach_runtime(self, "estimator", SPECS, NODE_SPECS,
                                                             EstimatorRuntime, WELL)
        self.pub = self.create_publisher(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                         topics.ESTIMATE.qos)
        self.create_subscription(TopsideFrame, topics.TOPSIDE.name, self._on_topside,
                                 topics.TOPSIDE.qos)
        self.create_subscription(BottomholeTelemetry, topics.TELEMETRY.name,
                                 self._on_telemetry, topics.TELEMETRY.qos)
        self.guard = SampleGuard(self.runtime.T, float(self.runtime.params["future_tolerance"]))
        self.health = NodeHealth(self, lambda: {"estimate valid": not self.health.alarms.active,
                                                "last step": self.guard.last_step,
                                                "samples never arrived": self.guard.skipped})
        self.create_timer(0.25, self._check_stale)  # sim time: the age of the top-side input
        self._last_msg: BottomholeEstimateFrame | None = None  # the newest frame published
        self._last_row: tuple | None = None  # the newest estimate, as in _row
        self._rows: list[tuple] = []  # estimates of the frame being answered
        self._status = ""
        self._waiting: deque[tuple[_Sample, str]] = deque()
        self._words: dict[int, BottomholeTelemetry] = {}
        self._words_used = 0  # telemetry words consumed so far (by sequence)
        self._newest_word: int | None = None  # the highest sequence taken
        self._refused_words: set[int] = set()  # expected words refused: not waited for
        self._count_base: int | None = None  # words published before this node started
        self._announced = 0  # telemetry words the plant says it has published
        self._hold_until: float | None = None
        self._hold_timer = None
        self.get_logger().info(
            f"estimator ready: T = {self.runtime.T} s, telemetry correction "
            f"{'on' if self.runtime.params['telemetry_correction'] else 'off'}")

    def _on_telemetry(self, msg: BottomholeTelemetry) -> None:
        what = f"telemetry word {msg.sequence}"
        t, t_sample = from_time_msg(msg.header.stamp), from_time_msg(msg.sample_stamp)
        problem = self.runtime.telemetry_problem(msg.p_bit, msg.q_bit)
        now = self.health.now()
        if not problem and not t_sample <= t:
            problem = f"taken downhole at {t_sample:.3f} s, after its arrival at {t:.3f} s"
        if not problem and not self._is_next_word(msg.sequence):  # the next word: as SampleGuard
            problem = self.guard.ahead_of_clock(t, now)
        announced = self._announced if self._count_base is not None else msg.sequence
        expected = self._words_used <= msg.sequence <= announced + _WORDS_AHEAD
        if not problem and not expected:
            problem = (f"sequence {msg.sequence} is outside the expected "
                       f"{self._words_used}..{announced + _WORDS_AHEAD}")
        if problem:
            self.health.reject(topics.TELEMETRY.name, what, problem)
            if expected and msg.sequence not in self._words:  # it will not come again
                self._refused_words.add(msg.sequence)
                self._drain()
            return
        self.health.accept(topics.TELEMETRY.name, t)
        self._words[msg.sequence] = msg
        self._refused_words.discard(msg.sequence)
        self._newest_word = max(msg.sequence, -1 if self._newest_word is None
                                else self._newest_word)
        self._drain()

    def _is_next_word(self, sequence: int) -> bool:
        """True for the word right after the newest one taken."""
        return self._newest_word is not None and sequence == self._newest_word + 1

    def _on_topside(self, msg: TopsideFrame) -> None:
        admission = admit_frame(
            msg, _TOPSIDE_FIELDS, self.guard, self.health, topics.TOPSIDE.name,
            ("top-side frame", "top-side sample {}"),
            lambda i: self.runtime.topside_problem(msg.p_pump[i], msg.p_choke[i],
                                                   msg.q_pump[i], msg.q_choke[i],
                                                   msg.q_back[i], msg.z_c[i]))
        if admission.resent and not self._waiting and self._last_msg is not None:
            self.pub.publish(self._last_msg)  # the plant re-sends a frame it waits on: answer
        for i, bad in admission.taken:  # bad: counted, then answered invalid in order
            count = msg.telemetry_count[i]
            if self._count_base is None:
                self._count_base = count
                self._words_used = count
            self._announced = max(self._announced, count)
            self._waiting.append((_Sample(msg.step[i], msg.t[i], msg.p_pump[i],
                                          msg.p_choke[i], msg.q_pump[i], count), bad))
        self._drain()

    def _check_stale(self) -> None:
        """Sim-time timer: alarm while top-side samples have stopped coming."""
        now = self.health.now()
        if now is None or not self.runtime.stale(now):
            return
        age = now - self.runtime.t
        self.health.alarm("topside_stale", True,
                          f"no top-side sample for {age:.2f} s: estimate invalid",
                          Alarms.ERROR, age, float(self.runtime.params["topside_timeout"]), now)

    def _drain(self) -> None:
        if self._last_msg is None and self.pub.get_subscription_count() == 0:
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
            msg, bad = self._waiting[0]
            missing = any(seq not in self._words and seq not in self._refused_words
                          for seq in range(self._words_used, msg.telemetry_count))
            if missing and len(self._waiting) <= int(self.cfg["max_telemetry_wait"]):
                break
            if missing:
                self.get_logger().warning(
                    f"telemetry words {self._words_used}..{msg.telemetry_count - 1} never "
                    f"arrived; going on without them", throttle_duration_sec=10.0)
            self._waiting.popleft()
            words = [self._words.pop(seq) for seq in range(self._words_used,
                                                         msg.telemetry_count)
                     if seq in self._words]
            self._words_used = max(self._words_used, msg.telemetry_count)
            self._refused_words = {seq for seq in self._refused_words if seq >= self._words_used}
            self._process(msg, bad, words)
        self._publish()

    def _process(self, msg: _Sample, bad: str, words: list[BottomholeTelemetry]) -> None:
        t = msg.t
        if bad:
            if self._last_row is not None:  # answer, marked invalid, so the chain keeps time
                self._add_row((msg.step, t, msg.p_choke, *self._last_row[3:-1], False),
                              f"rejected input: {bad}")
            return
        gap = t - self.runtime.t
        resumed = self.runtime.stale(t)
        result = self.runtime.process(t, msg.p_pump, msg.q_pump,
                                      [(from_time_msg(w.sample_stamp), w.p_bit) for w in words])
        self.bridge.record(result.applied)
        self.bridge.flush()
        e = result.estimate
        r = e.raw
        status = (f"resumed after a {gap:.2f} s gap: re-initialised" if resumed else
                  "ok" if e.valid else "warming up after a re-initialisation")
        if resumed or "topside_stale" in self.health.alarms.active:
            self.health.alarm("topside_stale", False, t=t)
        self._add_row((msg.step, t, msg.p_choke, e.p_bit, e.q_bit, r.zeta, r.q_bit_hat, r.zeta_hat,
                       r.p_pump_err, r.q_bit_residual, e.correction, e.telemetry_age,
                       bool(e.valid)), status)

    def _add_row(self, row: tuple, status: str) -> None:
        self._last_row = row
        self._rows.append(row)
        self._status = status

    def _publish(self) -> None:
        """Publish the estimates processed since the last frame as one frame."""
        if not self._rows:
            return
        out = BottomholeEstimateFrame()
        out.header.stamp = to_time_msg(self._rows[-1][1])
        for name, column in zip(_FIELDS, zip(*self._rows, strict=True), strict=True):
            setattr(out, name, list(column))
        out.status = self._status
        self._rows.clear()
        self._last_msg = out
        self.pub.publish(out)


def main(args: list[str] | None = None) -> int:
    """Console entry point ``estimator_node``."""
    return run(EstimatorNode, args)

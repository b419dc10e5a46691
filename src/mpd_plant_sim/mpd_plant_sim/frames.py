"""Sample publishing: the plant's samples go out one frame per control period.

A frame (``TopsideFrame``, with a ``BottomholeTruthFrame`` of the same samples) holds every
plant sample since the previous frame. It ends at the sample of the controller's next control
instant (the first at or after the time the last command announced, ``next_stamp``), so in
lock-step the plant publishes one frame and then waits for the command answering its newest
sample. With no control instant pending in the frame (before the first command, while a
command is held, a free-running plant whose commands lag) a frame ends after
``frame_period`` s. Telemetry words go out as they arrive at the surface, before the frame
that announces them; /clock goes out after a frame, stamped with its newest sample, at most
once per ``clock_period`` s of sim time (nodes check stamps against their clock with a
tolerance, ``future_tolerance``, far larger than that).
"""

from __future__ import annotations

import math
from enum import Enum

from mpd_common.ros import topics
from mpd_common.ros.time import to_time_msg
from mpd_common.schedule import TIME_EPS
from mpd_interfaces.msg import BottomholeTelemetry, BottomholeTruthFrame, TopsideFrame
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from .runtime import PlantSample


class FrameEnd(Enum):
    """What a sample did to the frame being collected."""

    OPEN = 0  #: the frame goes on
    LENGTH = 1  #: the frame was published after frame_period
    CONTROL = 2  #: the frame was published at a control instant: a command answers it


class FramePublisher:
    """Collects plant samples into frames and publishes them, their truth, telemetry, /clock."""

    def __init__(self, node: Node, dt: float, frame_period: float, clock_period: float) -> None:
        self.dt = dt
        self.frame_period = frame_period
        self.max_samples = max(1, round(frame_period / dt))
        self.clock_period = clock_period
        self.pub_topside = node.create_publisher(TopsideFrame, topics.TOPSIDE.name,
                                                 topics.TOPSIDE.qos)
        self.pub_truth = node.create_publisher(BottomholeTruthFrame, topics.TRUTH.name,
                                               topics.TRUTH.qos)
        self.pub_telemetry = node.create_publisher(BottomholeTelemetry, topics.TELEMETRY.name,
                                                   topics.TELEMETRY.qos)
        self.pub_clock = node.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
        #: sim time (s) of the control instant the controller announced last
        self.next_control = 0.0
        #: sim time (s) from the last command's stamp to the instant it announced
        self.control_interval = 0.0
        self.telemetry_count = 0  #: telemetry words published so far
        self.last_topside: TopsideFrame | None = None  #: the newest frame published
        self._truth: list[tuple[int, float, float, float]] = []
        self._topside: list[tuple] = []
        self._next_clock = -math.inf

    @property
    def pending(self) -> int:
        """Samples taken but not yet published."""
        return len(self._truth)

    def control_due(self, t: float) -> bool:
        """True when the sample at t (s) is the control instant pending in this frame."""
        start = self._truth[0][1] if self._truth else t
        return self.overdue(t) and self.next_control > start - self.dt + TIME_EPS

    def overdue(self, t: float) -> bool:
        """True when the control instant announced last is at or before the sample at t (s):
        it has not been answered (answering it announces the next one). Lock-step after a
        hold: the command that ended it may announce an instant the plant has passed."""
        return self.next_control <= t + TIME_EPS

    def announce(self, stamp: float, next_control: float) -> bool:
        """A command stamped ``stamp`` (s) announced the control instant ``next_control``.

        An instant not after the stamp (none given: 0) is taken as ``frame_period`` after
        it: the frame after the command ends there. False for such a command."""
        given = next_control > stamp + TIME_EPS
        if not given:
            next_control = stamp + self.frame_period
        self.next_control = next_control
        self.control_interval = next_control - stamp
        return given

    def end_time(self, t_next: float) -> float:
        """Sim time (s) at which the free-running plant should next wake, the next sample
        being at ``t_next``: the sample of the frame's control instant or its last sample by
        ``frame_period``, whichever comes first.

        Before the command announcing the frame's instant has been taken (free-running, it is
        taken when the plant wakes), the instant is predicted: the first of the controller's
        ``control_interval`` steps from the last instant announced that lies in this frame,
        if at most two steps away (a controller silent for longer is not predicted). The
        interval runs from the sample that answered the last instant, at or after it, so the
        prediction is at or before the controller's next instant while its period does not
        shrink: the plant wakes in time (or early, and waits again). Once a predicted instant
        has passed unannounced (the command is late), the plant wakes at every sample until
        the command has come or the frame is full. Frames still end only where a command
        says (:meth:`add`)."""
        start = self._truth[0][1] if self._truth else t_next
        t_full = start + (self.max_samples - 1) * self.dt
        control, first = self.next_control, start - self.dt + TIME_EPS
        if control <= first and self.control_interval > 0.0:  # not announced yet
            n = math.floor((first - control) / self.control_interval) + 1
            if n <= 2:
                control += n * self.control_interval
        if control > first:  # a control instant pending
            # (2 TIME_EPS: at the boundary add() ends the frame at t_next; early is harmless)
            ahead = max(0, math.ceil((control - t_next - 2 * TIME_EPS) / self.dt))
            return min(t_next + ahead * self.dt, t_full)
        return t_full

    def add(self, s: PlantSample, u_c_held: float, topside_lost: bool) -> FrameEnd:
        """Take sample ``s`` (its top side withheld if ``topside_lost``); publish its telemetry
        words at once, and the frame if ``s`` ends one."""
        for w in s.telemetry:
            msg = BottomholeTelemetry()
            msg.header.stamp = to_time_msg(s.t)
            msg.sample_stamp = to_time_msg(w.sample_time)
            msg.sequence = w.sequence
            msg.p_bit, msg.q_bit = w.p_bit, w.q_bit
            self.pub_telemetry.publish(msg)
            self.telemetry_count = w.sequence + 1
        control = self.control_due(s.t)
        self._truth.append((s.step, s.t, s.p_bit, s.q_bit))
        if not topside_lost:
            self._topside.append((s.step, s.t, *s.topside, u_c_held, self.telemetry_count))
        if control:
            self.publish()
            return FrameEnd.CONTROL
        if len(self._truth) >= self.max_samples:
            self.publish()
            return FrameEnd.LENGTH
        return FrameEnd.OPEN

    def publish(self) -> None:
        """Publish what has been taken: the top-side frame first (the loop waits on it), then
        the truth frame and, if due, /clock."""
        if not self._truth:
            return
        if self._topside:
            frame = TopsideFrame()
            frame.header.stamp = to_time_msg(self._topside[-1][1])
            frame.dt = self.dt
            (frame.step, frame.t, frame.p_pump, frame.p_choke, frame.q_pump, frame.q_choke,
             frame.q_back, frame.z_c, frame.u_c_held, frame.telemetry_count) = (
                list(c) for c in zip(*self._topside, strict=True))
            self._topside.clear()
            self.last_topside = frame
            self.pub_topside.publish(frame)
        t_last = self._truth[-1][1]
        stamp = to_time_msg(t_last)
        truth = BottomholeTruthFrame()
        truth.header.stamp = stamp
        truth.step, truth.t, truth.p_bit, truth.q_bit = (
            list(c) for c in zip(*self._truth, strict=True))
        self._truth.clear()
        self.pub_truth.publish(truth)
        if t_last + TIME_EPS >= self._next_clock:
            self.pub_clock.publish(Clock(clock=stamp))
            self._next_clock = t_last + self.clock_period

    def resend(self) -> None:
        """Publish the newest top-side frame again (lock-step, while no command comes)."""
        if self.last_topside is not None:
            self.pub_topside.publish(self.last_topside)

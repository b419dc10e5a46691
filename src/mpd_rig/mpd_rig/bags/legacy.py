"""Bags recorded before the frame messages: their per-sample streams as frames.

Until the rig published one frame per control period, ``mpd/topside``, ``mpd/truth`` and
``mpd/estimate`` carried one message per plant sample (TopsideMeasurement, BottomholeTruth,
BottomholeEstimate). The bag reader takes those as they are (:mod:`mpd_rig.observers.assembly`);
``mpd-replay`` publishes them as frames, since today's nodes subscribe to frames: the samples
of each stream are grouped into frames that end at every ``frame_samples``-th step (the
control instants of the default 50 ms controller on the 10 ms plant), as the plant would
have framed them.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from mpd_common.ros.frames import make_frame
from mpd_common.ros.time import from_time_msg
from rclpy.serialization import serialize_message

from .bagio import RawMessage
from .migrate import decode
from .msgdefs import message_class

#: per-sample type -> (frame type, the fields both carry besides step and time)
FRAMED = {
    "mpd_interfaces/msg/TopsideMeasurement": (
        "mpd_interfaces/msg/TopsideFrame",
        ("p_pump", "p_choke", "q_pump", "q_choke", "q_back", "z_c", "u_c_held",
         "telemetry_count")),
    "mpd_interfaces/msg/BottomholeTruth": (
        "mpd_interfaces/msg/BottomholeTruthFrame", ("p_bit", "q_bit")),
    "mpd_interfaces/msg/BottomholeEstimate": (
        "mpd_interfaces/msg/BottomholeEstimateFrame",
        ("p_bit_est", "q_bit_est", "zeta_est", "q_bit_hat", "zeta_hat", "p_pump_err",
         "q_bit_residual", "p_bit_correction", "telemetry_age", "valid")),
}


class _Framer:
    """Collects one topic's per-sample messages into frames."""

    def __init__(self, topic: str, type_name: str, frame_samples: int, dt: float) -> None:
        self.topic = topic
        frame_type, self.fields = FRAMED[type_name]
        self.frame_type = frame_type
        self.frame_cls = message_class(frame_type)
        self.frame_samples = frame_samples
        self.dt = dt
        self.rows: list[tuple] = []
        self.status = ""
        self.last_step: int | None = None

    def add(self, m: RawMessage) -> RawMessage | None:
        """Take one sample; the frame it completes, if any."""
        msg = decode(m.type_name, m.schema, m.data)
        if msg.step == self.last_step:  # a sample lock-step re-sent: already taken
            return None
        self.last_step = msg.step
        t = from_time_msg(msg.header.stamp)
        self.rows.append((m.log_time_ns, msg.step, t, *(getattr(msg, f) for f in self.fields)))
        self.status = getattr(msg, "status", "")
        return self.flush() if msg.step % self.frame_samples == 0 else None

    def flush(self) -> RawMessage | None:
        """The frame of the samples taken so far (None if there are none)."""
        if not self.rows:
            return None
        log_times, steps, times, *columns = zip(*self.rows, strict=True)
        self.rows = []
        extra = {"status": self.status} if hasattr(self.frame_cls, "status") else {}
        if hasattr(self.frame_cls, "dt"):
            extra["dt"] = self.dt
        frame = make_frame(self.frame_cls, step=steps, t=times,
                           **dict(zip(self.fields, columns, strict=True)), **extra)
        return RawMessage(self.topic, self.frame_type, log_times[-1], serialize_message(frame))


def as_frames(messages: Iterable[RawMessage], frame_samples: int = 5,
              dt: float = 0.01) -> Iterator[RawMessage]:
    """The messages with every per-sample stream replaced by frames (in log-time order);
    other messages pass unchanged. ``dt`` is the plant's sample period (s)."""
    if frame_samples < 1:
        raise ValueError(f"frame_samples must be >= 1, got {frame_samples}")
    framers: dict[str, _Framer] = {}
    for m in messages:
        if m.type_name not in FRAMED:
            yield m
            continue
        framer = framers.get(m.topic)
        if framer is None:
            framer = framers[m.topic] = _Framer(m.topic, m.type_name, frame_samples, dt)
        frame = framer.add(m)
        if frame is not None:
            yield frame
    for framer in framers.values():
        frame = framer.flush()
        if frame is not None:
            yield frame

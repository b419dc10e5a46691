"""Bags recorded before the frame messages (mpd_rig.bags.legacy): per-sample streams as
frames."""

import math

import pytest
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import AppliedChange, TopsideFrame, TopsideMeasurement
from mpd_rig.bags.bagio import RawMessage
from mpd_rig.bags.legacy import as_frames
from rclpy.serialization import deserialize_message, serialize_message


def per_sample(step, p_pump=None):
    m = TopsideMeasurement(step=step, p_pump=p_pump if p_pump is not None else 90.0 + step,
                           p_choke=20.0, q_pump=0.01, q_choke=0.013, q_back=0.003, z_c=0.3,
                           u_c_held=0.3, telemetry_count=step // 7)
    m.header.stamp = to_time_msg(0.01 * step)
    return RawMessage("/mpd/topside", "mpd_interfaces/msg/TopsideMeasurement",
                      round(0.01 * step * 1e9), serialize_message(m))


def test_a_per_sample_stream_becomes_frames_ending_at_the_control_instants():
    other = RawMessage("/mpd/applied_changes", "mpd_interfaces/msg/AppliedChange", 35_000_000,
                       serialize_message(AppliedChange(parameter="q_pump")))
    stream = [per_sample(k) for k in range(4)] + [other] + [per_sample(k) for k in range(4, 13)]
    stream.insert(6, per_sample(5))  # lock-step re-sent sample 5: taken once
    out = list(as_frames(stream))
    frames = [m for m in out if m.topic == "/mpd/topside"]
    assert all(m.type_name == "mpd_interfaces/msg/TopsideFrame" for m in frames)
    decoded = [deserialize_message(m.data, TopsideFrame) for m in frames]
    assert [list(f.step) for f in decoded] == [[0], [1, 2, 3, 4, 5], [6, 7, 8, 9, 10],
                                               [11, 12]]
    assert [m.log_time_ns for m in frames] == [0, 50_000_000, 100_000_000, 120_000_000]
    assert out[1] is other  # passed through unchanged, in time order
    assert list(decoded[2].p_pump) == [96.0, 97.0, 98.0, 99.0, 100.0]
    assert list(decoded[2].telemetry_count) == [0, 1, 1, 1, 1]
    assert decoded[1].dt == 0.01 and math.isclose(decoded[1].t[-1], 0.05)
    with pytest.raises(ValueError, match="frame_samples"):
        list(as_frames(stream, frame_samples=0))

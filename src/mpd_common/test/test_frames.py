"""Frame messages (mpd_common.ros.frames): building and reading them, and their checks
(mpd_common.validation.frame_problem)."""

import pytest
from mpd_common.ros.frames import make_frame, newest, samples
from mpd_common.ros.time import from_time_msg
from mpd_common.validation import MAX_FRAME, frame_problem
from mpd_interfaces.msg import BottomholeEstimateFrame, TopsideFrame
from rclpy.serialization import deserialize_message, serialize_message

FIELDS = ("t", "p_pump", "p_choke", "q_pump", "q_choke", "q_back", "z_c", "u_c_held",
          "telemetry_count")


def topside(steps, **override):
    columns = {"p_pump": [90.0 + s for s in steps], "p_choke": [20.0] * len(steps),
               "q_pump": [0.01] * len(steps), "q_choke": [0.013] * len(steps),
               "q_back": [0.003] * len(steps), "z_c": [0.3] * len(steps),
               "u_c_held": [0.3] * len(steps), "telemetry_count": [0] * len(steps)}
    columns.update(override)
    return make_frame(TopsideFrame, step=steps, t=[0.01 * s for s in steps], dt=0.01,
                      **columns)


def test_a_frame_reads_back_sample_by_sample_and_its_newest_is_last():
    f = topside([6, 7, 8, 9, 10])
    assert from_time_msg(f.header.stamp) == pytest.approx(0.10)
    rows = list(samples(f))
    assert [r["step"] for r in rows] == [6, 7, 8, 9, 10]
    assert rows[2]["p_pump"] == 98.0
    assert newest(f) == rows[-1] and newest(f)["t"] == pytest.approx(0.1)
    again = deserialize_message(serialize_message(f), TopsideFrame)
    assert list(samples(again)) == rows  # float64 survives CDR exactly


def test_frame_problem_refuses_empty_oversized_and_ragged_frames():
    assert frame_problem(topside([1, 2]), FIELDS) == ""
    assert "1..10000 samples, got 0" in frame_problem(TopsideFrame(), FIELDS)
    big = list(range(MAX_FRAME + 1))
    assert "got 10001" in frame_problem(make_frame(TopsideFrame, step=big), ())
    ragged = frame_problem(topside([1, 2], q_choke=[0.013]), FIELDS)
    assert "2 steps, but q_choke (1)" in ragged
    est = make_frame(BottomholeEstimateFrame, step=[1], t=[0.01], p_bit_est=[340.0], valid=[])
    assert "valid (0)" in frame_problem(est, ("t", "p_bit_est", "valid"))


def test_a_frame_spanning_more_than_the_longest_plant_frame_is_refused():
    # the plant's frame_period is at most MAX_FRAME_SPAN = 1 s: 101 samples at 10 ms span it
    assert frame_problem(topside(list(range(4000, 4101))), FIELDS) == ""
    long = frame_problem(topside(list(range(4000, 4102))), FIELDS)
    assert "spans 1.010 s of sim time; a plant frame spans at most 1 s" in long
    # a forged stream ahead in one frame (4000 samples, 40 s) is refused whole
    assert "spans 39.990 s" in frame_problem(topside(list(range(4334, 8334))), FIELDS)

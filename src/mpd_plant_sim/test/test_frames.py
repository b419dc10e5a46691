"""Frame ends as the free-running plant predicts them, and its command queue."""

import pytest
from mpd_plant_sim.frames import FrameEnd, FramePublisher
from mpd_plant_sim.free_running import CommandQueue
from mpd_plant_sim.runtime import PlantSample

DT = 0.01


class _Publisher:
    def __init__(self) -> None:
        self.sent = []

    def publish(self, msg) -> None:
        self.sent.append(msg)


class _Node:
    """What FramePublisher needs of a node: publishers that keep what they are given."""

    def create_publisher(self, msg_type, topic, qos):
        return _Publisher()


def _sample(step: int) -> PlantSample:
    return PlantSample(step, step * DT, (300.0, 20.0, 0.01, 0.01, 0.0, 0.3), 340.0, 0.01,
                       (), ())


@pytest.mark.parametrize("period", [0.05, 0.03, 0.07, 0.125, None])
def test_end_time_names_the_sample_that_ends_each_frame(period):
    """At every sample, end_time names the sample at which add() then ends the frame: at the
    announced control instant (controller periods that are not a multiple of dt, longer than
    frame_period, or none announced) or after frame_period."""
    frames = FramePublisher(_Node(), DT, 0.05, 0.05)
    frames.next_control = 0.2
    ends, predicted = [], []
    for step in range(400):
        t = step * DT
        predicted.append(frames.end_time(t))
        end = frames.add(_sample(step), 0.3, False)
        if end is FrameEnd.OPEN:
            continue
        ends.append((t, end))
        assert all(p == pytest.approx(t, abs=1e-9) for p in predicted), (t, predicted)
        predicted = []
        if end is FrameEnd.CONTROL and period is not None:
            frames.next_control = t + period  # the command answering it announces the next
    kinds = {end for _, end in ends}
    assert FrameEnd.CONTROL in kinds
    if period is None or period > 0.05:
        assert FrameEnd.LENGTH in kinds
    assert len(frames.pub_topside.sent) == len(ends)


@pytest.mark.parametrize(("next_stamp", "given"), [(1.30, True), (1.25, False), (1.20, False),
                                                  (0.0, False)])
def test_an_announced_instant_not_after_the_command_means_a_frame_period_later(next_stamp,
                                                                                given):
    """A next_stamp at or before the command's stamp (a controller's bug, or none: 0) would
    leave no instant ahead: the next frame ends frame_period after the command instead."""
    frames = FramePublisher(_Node(), DT, 0.05, 0.05)
    assert frames.announce(1.25, next_stamp) is given
    expected = next_stamp if given else 1.30
    assert frames.next_control == pytest.approx(expected)
    assert frames.control_interval == pytest.approx(expected - 1.25)
    assert not frames.overdue(1.26) and frames.overdue(expected)


def test_a_queued_command_applies_from_the_first_sample_due_after_it_arrived():
    q = CommandQueue()
    q.put(1.0, 0.3)
    q.put(2.0, 0.4)
    q.put(2.5, 0.5)
    assert q.due(1.0) is None  # due at the instant it arrived: not yet
    assert q.due(1.5) == 0.3
    assert q.due(1.6) is None  # taken once
    assert q.due(3.0) == 0.5 and len(q) == 0  # several arrived: the newest applies


def test_a_flood_of_commands_keeps_only_the_newest():
    q = CommandQueue(maxlen=3)
    for i in range(10):
        q.put(float(i), i / 10)
    assert len(q) == 3 and q.due(7.5) == 0.7 and q.due(100.0) == 0.9

"""The estimator after a partition: a backlog ahead of its clock, and a refused telemetry word.

After a partition the plant's reliable streams bring their backlog back, and the samples can
arrive before the node's /clock has caught up with them. The test node plays the plant: it
holds /clock at 0.05 s and sends 3 s of contiguous samples, then telemetry words (one ahead of
the clock, one unusable) and the samples that announce them. Every sample must be estimated,
promptly: the next sample or word of a stream is not held to the lagging clock, and a word
that came and was refused is not waited for (``max_telemetry_wait`` is 2000 samples).
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from mpd_common.ros import topics
from mpd_common.ros.frames import make_frame
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import BottomholeEstimateFrame, BottomholeTelemetry, TopsideFrame
from rosgraph_msgs.msg import Clock

TIMEOUT = 60.0
_VALUES = dict(p_pump=200.0, p_choke=20.0, q_pump=0.01, q_choke=0.013, q_back=0.003, z_c=0.3,
               u_c_held=0.3)


def _frame(first: int, count: int, words: int) -> TopsideFrame:
    steps = list(range(first, first + count))
    columns = {k: [v] * count for k, v in _VALUES.items()}
    return make_frame(TopsideFrame, step=steps, t=[0.01 * k for k in steps], dt=0.01,
                      telemetry_count=[words] * count, **columns)


def _word(sequence: int, arrived: float, p_bit: float = 330.0) -> BottomholeTelemetry:
    m = BottomholeTelemetry(sequence=sequence, p_bit=p_bit, q_bit=0.01)
    m.header.stamp, m.sample_stamp = to_time_msg(arrived), to_time_msg(arrived - 2.0)
    return m


def test_a_backlog_ahead_of_the_clock_and_a_refused_word_are_worked_through(rig, ros,
                                                                            spin_until):
    node, _ = ros
    estimated: list[int] = []
    sub = node.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                   lambda m: estimated.extend(m.step), topics.ESTIMATE.qos)
    diagnostics: list[dict[str, str]] = []  # the estimator's, once its clock runs

    def on_diagnostics(m: DiagnosticArray) -> None:
        if m.status and m.status[0].name == "mpd/estimator" and m.header.stamp.nanosec > 0:
            diagnostics.append({kv.key: kv.value for kv in m.status[0].values})

    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diagnostics,
                             topics.DIAGNOSTICS.qos)
    pub_clock = node.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
    pub_top = node.create_publisher(TopsideFrame, topics.TOPSIDE.name, topics.TOPSIDE.qos)
    pub_words = node.create_publisher(BottomholeTelemetry, topics.TELEMETRY.name,
                                      topics.TELEMETRY.qos)
    r = rig(scenario="paper_integrated")
    r.start_node("estimator")
    spin_until(lambda: pub_top.get_subscription_count() >= 1
               and pub_words.get_subscription_count() >= 1
               and pub_clock.get_subscription_count() >= 1
               and sub.get_publisher_count() >= 1, "the estimator matched", TIMEOUT)
    spin_until(lambda: "estimator ready" in r.log("estimator"), "the estimator ready", TIMEOUT)
    # until the estimator's clock stands at 0.05 s (a message sent before its side of the
    # match would be lost), then a moment for the other matches to settle
    spin_until(lambda: pub_clock.publish(Clock(clock=to_time_msg(0.05))) or diagnostics,
               "the estimator's clock at 0.05 s (its diagnostics)", TIMEOUT)
    settled = time.monotonic() + 0.5
    spin_until(lambda: time.monotonic() > settled, "the matches to settle")

    # word 0 at 0.5 s, then 3 s of samples in frames of 5 (up to 2.95 s ahead of the clock)
    pub_words.publish(_word(0, 0.5))
    for first in range(0, 300, 5):
        pub_top.publish(_frame(first, 5, 1))
    spin_until(lambda: len(estimated) >= 300, "the 300 samples estimated", TIMEOUT)
    assert estimated[:300] == list(range(300))
    assert "ahead of the clock" not in r.log("estimator"), r.log("estimator")

    # word 1 arrived at 3.0 s (2.95 s ahead of the clock: the next word), word 2 is unusable
    # (p_bit NaN: refused), word 3 jumps ahead of the clock (not the next one: refused)
    pub_words.publish(_word(1, 3.0))
    pub_words.publish(_word(2, 3.1, p_bit=math.nan))
    pub_words.publish(_word(4, 9.0))
    for first in range(300, 320, 5):
        pub_top.publish(_frame(first, 5, 3))
    spin_until(lambda: len(estimated) >= 320, "the samples announcing words 1 and 2", TIMEOUT)
    assert estimated == list(range(320))
    log = r.log("estimator")
    assert "rejected telemetry word 2: p_bit = nan" in log and "never arrived" not in log, log
    counts = ("mpd/telemetry accepted", "mpd/telemetry rejected", "mpd/topside rejected")
    spin_until(lambda: [diagnostics[-1].get(k) for k in counts] == ["2", "2", "0"],
               "words 0 and 1 taken, 2 and 4 refused (diagnostics)", TIMEOUT)

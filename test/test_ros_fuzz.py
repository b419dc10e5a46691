"""Fuzzing the running nodes: hypothesis-generated bad messages on every input topic.

The rig is paused at t = 5 s (the plant has published sample 499). Every generated message is
bad in exactly one way (a non-finite or out-of-range field, a step that does not match its
stamp, a stamp from the future or the past, a frame whose arrays do not agree); each must be
refused and counted once on
/diagnostics, no node may exit, and nothing non-finite or out of range may be published.
The run then goes on to its end and still reaches the set-point.
"""

import math
import time
from collections import Counter

from diagnostic_msgs.msg import DiagnosticArray
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpd_common.ros import topics
from mpd_common.ros.frames import make_frame, samples
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import (
    BottomholeEstimateFrame,
    BottomholeTelemetry,
    ChokeCommand,
    RigStatus,
    TopsideFrame,
)
from mpd_rig.cli.ros_client import set_parameters
from mpd_rig.timeseries import read_csv
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

TIMEOUT = 120.0
MARK = "fuzz"  # marks the test's own messages (a late subscriber may still get them)
STEP, T = 500, 5.0  # the next sample: the plant pauses before publishing it
BAD = st.sampled_from([math.nan, math.inf, -math.inf, -1e9, 1e9])
# (step, stamp) pairs that fail the order and time checks, whatever the fields
BAD_TIMING = st.sampled_from([(10**7, T), (100, 1.0), (100_000, 1000.0), (STEP, 7.3)])


def _topside(field, value, timing):
    fields = dict(p_pump=200.0, p_choke=20.0, q_pump=0.01, q_choke=0.013, q_back=0.003,
                  z_c=0.3, u_c_held=0.3, telemetry_count=0)
    step, t = (STEP, T) if timing is None else timing
    if timing is None and field != "shape":
        fields[field] = value
    columns = {k: [v] for k, v in fields.items()}
    if field == "shape":  # one sample too many in one array
        columns["q_choke"] = [0.013, 0.013]
    return make_frame(TopsideFrame, step=[step], t=[t], dt=0.01, **columns)


def _estimate(field, value, timing):
    step, t = (STEP, T) if timing is None else timing
    fields = dict(p_choke=20.0, p_bit_est=330.0, q_bit_est=0.01, zeta_est=0.0, q_bit_hat=0.01,
                  zeta_hat=0.0, p_pump_err=0.0, q_bit_residual=0.0, p_bit_correction=0.0,
                  telemetry_age=math.nan, valid=True)
    if timing is None:
        fields[field] = value
    columns = {k: [v] for k, v in fields.items()}
    if not math.isfinite(value) and value < 0:  # a frame without samples
        columns = {k: [] for k in columns}
        return make_frame(BottomholeEstimateFrame, step=[], t=[], status=MARK, **columns)
    return make_frame(BottomholeEstimateFrame, step=[step], t=[t], status=MARK, **columns)


def _command(value, timing):
    m = ChokeCommand(step=STEP - 1, u_c=value, law=MARK)
    if timing is not None:
        m.step, m.u_c = timing[0], 0.3
    m.header.stamp = to_time_msg((STEP - 1) * 0.01 if timing is None else timing[1])
    return m


def _telemetry(value, which):
    m = BottomholeTelemetry(sequence=0, p_bit=330.0, q_bit=0.01)
    m.header.stamp, m.sample_stamp = to_time_msg(4.0), to_time_msg(1.0)
    if which == "p_bit":
        m.p_bit = value
    elif which == "order":
        m.sample_stamp = to_time_msg(4.5 + abs(value) % 1.0 + 0.01 if math.isfinite(value)
                                     else 4.9)
    else:
        m.sequence = 1000
    return m


def bad_messages():
    """(topic, node that must refuse it, message)."""
    timing = st.one_of(st.none(), BAD_TIMING)
    topside = st.builds(lambda f, v, tm: (topics.TOPSIDE.name, "estimator", _topside(f, v, tm)),
                        st.sampled_from(["p_pump", "p_choke", "q_pump", "q_choke", "q_back",
                                         "z_c", "shape"]), BAD, timing)
    estimate = st.builds(lambda f, v, tm: (topics.ESTIMATE.name, "controller",
                                           _estimate(f, v, tm)),
                         st.sampled_from(["p_bit_est", "p_choke"]), BAD, timing)
    command = st.builds(lambda v, tm: (topics.COMMAND.name, "plant", _command(v, tm)),
                        st.one_of(BAD, st.sampled_from([-0.5, 1.5])), timing)
    telemetry = st.builds(lambda v, w: (topics.TELEMETRY.name, "estimator", _telemetry(v, w)),
                          BAD, st.sampled_from(["p_bit", "order", "sequence"]))
    return st.one_of(topside, estimate, command, telemetry)


def test_fuzzed_messages_into_running_nodes_are_refused_and_counted(rig, ros, spin_until):
    node, executor = ros
    status, diag, estimates, commands = [], {}, [], []
    node.create_subscription(RigStatus, topics.RIG_STATUS.name, status.append,
                             topics.RIG_STATUS.qos)

    def on_diag(msg):
        for s in msg.status:
            diag[s.name] = {kv.key: kv.value for kv in s.values}

    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diag,
                             topics.DIAGNOSTICS.qos)
    pubs = {t.name: node.create_publisher(m, t.name, t.qos) for t, m in (
        (topics.TOPSIDE, TopsideFrame), (topics.ESTIMATE, BottomholeEstimateFrame),
        (topics.COMMAND, ChokeCommand), (topics.TELEMETRY, BottomholeTelemetry))}
    r = rig(scenario="paper_integrated",
            params={"plant": {"pause_at": T, "duration": 30.0}})
    r.start_rig()

    spin_until(lambda: status and status[-1].paused, "the pause at 5 s")
    spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()),
               "the rig's subscriptions")
    sent = Counter()

    @settings(max_examples=150, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(bad_messages())
    def publish(case):
        topic, who, msg = case
        pubs[topic].publish(msg)
        sent[(who, topic)] += 1
        executor.spin_once(timeout_sec=0.0)

    publish()
    pubs[topics.TOPSIDE.name].publish(_topside("shape", 0.0, None))  # one ragged frame for sure
    sent[("estimator", topics.TOPSIDE.name)] += 1

    def counted():
        return all(diag.get(f"mpd/{who}", {}).get(f"{topic} rejected") == str(n)
                   for (who, topic), n in sent.items())

    deadline = time.monotonic() + TIMEOUT
    while not counted():
        assert time.monotonic() < deadline, f"rejections {dict(sent)}, /diagnostics: {diag}"
        executor.spin_once(timeout_sec=0.05)
    for name in ("plant", "estimator", "controller", "monitor"):
        assert r.alive(name), r.log(name)[-2000:]
    # from here on, only the rig's own output: the fuzzing publishers go (with their history)
    for pub in pubs.values():
        node.destroy_publisher(pub)
    node.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name,
                             lambda f: estimates.extend((f.status, e) for e in samples(f)),
                             topics.ESTIMATE.qos)
    node.create_subscription(ChokeCommand, topics.COMMAND.name, commands.append,
                             topics.COMMAND.qos)
    client = AsyncParameterClient(node, "plant")
    assert client.wait_for_services(timeout_sec=TIMEOUT)
    set_parameters(executor, client, [Parameter("paused", value=False)], TIMEOUT, "plant")
    spin_until(lambda: not r.alive("plant"), "the end of the run")
    assert r.wait("plant", 1.0) == 0, r.log("plant")[-2000:]
    assert r.alive("estimator") and r.alive("controller")
    # the monitor refused the malformed frames (a ragged one used to end it, and with it a
    # run_rig.sh rig) and wrote every sample of the run
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-2000:]
    assert len(read_csv(r.workdir / "timeseries.csv")["t"]) == 3001
    assert "messages refused, not in the time series" in r.log("monitor")
    estimates = [e for status, e in estimates if status != MARK]
    commands = [c for c in commands if c.law != MARK]
    assert estimates and commands
    for e in estimates:
        assert not e["valid"] or (math.isfinite(e["p_bit_est"]) and math.isfinite(e["q_bit_est"]))
    for c in commands:
        assert math.isfinite(c.u_c) and 0.0 <= c.u_c <= 1.0
    late = [e for e in estimates if e["step"] >= 2900 and e["valid"]]
    assert late and abs(late[-1]["p_bit_est"] - 340.0) < 1.0

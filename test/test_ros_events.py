"""Scenario events on every path into a running multi-process rig: parameters, the event
topic and scenario files, and the refusals of bad ones."""

import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mpd_common.ros import topics
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import AppliedChange, RigStatus, ScenarioEvent, TopsideFrame
from mpd_rig.bags.bagio import read_messages
from mpd_rig.cli.ros_client import ask, set_parameters
from mpd_rig.offline.simulation import simulate
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import get_scenario, scenario_path
from mpd_rig.timeseries import read_csv
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message

TIMEOUT = 60.0
STOCK_PUB = Path(__file__).parent / "tools" / "stock_pub_once.py"
DROP = 0.0041666667  # 250 l/min


def scenario_without_events(tmp_path, name):
    data = yaml.safe_load(scenario_path(name).read_text())
    data["events"] = []
    path = tmp_path / f"{name}_no_events.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class RigProbe:
    """The test's own node: rig status, applied changes, the event topic, parameter sets."""

    def __init__(self, ros):
        self.node, self.executor = ros
        self.status = None
        self.changes = []
        self.node.create_subscription(RigStatus, topics.RIG_STATUS.name, self._status,
                                      topics.RIG_STATUS.qos)
        for topic in (topics.APPLIED, topics.REFUSED):  # applied and refused, in arrival order
            self.node.create_subscription(AppliedChange, topic.name, self.changes.append,
                                          topic.qos)
        # subscribing to the top-side stream makes the plant wait for this node
        self.node.create_subscription(TopsideFrame, topics.TOPSIDE.name, lambda m: None,
                                      topics.TOPSIDE.qos)
        self.events = self.node.create_publisher(ScenarioEvent, topics.EVENTS.name,
                                                 topics.EVENTS.qos)

    def _status(self, msg):
        self.status = msg

    def spin_until(self, predicate, what, timeout=TIMEOUT):
        deadline = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            self.executor.spin_once(timeout_sec=0.05)

    def wait_paused(self):
        self.spin_until(lambda: self.status is not None and self.status.paused, "the pause")
        return self.status.sim_time

    def set(self, node, **values):
        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=TIMEOUT)
        change = [Parameter(k, value=v) for k, v in values.items()]
        return set_parameters(self.executor, client, change, TIMEOUT, node)

    def get(self, node, name):
        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=TIMEOUT)
        (value,) = ask(self.executor, lambda: client.get_parameters([name]), TIMEOUT,
                       node).values
        return value

    def publish(self, node, parameter, value, at=0.0, ramp=0.0, source="test"):
        self.spin_until(lambda: self.events.get_subscription_count() >= 1, "the plant")
        msg = ScenarioEvent(node=node, parameter=parameter, value=value, ramp_time=ramp,
                            source=source)
        msg.stamp_apply = to_time_msg(at)
        self.events.publish(msg)

    def change(self, source, timeout=TIMEOUT):
        self.spin_until(lambda: any(c.source == source for c in self.changes),
                        f"the applied change of {source}", timeout)
        return next(c for c in self.changes if c.source == source)


def paused_rig(rig, ros):
    """(probe, rig): paper_integrated paused at 5 s, the probe's subscriptions matched."""
    tester = RigProbe(ros)
    r = rig(scenario="paper_integrated", wait_for=("estimator", "controller", "tester"),
            params={"plant": {"pause_at": 5.0, "duration": 8.0}})
    for node in ("estimator", "controller", "plant"):
        r.start_node(node)
    tester.wait_paused()
    return tester, r


def finish(r, probe):
    probe.spin_until(lambda: not r.alive("plant"), "the end of the run", 240.0)
    assert r.wait("plant", 1.0) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    return read_csv(r.workdir / "timeseries.csv")


def test_pump_drop_by_parameter_and_by_event_equal_the_scenario_file(rig, ros, tmp_path):
    offline = simulate(get_scenario("paper_pump_drop")).data
    base = scenario_without_events(tmp_path, "paper_pump_drop")
    tester = RigProbe(ros)
    wait_for = ("estimator", "controller", "monitor", "tester")

    # 1. a parameter set (what `ros2 param set /plant q_pump 0.0041666667` does) at t = 40 s
    r = rig(sub="by_parameter", scenario=str(base), wait_for=wait_for,
            params={"plant": {"pause_at": 40.0, "duration": 100.0}})
    r.start_rig()
    assert abs(tester.wait_paused() - 40.0) < 1e-6
    (res,) = tester.set("plant", q_pump=DROP)
    assert res.successful, res.reason
    assert tester.set("plant", paused=False)[0].successful
    by_param = finish(r, tester)
    assert np.max(np.abs(by_param["p_bit"] - offline["p_bit"])) < 0.05
    assert by_param["q_pump"][4000] == DROP and by_param["q_pump"][3999] > 0.016
    r.stop_all()

    # 2. an event on the event topic, scheduled for t = 40 s before the run reaches it
    tester.status = None
    r = rig(sub="by_event", scenario=str(base), wait_for=wait_for,
            params={"plant": {"pause_at": 1.0, "duration": 100.0}})
    r.start_rig()
    tester.publish("plant", "q_pump", str(DROP), at=40.0, source="test-event")
    tester.wait_paused()
    tester.spin_until(lambda: "scheduled q_pump = 0.0041666667 at t=40.000s" in r.log("plant"),
                      "the plant to schedule the event")
    assert tester.set("plant", paused=False)[0].successful
    by_event = finish(r, tester)
    assert np.max(np.abs(by_event["p_bit"] - offline["p_bit"])) < 0.05
    applied = tester.change("test-event")
    assert applied.accepted and applied.new_value == "0.0041666667"
    assert applied.header.stamp.sec == 40


def test_bad_events_are_refused_with_reasons_and_good_ones_applied(rig, ros):
    tester, r = paused_rig(rig, ros)
    cases = {
        "unknown-param": ("plant", "q_pmp", "0.01", 0.0, "unknown parameter 'q_pmp'"),
        "past": ("controller", "r", "350.0", 1.0, "in the past"),
        "unknown-node": ("pump", "q_pump", "0.01", 0.0, "unknown node 'pump'"),
        "too-high": ("plant", "q_pump", "0.5", 0.0, "above its maximum"),
        "not-scalar": ("plant", "q_pump", "[1, 2]", 0.0, "not a scalar"),
        "read-only": ("plant", "dt", "0.02", 0.0, "read-only"),
        "ramp-r": ("controller", "r", "350.0", 0.0, "cannot be ramped"),
        "unstable": ("estimator", "gamma_1", "900.0", 0.0, "unstable"),
    }
    for source, (node, param, value, at, _) in cases.items():
        tester.publish(node, param, value, at=at, ramp=2.0 if source == "ramp-r" else 0.0,
                       source=source)
    tester.publish("controller", "r", "345", at=6.0, source="good")
    # as mpd-event publishes (transient local): both subscriptions of the plant get the
    # event, and the second copy is dropped, also for a NaN ramp (NaN != NaN)
    latched = tester.node.create_publisher(ScenarioEvent, topics.EVENTS.name,
                                           topics.EVENTS.latched_qos)
    tester.spin_until(lambda: latched.get_subscription_count() >= 2, "both event subscriptions")
    latched.publish(ScenarioEvent(node="plant", parameter="q_pump", value="0.01",
                                  ramp_time=math.nan, source="nan-ramp"))
    for source, (*_, reason) in cases.items():
        change = tester.change(source)
        assert not change.accepted and reason in change.reason, (source, change.reason)
    assert "ramp_time must be finite" in tester.change("nan-ramp").reason
    deadline = time.monotonic() + 1.0  # a second copy would come within this
    while time.monotonic() < deadline:
        tester.executor.spin_once(timeout_sec=0.05)
    assert [c.source for c in tester.changes].count("nan-ramp") == 1
    # nothing refused changed anything
    assert tester.get("plant", "q_pump").double_value == 0.01
    assert tester.get("estimator", "gamma_1").double_value == 0.8086
    assert tester.set("plant", paused=False)[0].successful
    good = tester.change("good")
    assert good.accepted and good.new_value == "345.0" and abs(
        good.header.stamp.sec + good.header.stamp.nanosec * 1e-9 - 6.0) < 1e-6
    tester.spin_until(lambda: not r.alive("plant"), "the end of the run", 120.0)
    assert r.wait("plant", 1.0) == 0
    tester.spin_until(lambda: tester.get("controller", "r").double_value == 345.0,
                      "the controller's r parameter to follow the event", 10.0)


def test_node_refuses_an_invalid_scenario_file(rig, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: 10\ninitial:\n  plant: {q_pump: 0.5}\n")
    r = rig(scenario=None, params={"plant": {"scenario_file": str(bad)}})
    r.start("plant", [executable("plant_node"), "--ros-args", "-p",
                      f"scenario_file:={bad}"])
    assert r.wait("plant", 60.0) == 2
    assert f"{bad}:4: initial.plant.q_pump: q_pump = 0.5 is above its maximum" in r.log("plant")


def test_a_flood_of_refused_events_keeps_the_applied_history_and_the_log(rig, ros):
    tester, r = paused_rig(rig, ros)
    assert tester.set("controller", r=350.0)[0].successful  # one real change in the history
    tester.spin_until(lambda: any(c.accepted and c.parameter == "r" for c in tester.changes),
                      "the applied change")
    flood = 300  # more refusals than the applied topic's transient-local depth (100)
    for i in range(flood):  # in bursts of 50, within the event and refusal queue depths
        tester.publish("plant", "q_pump", "0.01", ramp=float("nan"), source=f"flood-{i}")
        if i % 50 == 49:
            tester.spin_until(lambda n=i + 1: sum(c.source.startswith("flood")
                                                  for c in tester.changes) == n,
                              "the refusals of a burst")
    refused = [c for c in tester.changes if c.source.startswith("flood")]
    assert all(not c.accepted and "ramp_time must be finite" in c.reason for c in refused)
    assert all(math.isfinite(c.ramp_time) for c in refused)  # nothing non-finite goes out
    late = []  # a subscriber that joins after the flood still gets the applied history
    tester.node.create_subscription(AppliedChange, topics.APPLIED.name, late.append,
                                    topics.APPLIED.qos)
    tester.spin_until(lambda: any(c.parameter == "r" and c.new_value == "350.0" for c in late),
                      "the applied change after the flood")
    assert not any(c.source.startswith("flood") for c in late)
    end = time.monotonic() + 1.2  # past the 1 s log throttle: the next refusal is logged ...
    while time.monotonic() < end:
        tester.executor.spin_once(timeout_sec=0.05)
    tester.publish("plant", "q_pmp", "0.01", source="after")
    tester.change("after")
    tester.spin_until(lambda: "refused plant.q_pmp" in r.log("plant"), "the logged refusal")
    log = r.log("plant")
    lines = log.count("refused plant.q_pump")
    left_out = sum(int(n) for n in re.findall(r"\((\d+) more refused since", log))
    assert 1 <= lines <= 10 and lines + left_out == flood, log  # each one logged or counted


@pytest.mark.wallclock
def test_fifty_once_events_in_a_row_reach_their_nodes_and_the_bag(rig, ros):
    """``ros2 topic pub --once --keep-alive 1`` as the README writes it (a new process that
    publishes on its first match and leaves 1 s later), 50 times in a row, to the plant, the
    estimator and the controller in turn, from the rig's environment (scripts/env.sh): each
    event reaches the node it addresses (its refusal, reported at once by that node, shows
    it), and the bag holds each one, as relayed by the plant, replayable.

    A wall-time deadline: the plant's reader often drops the sample because it has not yet
    matched the new writer, and takes it only when it asks again while the publisher lives.
    With ros2cli's default 0.1 s that repair can come after the publisher has left, on an
    otherwise idle machine too (docs/architecture.md, "The Fast DDS profile")."""
    tester = RigProbe(ros)
    r = rig(scenario="paper_integrated",
            wait_for=("estimator", "controller", "recorder", "tester"),
            params={"plant": {"pause_at": 5.0, "duration": 6.0}})
    r.start_rig(bag="bag")
    tester.wait_paused()
    bad = {"plant": ("q_pump", "0.5", "above its maximum"),
           "estimator": ("gamma_1", "900.0", "unstable"),
           "controller": ("q_pmp", "1.0", "unknown parameter 'q_pmp'")}
    sent = []
    for i in range(50):
        node = ("plant", "estimator", "controller")[i % 3]
        parameter, value, _ = bad[node]
        proc = subprocess.Popen([sys.executable, str(STOCK_PUB), node, parameter, value,
                                 f"stock-{i}", "1.0"], env=r.env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)
        tester.spin_until(lambda p=proc: p.poll() is not None, f"stock publisher {i}")
        assert proc.returncode == 0, proc.stderr.read()
        sent.append((f"stock-{i}", node))
        # the next one once this one's refusal is in, as a user sends a command after the
        # reply to the last one (a lost event waits its 15 s and is counted below)
        deadline = time.monotonic() + 15.0
        while f"stock-{i}" not in {c.source for c in tester.changes} \
                and time.monotonic() < deadline:
            tester.executor.spin_once(timeout_sec=0.05)
    lost = [s for s, _ in sent if s not in {c.source for c in tester.changes}]
    assert not lost, f"{len(lost)} of 50 events did not reach their node: {lost}"
    for source, node in sent:
        (change,) = [c for c in tester.changes if c.source == source]  # each one once
        assert change.node == node and not change.accepted, (source, change)
        assert bad[node][2] in change.reason, (source, change.reason)
    assert "incompatible QoS" not in r.log("plant")
    assert tester.set("plant", paused=False)[0].successful
    assert r.wait("plant", 120.0) == 0, r.log("plant")[-3000:]
    assert r.wait("recorder", 60.0) == 0  # the run's observer: the bag is closed completely
    recorded = [(m.log_time_ns, deserialize_message(m.data, ScenarioEvent))
                for m in read_messages(r.workdir / "bag") if m.topic == "/mpd/relayed_events"]
    assert [(e.source, e.node) for _, e in recorded] == sent
    assert all(t == 5_000_000_000 for t, _ in recorded)  # taken by the plant paused at 5 s
    assert not any(m.topic == "/mpd/events" for m in read_messages(r.workdir / "bag"))
    # replayed, the relayed events go out again as recorded
    replayed = []
    tester.node.create_subscription(ScenarioEvent, topics.RELAYED_EVENTS.name,
                                    lambda m: replayed.append(m.source),
                                    topics.RELAYED_EVENTS.live_qos)
    replay = r.start("replay", [executable("mpd-replay"), "bag", "--topics",
                                "/mpd/relayed_events", "--wait-for", "tester", "--rate", "100"])
    tester.spin_until(lambda: replay.poll() is not None and len(replayed) >= 50,
                      "the replay of the events")
    assert replay.returncode == 0 and replayed == [s for s, _ in sent]

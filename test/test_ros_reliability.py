"""Reliability of the running rig: top-side outage, telemetry outage, killed and restarted nodes.

Each test runs the three node processes (lock-step) and watches alarms, commands and status
from a test node; the chaos test also records a bag and checks it is complete.
"""

import math
import signal
import time

import numpy as np
import pytest
from mpd_common.ros import topics
from mpd_common.ros.time import from_time_msg
from mpd_interfaces.msg import (
    Alarm,
    BottomholeTelemetry,
    ChokeCommand,
    RigStatus,
    TopsideFrame,
)
from mpd_rig.bags.bagio import read_messages
from mpd_rig.cli.ros_client import set_parameters
from mpd_rig.observers.assembly import read_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import read_csv
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message

# outages and restarts are timed on the wall clock (time_scale while a node is gone)
pytestmark = pytest.mark.wallclock

RUN_TIMEOUT = 300.0  # wall s for one run on a loaded 2-core machine
HOLD = ChokeCommand.MODE_HOLD


class Watch:
    """A test node's view of the rig: alarms, commands, status, telemetry arrivals."""

    def __init__(self, ros, spin_until):
        self.node, self.executor = ros
        self.spin_until = spin_until
        self.alarms: list[Alarm] = []
        self.commands: list[ChokeCommand] = []
        self.status: list[RigStatus] = []
        self.telemetry: list[float] = []
        n = self.node
        n.create_subscription(Alarm, topics.ALARMS.name, self.alarms.append, topics.ALARMS.qos)
        n.create_subscription(ChokeCommand, topics.COMMAND.name, self.commands.append,
                              topics.COMMAND.qos)
        n.create_subscription(RigStatus, topics.RIG_STATUS.name, self.status.append,
                              topics.RIG_STATUS.qos)
        n.create_subscription(BottomholeTelemetry, topics.TELEMETRY.name,
                              lambda m: self.telemetry.append(from_time_msg(m.header.stamp)),
                              topics.TELEMETRY.qos)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def paused_at(self, t):
        s = self.status[-1] if self.status else None
        return s is not None and s.paused and abs(s.sim_time - t) < 0.005

    def set_plant(self, **values):
        client = AsyncParameterClient(self.node, "plant")
        assert client.wait_for_services(timeout_sec=60.0)
        change = [Parameter(k, value=v) for k, v in values.items()]
        assert all(r.successful for r in set_parameters(self.executor, client, change, 60.0,
                                                         "plant"))

    def raised(self, node, code):
        return [from_time_msg(a.header.stamp) for a in self.alarms
                if a.node == node and a.code == code and a.active]

    def cleared(self, node, code):
        return [from_time_msg(a.header.stamp) for a in self.alarms
                if a.node == node and a.code == code and not a.active]


def run_watched(rig, watch, scenario, bag=None, **plant):
    # one observer: the recorder of a recorded run, else the monitor
    wait = ("estimator", "controller", "recorder" if bag else "monitor")
    plant.setdefault("duration", float(get_scenario(scenario).duration))
    r = rig(scenario=scenario, wait_for=wait, params={"plant": plant})
    r.start_rig(bag=bag)
    return r


def finish(r, watch):
    watch.spin_until(lambda: not r.alive("plant"), "the end of the run", RUN_TIMEOUT)
    assert r.wait("plant", 1.0) == 0, r.log("plant")[-3000:]
    observer = "recorder" if "recorder" in r.procs else "monitor"
    assert r.wait(observer, 60.0) == 0, r.log(observer)[-2000:]
    watch.spin_for(0.5)
    return read_csv(r.workdir / "timeseries.csv")


def test_topside_outage_holds_the_choke_and_recovers_bumplessly(rig, ros, spin_until):
    watch = Watch(ros, spin_until)
    r = run_watched(rig, watch, "topside_dropout", time_scale=5.0)
    ros_data = finish(r, watch)
    # the estimator and the controller noticed (1 s of sim time without samples) and cleared:
    # the controller once the estimator's warm-up after the gap is over (warmup_time, 2 s)
    for node, code, back in (("estimator", "topside_stale", 65.0),
                             ("controller", "feedback_stale", 67.0),
                             ("controller", "safe_hold", 67.0),
                             ("plant", "topside_dropout", 65.0)):
        # (on a loaded machine a frame can sit in a queue past the timeout while the plant
        # runs on in real time: a second raise and clear inside the outage is allowed, none
        # outside it)
        raised, cleared = watch.raised(node, code), watch.cleared(node, code)
        assert raised and len(raised) == len(cleared), (node, code, raised, cleared)
        t_on, t_off = raised[0], cleared[-1]
        assert 60.0 <= t_on <= 61.3 and back <= t_off <= back + 0.2, (node, code, t_on, t_off)
        assert all(60.0 <= t <= back + 0.2 for t in raised + cleared), (raised, cleared)
    # while held, every command is the last valid opening
    last_valid = [c for c in watch.commands if from_time_msg(c.header.stamp) < 60.0][-1]
    held = [c for c in watch.commands if c.mode == HOLD]
    assert len(held) >= 4 and {c.u_c for c in held} == {last_valid.u_c}
    # no bump: p_bit stays at the set-point through the outage (settled to 0.006 bar from
    # 55 s), as in the offline run of the scenario
    late = ros_data["t"] >= 55.0
    assert np.max(np.abs(ros_data["p_bit"][late] - 340.0)) < 0.02
    # the loop is back in step after the outage, as offline to the last bit: the plant
    # waits again for every command and applies it from the sample it answers. A return
    # from the hold that comes after the instant it announces is caught up on the held
    # opening, which the controller repeats until its estimate is valid again (2 s sim,
    # 0.4 s wall at x5: a return later than that would apply new openings late)
    offline = simulate(get_scenario("topside_dropout")).data
    for name in ("p_bit", "u_c"):
        assert np.array_equal(ros_data[name], offline[name], equal_nan=True), name
    assert "command_stale" not in {a.code for a in watch.alarms}


def test_telemetry_outage_during_a_connection_is_normal(rig, ros, spin_until):
    watch = Watch(ros, spin_until)
    r = run_watched(rig, watch, "connection")
    ros_data = finish(r, watch)
    arrivals = np.asarray(watch.telemetry)
    assert len(arrivals) > 10 and np.max(np.diff(arrivals)) > 100.0, "telemetry was not lost"
    assert not [a for a in watch.alarms if a.code in ("topside_stale", "feedback_stale",
                                                       "safe_hold", "command_stale")]
    assert not np.isnan(ros_data["p_bit_est"]).any() and not (ros_data["mode"] == HOLD).any()
    offline = simulate(get_scenario("connection")).data
    assert np.max(np.abs(ros_data["p_bit"] - offline["p_bit"])) < 0.05
    assert np.max(np.abs(ros_data["p_bit"] - 320.0)) < 2.0


def _kill_and_restart(r, watch, node, at, label):
    watch.set_plant(pause_at=at)
    watch.spin_until(lambda: watch.paused_at(at), f"the pause at {at} s")
    r.stop(node, signal.SIGKILL)
    watch.set_plant(paused=False)
    # the node stays gone until the plant has held the command for the frame it no longer
    # answers (command_stale at that sample): started during the pause, a restart that comes
    # up before the pause ends answers the re-sent frame in time and no hold is ever seen
    watch.spin_until(lambda: at in watch.raised("plant", "command_stale"), f"the hold at {at} s")
    r.start_node(node, label=label)


def test_killed_and_restarted_estimator_and_controller_rejoin_during_the_pump_drop(
        rig, ros, spin_until):
    watch = Watch(ros, spin_until)
    # while a node is gone the plant holds the command and runs at time_scale: 0.1 keeps the
    # uncontrolled stretch short in sim time however long a restart takes on this machine
    r = run_watched(rig, watch, "paper_pump_drop", bag="bag", command_timeout=1.0,
                    time_scale=0.1)
    watch.spin_until(lambda: watch.status and watch.status[-1].running, "the start")
    _kill_and_restart(r, watch, "estimator", 35.0, "estimator2")
    _kill_and_restart(r, watch, "controller", 41.0, "controller2")
    ros_data = finish(r, watch)  # the recorder wrote the time series, closed the bag, ended
    assert "messages on" in r.log("recorder"), r.log("recorder")
    for label in ("estimator2", "controller2"):
        assert r.alive(label), r.log(label)[-2000:]
    # the plant held the command while each node was gone, and the loop came back
    raised, cleared = watch.raised("plant", "command_stale"), watch.cleared("plant",
                                                                            "command_stale")
    # (a restarted controller may need a second, short hold while it catches up)
    assert raised[0] == 35.0 and 41.0 in raised and len(cleared) == len(raised) <= 4, (
        raised, cleared)
    assert all(on < off for on, off in zip(raised, cleared, strict=True))
    assert cleared[-1] < 50.0
    # the restarted nodes started from the current state: p_bit within a band of the set-point
    t, p_bit = ros_data["t"], ros_data["p_bit"]
    after = t >= 30.0
    assert np.max(np.abs(p_bit[after] - 340.0)) < 6.0, np.max(np.abs(p_bit[after] - 340.0))
    assert np.max(np.abs(p_bit[t >= 80.0] - 340.0)) < 1.0
    # the bag is complete: every plant sample once, in order, through both restarts
    bag = r.workdir / "bag"
    steps = [step for m in read_messages(bag, ["/mpd/topside"])
             for step in deserialize_message(m.data, TopsideFrame).step]
    unique = sorted(set(steps))
    assert unique == list(range(len(unique))) and len(unique) == len(t)
    columns, _ = read_run(bag)
    assert np.array_equal(columns["p_bit"], p_bit)
    assert not any(math.isnan(v) for v in columns["q_bit"])

"""The rig across hosts: plant, estimator and controller in three network namespaces joined by
veth pairs and a bridge (test/hosts/netlab.py), discovery by unicast static peers, UDPv4 only
(namespaces share /dev/shm: Fast DDS shared memory would bypass the links), the reliable
heartbeat of mpd-hosts-env's profile. The monitor and the recorder run on the plant's host.

Faults are nftables rules inside the namespaces (this kernel has no netem); their drop
counters prove that they bit. The fault-free reference is the offline run of the same
scenario, which the single-host lock-step run equals exactly (test_rig_ros).
"""

import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from mpd_common.ros.time import from_time_msg
from mpd_interfaces.msg import Alarm, ChokeCommand, TopsideFrame
from mpd_rig.bags.bagio import read_messages
from mpd_rig.observers.assembly import read_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.processes.hosts import host_env, profile_xml
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import read_csv
from rclpy.serialization import deserialize_message

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "hosts"))
import netlab  # noqa: E402

# free-running across hosts, where a late sample costs accuracy
pytestmark = pytest.mark.wallclock

AGENT = HERE / "hosts" / "fault_agent.py"
SCENARIO = "paper_pump_drop"
RUN_TIMEOUT = 300.0  # wall s for one run on a loaded 2-core machine
NODES = ("plant", "estimator", "controller")


@pytest.fixture
def lab():
    """Three hosts on one bridge, removed at the end; without namespaces the test skips
    (fails under CI=true: CI must run it)."""
    reason = netlab.missing()
    if reason:
        if os.environ.get("CI") == "true":
            pytest.fail(f"network namespaces are needed under CI: {reason}")
        pytest.skip(reason)
    with netlab.NetLab(NODES, tag=f"mpd{os.getpid() % 10000}{os.urandom(2).hex()}") as made:
        yield made


def start_across(rig, lab, tmp_path, faults=(), **plant):
    """The rig with one node per host (the recorder and the fault agent on the plant's);
    ``faults``: the agent's schedule."""
    profile = tmp_path / "fastdds.xml"
    profile.write_text(profile_xml())
    on_plant = lab.prefix("plant")
    hosts = {"plant": on_plant, "recorder": on_plant, "faults": on_plant,
             "estimator": lab.prefix("estimator"), "controller": lab.prefix("controller")}
    env = host_env(list(lab.address.values()), profile)
    plant.setdefault("duration", float(get_scenario(SCENARIO).duration))
    r = rig(scenario=SCENARIO, params={"plant": plant}, hosts=hosts, env=env,
            wait_for=("estimator", "controller", "recorder"))
    if faults:
        (tmp_path / "faults.json").write_text(json.dumps(list(faults)))
        r.start("faults", [sys.executable, str(AGENT), str(tmp_path / "faults.json"),
                           str(tmp_path / "applied.json")])
    r.start_rig(bag="bag")
    return r


def finish(r):
    """Wait for the end of the run; the time series, the bag's top-side frames, its alarms."""
    assert r.wait("plant", RUN_TIMEOUT) == 0, r.log("plant")[-3000:]
    # the run's one observer: it wrote the time series and closed the bag
    assert r.wait("recorder", 60.0) == 0, r.log("recorder")[-3000:]
    for node in ("estimator", "controller"):
        assert r.alive(node), f"{node} died:\n{r.log(node)[-3000:]}"
    bag = r.workdir / "bag"
    frames = [deserialize_message(m.data, TopsideFrame)
              for m in read_messages(bag, ["/mpd/topside"])]
    alarms = [deserialize_message(m.data, Alarm) for m in read_messages(bag, ["/mpd/alarms"])]
    return read_csv(r.workdir / "timeseries.csv"), frames, alarms


def assert_bag_complete(r, frames, data):
    """Nothing lost from the bag on the plant's host: every plant sample once, in order, and
    the recorded run is the time series'. A frame may repeat only as the plant's re-send while
    it waits for the first command (lock-step start, also free-running; it logs each)."""
    kept = [f for i, f in enumerate(frames) if i == 0 or f != frames[i - 1]]
    resent = [f.step[-1] for i, f in enumerate(frames) if i and f == frames[i - 1]]
    log = r.log("plant")
    for step in resent:
        assert f"re-sending the frame of sample {step} " in log, f"frame {step} repeated"
    steps = [s for f in kept for s in f.step]
    assert steps == list(range(len(data["t"]))), "top-side samples lost or repeated in the bag"
    columns, _ = read_run(r.workdir / "bag")
    assert np.array_equal(columns["p_bit"], data["p_bit"])
    assert not any(math.isnan(v) for v in columns["q_bit"])


def offline_p_bit(n):
    return simulate(get_scenario(SCENARIO)).data["p_bit"][:n]


def test_lockstep_across_hosts_is_the_single_host_run(lab, rig, tmp_path):
    for host in NODES:
        lab.nft(host, netlab.traffic())
    r = start_across(rig, lab, tmp_path)
    data, frames, _ = finish(r)
    offline = simulate(get_scenario(SCENARIO)).data
    assert len(data["t"]) == len(offline["t"])
    assert np.max(np.abs(data["p_bit"] - offline["p_bit"])) == 0.0  # bit-identical
    assert_bag_complete(r, frames, data)
    # the samples crossed the links (UDP in on every host's eth0: about 20 frames per sim s
    # for the estimator alone), and discovery was unicast (no multicast sent)
    seen = {host: lab.counters(host) for host in NODES}
    for host in NODES:
        assert seen[host]["link"] > 20 * 100.0, seen
        assert seen[host]["multicast"] == 0, seen


def test_five_percent_loss_on_every_link(lab, rig, tmp_path):
    for host in NODES:
        lab.nft(host, netlab.loss(5))
    # free-running, where a lost sample costs time: x5, through the pump drop at 40 s
    # (reliable repair after a 50 ms heartbeat keeps up; with Fast DDS's default 3 s
    # heartbeat p_bit left by 30-37 bar)
    r = start_across(rig, lab, tmp_path, time_mode="free", time_scale=5.0, duration=60.0)
    data, frames, _ = finish(r)
    dropped = {host: lab.counters(host)["loss"] for host in NODES}
    assert all(n > 0 for n in dropped.values()), dropped
    # bound: p_bit within 2 bar of the fault-free run at every sample (measured: 0.23 bar)
    assert len(data["t"]) == 6001
    assert np.max(np.abs(data["p_bit"] - offline_p_bit(len(data["t"])))) < 2.0
    assert not np.isnan(data["p_bit_est"]).any() and not np.isnan(data["u_c"]).any()
    assert_bag_complete(r, frames, data)


def _times(alarms, node, code, active):
    return [from_time_msg(a.header.stamp) for a in alarms
            if a.node == node and a.code == code and a.active == active]


def test_cut_controller_and_partitioned_estimator_rejoin(lab, rig, tmp_path):
    cut_at, partition_at, length, scale = 20.0, 30.0, 5.0, 4.0
    plant_ns, est_ns = lab.ns("plant"), lab.ns("estimator")
    faults = [
        {"t": cut_at, "ns": plant_ns, "script": netlab.cut(lab.address["controller"])},
        {"t": cut_at + length, "ns": plant_ns, "script": netlab.remove("cut"),
         "read": "mpd_cut"},
        {"t": partition_at, "ns": est_ns, "script": netlab.partition()},
        {"t": partition_at + length, "ns": est_ns, "script": netlab.remove("partition"),
         "read": "mpd_partition"},
    ]
    # x4 and a 0.5 s (wall) command_timeout: the 5 s cut (1.25 s wall) outlasts it; both
    # faults at the set-point, before the pump drop
    r = start_across(rig, lab, tmp_path, faults, time_mode="free", time_scale=scale,
                     command_timeout=0.5, duration=40.0)
    data, frames, alarms = finish(r)
    assert r.wait("faults", 30.0) == 0, r.log("faults")
    applied = json.loads((tmp_path / "applied.json").read_text())
    assert applied[1]["counters"]["cut"] > 0 and applied[3]["counters"]["partition"] > 0

    # the cut: the plant held the last command, raised command_stale within command_timeout
    # (0.5 s wall = 2 sim s) and cleared it when the commands came back
    (raised,) = _times(alarms, "plant", "command_stale", True)
    (cleared,) = _times(alarms, "plant", "command_stale", False)
    assert cut_at < raised <= cut_at + 2.5 and cut_at + length < cleared <= cut_at + length + 1
    # the partition: the controller lost its feedback and held the opening (safe hold)
    holds = _times(alarms, "controller", "safe_hold", True)
    assert any(partition_at < t <= partition_at + 2.0 for t in holds), holds
    assert _times(alarms, "controller", "safe_hold", False)

    # every alarm raised was cleared, raise and clear alternating in the bag's stamp order
    # (after the partition the nodes work through a backlog of older samples: a clear is
    # stamped no earlier than its raise, or the bag would show an alarm that never cleared)
    for key in {(a.node, a.code) for a in alarms}:
        states = [a.active for a in alarms if (a.node, a.code) == key]
        changes = zip(states, states[1:], strict=False)
        assert not states[-1] and all(x != y for x, y in changes), (key, states)

    # rejoining is bumpless: no step of the controller's command beyond one rate-limited
    # control step (rate_limit 1/s x T 0.05 s), the rejoins included, and the plant applies
    # nothing but its initial opening and those commands. The applied opening may step
    # further where one command was superseded by the next before a sample took it (free-
    # running on a loaded machine: 0.079 at start-up, two control steps in one)
    commands = [deserialize_message(m.data, ChokeCommand)
                for m in read_messages(r.workdir / "bag", ["/mpd/choke_command"])]
    u_c = np.array([c.u_c for c in commands])
    assert np.max(np.abs(np.diff(u_c))) <= 1.0 * 0.05 + 1e-12
    t = np.array([x for f in frames for x in f.t])
    u = np.array([x for f in frames for x in f.u_c_held])
    assert set(u[u != u[0]]) <= set(u_c)
    # after each rejoin the applied opening moves by at most one such step per sample
    # (measured: 0.008 and 0.014)
    step = np.abs(np.diff(u))
    for end in (cut_at + length, partition_at + length):
        after = (t[1:] >= end) & (t[1:] < end + 3.0)
        assert np.max(step[after]) <= 0.05
    # p_bit: within 1 bar of the fault-free run throughout (measured with aggressive_9:
    # 0.58 bar, the held opening while p_bit still settled) and of the set-point over the
    # run's last 2 s (the default settles into ±1 bar of +20 bar in 20 s; measured 0.04 bar
    # at the end)
    assert np.max(np.abs(data["p_bit"] - offline_p_bit(len(data["t"])))) < 1.0
    assert np.max(np.abs(data["p_bit"][data["t"] >= data["t"][-1] - 2.0] - 340.0)) < 1.0
    assert_bag_complete(r, frames, data)

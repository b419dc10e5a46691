"""Recording, reading back with independent readers, replay, re-estimation, crash recovery."""

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mpd_common.ros import topics
from mpd_interfaces.msg import BottomholeEstimate, BottomholeTruth, TopsideMeasurement
from mpd_rig.bagio import read_run
from mpd_rig.launcher import executable
from mpd_rig.scenarios import get_scenario
from mpd_rig.simulation import simulate
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

WAIT = ("estimator", "controller", "monitor", "recorder")


def recorded_run(rig, scenario, sub=""):
    r = rig(sub=sub, scenario=scenario, wait_for=WAIT,
            params={"plant": {"duration": float(get_scenario(scenario).duration)}})
    r.start_rig(bag="bag")
    assert r.wait("plant", 240.0) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0
    r.stop("recorder")  # SIGTERM: the bag is closed completely
    assert "messages on" in r.log("recorder"), r.log("recorder")
    return r, r.workdir / "bag"


def rosbags_read(bag, topic):
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(ts, reader.deserialize(raw, c.msgtype))
                for c, ts, raw in reader.messages(connections=conns)]


def mcap_read(bag, topic):
    with (Path(bag) / "bag_0.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def test_recorded_run_reads_back_identically_with_two_readers(rig):
    r, bag = recorded_run(rig, "paper_steps")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for key in ("version", "storage_identifier", "duration", "starting_time", "message_count",
                "topics_with_message_count", "compression_format", "compression_mode",
                "relative_file_paths", "files", "custom_data", "ros_distro"):
        assert key in meta, key
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    for t in meta["topics_with_message_count"]:
        md = t["topic_metadata"]
        assert md["serialization_format"] == "cdr" and "/msg/" in md["type"]
        assert md["offered_qos_profiles"] and "reliability" in md["offered_qos_profiles"][0]
    steps, control = 15001, 3001
    resent = r.log("plant").count("re-sending sample")  # lock-step re-sends a stalled sample
    assert counts["/mpd/topside"] == steps + resent
    assert counts["/mpd/truth"] == counts["/clock"] == steps
    assert steps <= counts["/mpd/estimate"] <= steps + resent
    assert control <= counts["/mpd/choke_command"] <= control + resent
    assert counts["/mpd/controller_state"] == control
    assert counts["/mpd/applied_changes"] == 2  # the two set-point steps of the scenario
    topside = rosbags_read(bag, "/mpd/topside")
    assert counts["/mpd/telemetry"] == topside[-1][1].telemetry_count > 0
    assert sum(counts.values()) == meta["message_count"]

    a = rosbags_read(bag, "/mpd/truth")
    b = mcap_read(bag, "/mpd/truth")
    assert [ts for ts, _ in a] == [ts for ts, _ in b]
    assert [m.p_bit for _, m in a] == [m.p_bit for _, m in b]
    assert a[5000][0] == 50_000_000_000  # log time = sim time of the sample
    offline = simulate(get_scenario("paper_steps")).data
    assert np.max(np.abs(np.array([m.p_bit for _, m in a]) - offline["p_bit"])) < 0.05
    cmds = mcap_read(bag, "/mpd/choke_command")
    assert sorted({m.step for _, m in cmds}) == list(range(0, 15001, 5))
    data, events = read_run(bag)
    assert events == [50.0, 100.0]
    assert np.max(np.abs(data["p_bit"] - offline["p_bit"])) < 0.05


def test_replay_delivers_the_recorded_sequence(rig, ros, tmp_path):
    r, bag = recorded_run(rig, "paper_integrated", sub="record")
    node, executor = ros
    got = []
    node.create_subscription(BottomholeTruth, topics.TRUTH.name, got.append, topics.TRUTH.qos)
    seen = []
    node.create_subscription(TopsideMeasurement, "replayed/topside", seen.append,
                             topics.TOPSIDE.qos)
    replay = r.start("replay", [executable("mpd-replay"), str(bag), "--rate", "20",
                                "--topics", "/mpd/truth", "/mpd/topside",
                                "--remap", "/mpd/topside:=/replayed/topside",
                                "--start-offset", "10", "--wait-for", "tester"])
    deadline = time.monotonic() + 120.0
    while replay.poll() is None or len(got) < 9001:
        assert time.monotonic() < deadline, r.log("replay")
        executor.spin_once(timeout_sec=0.05)
        if replay.poll() is not None and replay.returncode != 0:
            break
    assert replay.wait() == 0, r.log("replay")
    recorded = rosbags_read(bag, "/mpd/truth")[1000:]
    assert [m.step for m in got] == [m.step for _, m in recorded]
    assert [m.p_bit for m in got] == [m.p_bit for _, m in recorded]
    assert len(seen) == 9001 and seen[0].step == 1000


def test_replay_and_re_estimate_reproduces_the_recorded_estimate(rig, ros):
    """The recipe: replay the plant's topics, run a live estimator with the same settings."""
    r, bag = recorded_run(rig, "telemetry_bias", sub="record")
    node, executor = ros
    live_estimates = []
    node.create_subscription(BottomholeEstimate, topics.ESTIMATE.name, live_estimates.append,
                             topics.ESTIMATE.qos)
    live = rig(sub="replay", scenario="telemetry_bias")
    live.start_node("estimator")
    live.start_recorder("estimate_bag", name="recorder2", topics=["/mpd/estimate"])
    replay = live.start("replay", [executable("mpd-replay"), str(bag), "--rate", "10",
                                   "--topics", "/mpd/topside", "/mpd/telemetry", "--clock",
                                   "--wait-for", "estimator,recorder2,tester"])
    assert replay.wait(timeout=240.0) == 0, live.log("replay")
    deadline = time.monotonic() + 60.0
    while not live_estimates or live_estimates[-1].step < 20000:
        assert time.monotonic() < deadline, live.log("estimator")
        executor.spin_once(timeout_sec=0.05)
    live.stop("recorder2")

    def by_step(messages):  # a sample re-sent in lock-step is answered twice: keep one
        return list({m.step: m for m in messages}.values())

    recorded = by_step(m for _, m in rosbags_read(bag, "/mpd/estimate"))
    again = by_step(m for _, m in rosbags_read(live.workdir / "estimate_bag", "/mpd/estimate"))
    assert len(again) == len(recorded) == 20001
    assert [m.step for m in again] == [m.step for m in recorded]
    assert [m.p_bit_est for m in again] == [m.p_bit_est for m in recorded]
    assert [m.p_bit_correction for m in again] == [m.p_bit_correction for m in recorded]
    assert recorded[-1].p_bit_correction > 1.0  # the telemetry was used


def test_sigkilled_recorder_loses_at_most_a_second_and_recovers(rig, ros):
    node, executor = ros
    latest = []
    node.create_subscription(TopsideMeasurement, topics.TOPSIDE.name,
                             lambda m: latest.append(m.header.stamp.sec + m.header.stamp.nanosec
                                                     * 1e-9), topics.TOPSIDE.qos)
    r = rig(scenario="paper_integrated", wait_for=("estimator", "controller", "recorder",
                                                   "tester"),
            params={"plant": {"time_mode": "free", "time_scale": 1.0, "duration": 60.0}})
    r.start_node("estimator")
    r.start_node("controller")
    r.start_recorder("bag")
    r.start_node("plant")
    deadline = time.monotonic() + 120.0
    while not latest or latest[-1] < 6.0:
        assert time.monotonic() < deadline, r.log("plant")
        executor.spin_once(timeout_sec=0.05)
    t_kill = latest[-1]
    os.killpg(r.procs["recorder"].pid, signal.SIGKILL)
    r.procs["recorder"].wait()
    bag = r.workdir / "bag"
    assert not (bag / "metadata.yaml").exists()  # a killed recorder left no metadata
    out = __import__("subprocess").run([executable("mpd-bag"), "recover", str(bag)],
                                       capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    end = (meta["starting_time"]["nanoseconds_since_epoch"]
           + meta["duration"]["nanoseconds"]) * 1e-9
    assert end >= t_kill - 1.0, (end, t_kill)
    truth = rosbags_read(bag, "/mpd/truth")
    assert [m.step for _, m in truth] == list(range(len(truth)))  # nothing missing before
    assert len(mcap_read(bag, "/mpd/truth")) == len(truth)


@pytest.mark.parametrize("bad", ["missing", "empty"])
def test_recover_refuses_what_is_not_a_bag(tmp_path, bad):
    target = tmp_path / "x"
    if bad == "empty":
        target.mkdir()
    out = __import__("subprocess").run([executable("mpd-bag"), "recover", str(target)],
                                       capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "mpd-bag: error" in out.stderr

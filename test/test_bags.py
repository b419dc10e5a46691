"""Recording, reading back with independent readers, replay, re-estimation, crash recovery."""

import os
import re
import signal
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mpd_common.ros import topics
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import BottomholeEstimateFrame, BottomholeTruthFrame, TopsideFrame
from mpd_l1_controller.designs import PAPER_DESIGN, SCALED_9
from mpd_rig.bags.bagio import BagWriter
from mpd_rig.bags.migrate import is_current
from mpd_rig.observers.assembly import read_run
from mpd_rig.offline.simulation import simulate
from mpd_rig.processes.launcher import executable
from mpd_rig.scenarios import get_scenario
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

WAIT = ("estimator", "controller", "recorder")


def recorded_run(rig, scenario, sub=""):
    r = rig(sub=sub, scenario=scenario, wait_for=WAIT,
            params={"plant": {"duration": float(get_scenario(scenario).duration)}})
    r.start_rig(bag="bag")
    assert r.wait("plant", 240.0) == 0, r.log("plant")[-3000:]
    # the run's one observer: it wrote the time series and closed the bag, and ended with the run
    assert r.wait("recorder", 60.0) == 0, r.log("recorder")[-3000:]
    assert "messages on" in r.log("recorder"), r.log("recorder")
    return r, r.workdir / "bag"


def rosbags_read(bag, topic):
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(ts, reader.deserialize(raw, c.msgtype))
                for c, ts, raw in reader.messages(connections=conns)]


def flat(frames, *fields):
    """(field values...) of every sample of a list of (log time, frame)."""
    return [values for _, f in frames
            for values in zip(*(getattr(f, n) for n in fields), strict=True)]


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
    # one frame per control period: sample 0 alone, then five samples ending at each instant
    steps, control = 15001, 3001
    resent = r.log("plant").count("re-sending the frame")  # lock-step re-sends a stalled one
    assert counts["/mpd/topside"] == control + resent
    assert counts["/mpd/truth"] == control
    assert counts["/clock"] == 1 + 150 / 0.25  # with the first frame at or after each 0.25 s
    assert control <= counts["/mpd/estimate"] <= control + resent
    assert control <= counts["/mpd/choke_command"] <= control + resent
    assert counts["/mpd/controller_state"] == control
    assert counts["/mpd/applied_changes"] == 2  # the two set-point steps of the scenario
    topside = rosbags_read(bag, "/mpd/topside")
    assert counts["/mpd/telemetry"] == topside[-1][1].telemetry_count[-1] > 0
    assert sum(counts.values()) == meta["message_count"]

    a = rosbags_read(bag, "/mpd/truth")
    b = mcap_read(bag, "/mpd/truth")
    assert [ts for ts, _ in a] == [ts for ts, _ in b]
    assert flat(a, "step", "p_bit") == flat(b, "step", "p_bit")
    assert [s for s, in flat(a, "step")] == list(range(steps))
    assert a[1000][0] == 50_000_000_000  # log time = sim time of the frame's newest sample
    assert list(a[1000][1].step) == [4996, 4997, 4998, 4999, 5000]
    offline = simulate(get_scenario("paper_steps")).data
    p_bit = np.array([p for p, in flat(a, "p_bit")])
    assert np.max(np.abs(p_bit - offline["p_bit"])) == 0.0
    cmds = mcap_read(bag, "/mpd/choke_command")
    assert sorted({m.step for _, m in cmds}) == list(range(0, 15001, 5))
    data, events = read_run(bag)
    assert events == [50.0, 100.0]
    assert np.max(np.abs(data["p_bit"] - offline["p_bit"])) < 0.05


@pytest.mark.wallclock
def test_replay_delivers_the_recorded_sequence(rig, ros, tmp_path):
    r, bag = recorded_run(rig, "paper_integrated", sub="record")
    node, executor = ros
    got = []
    node.create_subscription(BottomholeTruthFrame, topics.TRUTH.name, got.append,
                             topics.TRUTH.qos)
    seen = []
    node.create_subscription(TopsideFrame, "replayed/topside", seen.append,
                             topics.TOPSIDE.qos)
    replay = r.start("replay", [executable("mpd-replay"), str(bag), "--rate", "20",
                                "--topics", "/mpd/truth", "/mpd/topside",
                                "--remap", "/mpd/topside:=/replayed/topside",
                                "--start-offset", "10", "--wait-for", "tester"])
    recorded = [(ts, m) for ts, m in rosbags_read(bag, "/mpd/truth") if ts >= 10_000_000_000]
    deadline = time.monotonic() + 120.0
    while replay.poll() is None or len(got) < len(recorded):
        assert time.monotonic() < deadline, r.log("replay")
        executor.spin_once(timeout_sec=0.05)
        if replay.poll() is not None and replay.returncode != 0:
            break
    assert replay.wait() == 0, r.log("replay")
    got = [(None, m) for m in got]
    assert flat(got, "step", "p_bit") == flat(recorded, "step", "p_bit")
    topside = [m for ts, m in rosbags_read(bag, "/mpd/topside") if ts >= 10_000_000_000]
    assert len(seen) == len(topside) and seen[0].step[-1] == 1000


@pytest.mark.wallclock
def test_replay_and_re_estimate_reproduces_the_recorded_estimate(rig, ros):
    """The recipe: replay the plant's topics, run a live estimator with the same settings."""
    r, bag = recorded_run(rig, "telemetry_bias", sub="record")
    node, executor = ros
    live_estimates = []
    node.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name,
                             live_estimates.append, topics.ESTIMATE.qos)
    live = rig(sub="replay", scenario="telemetry_bias")
    live.start_node("estimator")
    live.start_recorder("estimate_bag", name="recorder2", topics=["/mpd/estimate"])
    # x10, as the recipe in docs/recording.md: the replay does not wait for its readers, and at
    # x20 on a loaded machine the estimator once fell 75 s of sim time behind, so far that its
    # top-side queue (2000 frames) overflowed and 295 samples never reached it (two pytest
    # workers; such a loss is now logged: "samples ... never arrived")
    replay = live.start("replay", [executable("mpd-replay"), str(bag), "--rate", "10",
                                   "--topics", "/mpd/topside", "/mpd/telemetry", "--clock",
                                   "--wait-for", "estimator,recorder2,tester"])
    assert replay.wait(timeout=240.0) == 0, live.log("replay")
    deadline = time.monotonic() + 60.0
    while not live_estimates or live_estimates[-1].step[-1] < 20000:
        assert time.monotonic() < deadline, live.log("estimator")
        executor.spin_once(timeout_sec=0.05)
    # the estimator first: at its exit it waits until recorder2 has acknowledged (and been
    # repaired) every estimate; a recorder stopped first may leave repairs undelivered
    assert live.stop("estimator") == 0, live.log("estimator")
    live.stop("recorder2")
    assert "never arrived" not in live.log("estimator"), live.log("estimator")[-3000:]
    assert "LOST" not in live.log("recorder2"), live.log("recorder2")

    def by_step(frames):  # a frame re-sent in lock-step is answered twice: keep one
        samples = flat(frames, "step", "p_bit_est", "p_bit_correction")
        return sorted({s[0]: s for s in samples}.values())

    recorded = by_step(rosbags_read(bag, "/mpd/estimate"))
    again = by_step(rosbags_read(live.workdir / "estimate_bag", "/mpd/estimate"))
    assert len(again) == len(recorded) == 20001
    assert again == recorded  # step, p̄_bit and the telemetry correction, exactly
    assert recorded[-1][2] > 1.0  # the telemetry was used


@pytest.mark.wallclock
def test_sigkilled_recorder_loses_at_most_a_second_and_recovers(rig, ros):
    node, executor = ros
    latest = []
    node.create_subscription(TopsideFrame, topics.TOPSIDE.name,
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
    steps = [s for s, in flat(truth, "step")]
    assert steps == list(range(len(steps)))  # nothing missing before
    assert len(mcap_read(bag, "/mpd/truth")) == len(truth)



@pytest.mark.wallclock
def test_messages_dds_reports_lost_to_the_recorder_are_counted_and_named(rig, ros):
    # a writer that keeps only 10 frames, and a recorder suspended (SIGSTOP, its DDS threads
    # too) while 3000 are published: its transport queue overflows, the writer cannot repair
    # what it dropped, and DDS reports the rest lost
    node, executor = ros
    qos = topics.ESTIMATE.live_qos
    qos.depth = 10
    pub = node.create_publisher(BottomholeEstimateFrame, topics.ESTIMATE.name, qos)
    r = rig()
    r.start_recorder("bag", topics=["/mpd/estimate"])
    deadline = time.monotonic() + 60.0
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline, r.log("recorder")
        executor.spin_once(timeout_sec=0.05)

    def publish(k):
        frame = BottomholeEstimateFrame(step=[k], p_bit_est=[340.0])
        frame.header.stamp = to_time_msg(0.05 * k)
        pub.publish(frame)

    for k in range(5):
        publish(k)
    assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30.0))
    pid = r.procs["recorder"].pid
    os.kill(pid, signal.SIGSTOP)
    try:
        for k in range(5, 3005):
            publish(k)
    finally:
        os.kill(pid, signal.SIGCONT)
    publish(3005)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30.0))
    time.sleep(1.0)  # the recorder takes what it got
    assert r.stop("recorder") == 0
    log = r.log("recorder")
    recorded = [s for s, in flat(rosbags_read(r.workdir / "bag", "/mpd/estimate"), "step")]
    lost = re.search(r"; LOST (\d+) messages on /mpd/estimate \(DDS reported them lost\)", log)
    assert lost, log
    assert int(lost.group(1)) > 0 and len(recorded) < 3006, (lost.group(1), len(recorded))
    assert len(recorded) + int(lost.group(1)) == 3006  # every frame is recorded or counted
    assert recorded == sorted(recorded) and recorded[:5] == list(range(5))
    assert "lost" in log.split("recording")[1].split("mpd-record:")[0]  # logged as it came

#: a bag recorded by the rig before the frame messages (commit 896a928, one message per
#: sample): `run_rig.sh --scenario telemetry_bias --duration 12`
PER_SAMPLE_BAG = Path(__file__).parent / "data" / "per_sample_bag"


def _reads_as_its_offline_run(bag: Path, design: dict, tmp_path: Path) -> None:
    """The bag (12 s of telemetry_bias, recorded with ``design``) reads as the offline run,
    and mpd-kpi and mpd-plot take it."""
    data, _ = read_run(bag)
    offline = simulate(replace(get_scenario("telemetry_bias"), duration=12.0),
                       {"controller": design}).data
    assert len(data["t"]) == len(offline["t"]) == 1201
    for column in ("p_bit", "p_bit_est", "zeta_est", "u_c", "q_pump", "omega_hat"):
        assert np.max(np.abs(data[column] - offline[column])) < 1e-9, column
    for tool, args in (("mpd-kpi", ["--json", str(tmp_path / "kpi.json")]),
                       ("mpd-plot", ["--out", str(tmp_path / "p.png")])):
        out = __import__("subprocess").run([executable(tool), str(bag), *args],
                                           capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr


def _replay_into(live, node: str, bag: Path, replayed: list[str]):
    """Replay ``replayed`` of ``bag`` (x5, its clock) into a live ``node`` of the rig
    ``live``, recording /mpd/estimate in estimate_bag; the rig, once that bag is closed."""
    live.start_node(node)
    live.start_recorder("estimate_bag", topics=["/mpd/estimate"])
    replay = live.start("replay", [executable("mpd-replay"), str(bag), "--rate", "5",
                                   "--topics", *replayed, "--clock",
                                   "--wait-for", f"{node},recorder"])
    assert replay.wait(timeout=240.0) == 0, live.log("replay")
    live.stop("recorder")  # SIGTERM: it takes what is queued, then closes the bag
    return live


def test_a_per_sample_bag_reads_as_the_same_run(tmp_path):
    # recorded with the design that was then the default: the paper's structure
    _reads_as_its_offline_run(PER_SAMPLE_BAG, PAPER_DESIGN, tmp_path)


@pytest.mark.wallclock
def test_a_per_sample_bag_replays_as_frames_into_a_live_estimator(rig):
    """The re-estimate recipe on a bag recorded before the frames: same estimates."""
    live = _replay_into(rig(sub="replay_old", scenario="telemetry_bias"), "estimator",
                        PER_SAMPLE_BAG, ["/mpd/topside", "/mpd/telemetry"])
    again = flat(rosbags_read(live.workdir / "estimate_bag", "/mpd/estimate"),
                 "step", "p_bit_est", "p_bit_correction")
    recorded = [(m.step, m.p_bit_est, m.p_bit_correction)
                for _, m in rosbags_read(PER_SAMPLE_BAG, "/mpd/estimate")]
    again = sorted({s[0]: s for s in again}.values())
    recorded = sorted({s[0]: s for s in recorded}.values())
    assert len(again) == len(recorded) == 1201
    assert again == recorded


#: a bag of frames recorded by the rig before the estimate frame carried p_choke (with the
#: design then the default, aggressive_9): `run_rig.sh --scenario telemetry_bias --duration 12`
FRAME_BAG = Path(__file__).parent / "data" / "frame_bag"
ESTIMATE_TYPE = "mpd_interfaces/msg/BottomholeEstimateFrame"


def _stored_schema(bag: Path, topic: str) -> str:
    with (bag / "bag_0.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    schema_id = next(c.schema_id for c in summary.channels.values() if c.topic == topic)
    return summary.schemas[schema_id].data.decode()


def test_a_frame_bag_recorded_before_p_choke_reads_as_the_same_run(tmp_path):
    # the bag's estimate frames are of the older definition: they are read with it
    assert not is_current(ESTIMATE_TYPE, _stored_schema(FRAME_BAG, "/mpd/estimate"))
    assert is_current("mpd_interfaces/msg/TopsideFrame",
                      _stored_schema(FRAME_BAG, "/mpd/topside"))
    _reads_as_its_offline_run(FRAME_BAG, SCALED_9 | {"gamma_omega": 13.0}, tmp_path)


@pytest.mark.wallclock
def test_an_older_estimate_frame_replays_as_todays_type_which_a_scaled_controller_refuses(rig):
    live = _replay_into(rig(sub="replay_estimate", scenario="telemetry_bias"), "controller",
                        FRAME_BAG, ["/mpd/estimate"])
    fields = ("step", "t", "p_bit_est", "q_bit_est", "zeta_est", "p_bit_correction", "valid")
    recorded = flat(rosbags_read(FRAME_BAG, "/mpd/estimate"), *fields)
    replayed = rosbags_read(live.workdir / "estimate_bag", "/mpd/estimate")
    assert sorted(set(flat(replayed, *fields))) == sorted(set(recorded))
    assert len(recorded) == 1201
    # not in the recording: NaN, one per sample ("not recorded")
    assert all(len(f.p_choke) == len(f.step) and np.isnan(f.p_choke).all() for _, f in replayed)
    # the default L1 (sqrt_dp) needs the measured p_choke: it refuses those, and says why
    assert re.search(r"estimate for step \d+: p_choke = nan is not finite",
                     live.log("controller")), \
        live.log("controller")[-3000:]


def _truth_bag(bag: Path) -> Path:
    """A bag of 200 one-sample truth frames, 50 ms apart (10 s)."""
    writer = BagWriter(bag)
    name = "/" + topics.TRUTH.name  # as a recorder names it
    writer.add_topic(name, "mpd_interfaces/msg/BottomholeTruthFrame")
    for step in range(200):
        msg = BottomholeTruthFrame(step=[step], t=[step * 0.05], p_bit=[340.0], q_bit=[0.01])
        msg.header.stamp = to_time_msg(step * 0.05)
        writer.write(name, serialize_message(msg), round(step * 0.05e9))
    writer.close()
    return bag


def _whole_loops(got: list[tuple[float, int]]) -> None:
    """Every loop that began after the first message came whole."""
    steps = [step for _, step in got]
    starts = [i for i, step in enumerate(steps) if step == 0 and i > 0]
    assert len(starts) >= 3, steps
    for a, b in zip(starts, starts[1:], strict=False):
        assert steps[a:b] == list(range(200)), (steps[a:b][:5], b - a)


@pytest.mark.wallclock
def test_a_looping_replay_hands_a_late_subscriber_the_current_loop_only(rig, ros, tmp_path):
    """The truth keeps a history (TRANSIENT_LOCAL, 2000 frames) for late observers; a loop
    of the replay must not hand one the end of earlier loops before the current one, and a
    subscriber there across a loop's end, with or without history, gets every loop whole."""
    bag = _truth_bag(tmp_path / "loop_bag")  # 1 s a loop at --rate 10
    r = rig(sub="loop")
    replay = r.start("replay", [executable("mpd-replay"), str(bag), "--rate", "10", "--loop"])
    time.sleep(4.5)  # four loops and a half: without a new publisher per loop, 900 in history
    assert replay.poll() is None, r.log("replay")
    node, executor = ros
    late, live = [], []  # (arrival wall time, step): with history, without
    for got, qos in ((late, topics.TRUTH.qos), (live, topics.TRUTH.live_qos)):
        node.create_subscription(BottomholeTruthFrame, topics.TRUTH.name,
                                 lambda m, got=got: got.append((time.monotonic(), m.step[0])),
                                 qos)
    deadline = time.monotonic() + 60.0
    while not late or time.monotonic() < late[0][0] + 4.5:
        assert time.monotonic() < deadline, "no replayed truth came"
        executor.spin_once(timeout_sec=0.05)
    steps = [step for _, step in late]
    assert all(b in (a + 1, 0) for a, b in zip(steps, steps[1:], strict=False)), steps
    # a loop takes 1 s: the history handed at once holds no start of a loop after its first
    # message; every loop start comes a loop after the one before
    wraps = [at for (at, step) in late[1:] if step == 0]
    assert len(wraps) >= 3 and all(b - a > 0.5 for a, b in zip(wraps, wraps[1:],
                                                                 strict=False)), wraps
    _whole_loops(late)
    _whole_loops(live)


def test_a_loop_as_fast_as_possible_waits_for_its_subscribers_to_match(rig, ros, tmp_path):
    """At --rate 0 a loop goes out in one burst right after its publishers are renewed: a
    subscriber without history gets it whole only if the loop waits for it to match."""
    node, executor = ros
    got = []
    node.create_subscription(BottomholeTruthFrame, topics.TRUTH.name,
                             lambda m: got.append((time.monotonic(), m.step[0])),
                             topics.TRUTH.live_qos)
    r = rig(sub="loop_fast")
    replay = r.start("replay", [executable("mpd-replay"), str(_truth_bag(tmp_path / "bag")),
                                "--rate", "0", "--loop", "--wait-for", node.get_name()])
    deadline = time.monotonic() + 60.0
    while sum(1 for _, step in got if step == 0) < 5:
        assert time.monotonic() < deadline and replay.poll() is None, r.log("replay")
        executor.spin_once(timeout_sec=0.01)
    _whole_loops(got)


@pytest.mark.parametrize("bad", ["missing", "empty"])
def test_recover_refuses_what_is_not_a_bag(tmp_path, bad):
    target = tmp_path / "x"
    if bad == "empty":
        target.mkdir()
    out = __import__("subprocess").run([executable("mpd-bag"), "recover", str(target)],
                                       capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "mpd-bag: error" in out.stderr

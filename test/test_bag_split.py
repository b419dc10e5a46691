"""Bags split into several MCAP files by duration or size (like ``ros2 bag record``): writing,
metadata, reading across the files with our reader and independent ones, recovery, CLIs."""

import math
import os
import shutil
from collections import Counter
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mpd_interfaces.msg import AppliedChange
from mpd_rig.bags.bagio import BagError, BagWriter, bag_files, qos_dicts, read_messages, recover
from mpd_rig.cli import bag as bag_cli
from mpd_rig.observers import recorder
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock

CLOCK = ("/clock", "rosgraph_msgs/msg/Clock")
CHANGES = ("/mpd/applied_changes", "mpd_interfaces/msg/AppliedChange")
MS = 1_000_000  # ns


def clock(t_ns: int) -> bytes:
    m = Clock()
    m.clock.sec, m.clock.nanosec = divmod(t_ns, 1_000_000_000)
    return serialize_message(m)


def change(k: int, padding: int = 0) -> bytes:
    return serialize_message(AppliedChange(node="plant", parameter="q_pump",
                                           old_value="x" * padding, new_value=str(k)))


def writer(path: Path, **kwargs) -> BagWriter:
    w = BagWriter(path, flush_period=math.inf, **kwargs)  # no wall-clock flushes: repeatable
    w.add_topic(*CLOCK, qos_dicts([QoSProfile(depth=1)]))
    w.add_topic(*CHANGES)
    return w


def info(bag: Path) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def file_messages(path: Path) -> list[tuple[str, int, bytes]]:
    with path.open("rb") as f:
        return [(c.topic, m.log_time, bytes(m.data))
                for _, c, m in make_reader(f).iter_messages(log_time_order=False)]


def test_split_by_duration_starts_a_file_when_the_next_message_is_past_the_limit(tmp_path):
    w = writer(tmp_path / "bag", max_duration_ns=3000 * MS)
    for k in range(1001):  # 0 .. 10 s every 10 ms
        w.write(CLOCK[0], clock(k * 10 * MS), k * 10 * MS)
    # a finished file keeps no writer (an mcap writer holds its file's chunk indexes)
    assert [f.writer is None for f in w.files] == [True, True, True, False]
    w.close()
    meta = info(tmp_path / "bag")
    names = [f"bag_{i}.mcap" for i in range(4)]
    assert meta["relative_file_paths"] == names
    assert sorted(p.name for p in (tmp_path / "bag").glob("*.mcap")) == sorted(names)
    # a file spans at most 3 s: 0..3.00, 3.01..6.01, 6.02..9.02, 9.03..10.00
    assert [f["message_count"] for f in meta["files"]] == [301, 301, 301, 98]
    assert [f["starting_time"]["nanoseconds_since_epoch"] for f in meta["files"]] == \
        [0, 3010 * MS, 6020 * MS, 9030 * MS]
    assert [f["duration"]["nanoseconds"] for f in meta["files"]] == \
        [3000 * MS, 3000 * MS, 3000 * MS, 970 * MS]
    assert meta["message_count"] == 1001
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 0
    assert meta["duration"]["nanoseconds"] == 10_000 * MS
    assert [len(file_messages(tmp_path / "bag" / n)) for n in names] == [301, 301, 301, 98]


def test_split_by_size_keeps_every_file_near_the_limit(tmp_path):
    limit = 64 * 1024
    w = writer(tmp_path / "bag", max_size=limit)
    for k in range(2000):  # about 400 bytes each: about 800 kB
        w.write(CHANGES[0], change(k, padding=300), k * 10 * MS)
    w.close()
    files = bag_files(tmp_path / "bag")
    assert len(files) >= 10
    sizes = [p.stat().st_size for p in files]
    for size in sizes[:-1]:  # split once past the limit: one message and a summary more
        assert limit <= size <= limit + 8 * 1024, sizes
    assert sizes[-1] <= limit + 8 * 1024
    meta = info(tmp_path / "bag")
    assert [f["path"] for f in meta["files"]] == [p.name for p in files]
    assert sum(f["message_count"] for f in meta["files"]) == meta["message_count"] == 2000


def test_files_are_ordered_by_their_number_without_metadata(tmp_path):
    w = writer(tmp_path / "bag", max_size=4096)
    for k in range(200):
        w.write(CHANGES[0], change(k, padding=300), k * MS)
    w.close()
    listed = [tmp_path / "bag" / p for p in info(tmp_path / "bag")["relative_file_paths"]]
    assert len(listed) > 11 and listed[10].name == "bag_10.mcap"
    assert bag_files(tmp_path / "bag") == listed
    (tmp_path / "bag" / "metadata.yaml").unlink()
    assert bag_files(tmp_path / "bag") == listed  # bag_10 after bag_9, not after bag_1
    assert [m.log_time_ns for m in read_messages(tmp_path / "bag")] == \
        [k * MS for k in range(200)]


def split_bag_out_of_order(path: Path) -> tuple[BagWriter, list[tuple[str, int, bytes]]]:
    """Two topics stamped out of order within files, and a late message in a later file.

    Files of at most 1 s from their earliest message: 0..0.995, 1.005..2.005, 1.5 (the late
    message) and 2.010..2.500, 2.505..3.505, 3.510..3.995 s.
    """
    w = writer(path, max_duration_ns=1000 * MS)
    written = []
    for k in range(400):  # 0 .. 4 s
        for topic, t, data in ((CLOCK[0], k * 10 * MS + 5 * MS, clock(k * 10 * MS + 5 * MS)),
                               (CHANGES[0], k * 10 * MS, change(k))):
            w.write(topic, data, t)
            written.append((topic, t, data))
        if k == 250:  # after a split, e.g. a parameter event stamped with an older time
            w.write(CHANGES[0], change(-1), 1500 * MS + 1)
            written.append((CHANGES[0], 1500 * MS + 1, change(-1)))
    return w, written


def test_read_messages_merges_the_files_in_log_time_order(tmp_path):
    w, written = split_bag_out_of_order(tmp_path / "bag")
    w.close()
    files = bag_files(tmp_path / "bag")
    assert len(files) == 5
    ends = [max(t for _, t, _ in file_messages(p)) for p in files]
    starts = [min(t for _, t, _ in file_messages(p)) for p in files]
    assert ends[1] > starts[2]  # the files overlap: a merge is needed
    got = [(m.topic, m.log_time_ns, m.data) for m in read_messages(tmp_path / "bag")]
    assert Counter(got) == Counter(written) and len(got) == len(written)
    times = [t for _, t, _ in got]
    assert times == sorted(times)
    assert [m.type_name for m in read_messages(tmp_path / "bag", [CLOCK[0]])] == \
        [CLOCK[1]] * 400


def test_an_independent_reader_opens_the_split_bag(tmp_path):
    w, written = split_bag_out_of_order(tmp_path / "bag")
    w.close()
    assert len(info(tmp_path / "bag")["files"]) == 5
    with Reader(tmp_path / "bag") as reader:
        assert reader.message_count == len(written)
        got = Counter((c.topic, t) for c, t, _ in reader.messages())
        assert {c.topic: c.msgtype for c in reader.connections} == dict([CLOCK, CHANGES])
    assert got == Counter((topic, t) for topic, t, _ in written)


def test_each_file_is_a_standalone_mcap_file(tmp_path):
    w, written = split_bag_out_of_order(tmp_path / "bag")
    w.close()
    meta = info(tmp_path / "bag")
    assert len(meta["files"]) == 5
    seen = []
    for entry in meta["files"]:
        with (tmp_path / "bag" / entry["path"]).open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None
            assert summary.statistics.message_count == entry["message_count"]
            assert summary.statistics.message_start_time == \
                entry["starting_time"]["nanoseconds_since_epoch"]
            assert {c.topic for c in summary.channels.values()} == {CLOCK[0], CHANGES[0]}
            assert {s.name for s in summary.schemas.values()} == {CLOCK[1], CHANGES[1]}
            assert reader.get_header().profile == "ros2"
            records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
            assert len(records) == 1
            stored = yaml.safe_load(records[0].metadata["serialized_metadata"])
            assert stored["files"][-1] == entry  # the bag's metadata up to this file
            seen += [(c.topic, m.log_time) for _, c, m in reader.iter_messages()]
    assert Counter(seen) == Counter((topic, t) for topic, t, _ in written)


@pytest.mark.parametrize("last_kept", [True, False])
def test_recover_a_split_bag_whose_last_file_is_cut(tmp_path, last_kept):
    w = writer(tmp_path / "bag", max_duration_ns=1000 * MS)
    per_file: list[list] = []
    for k in range(350):  # 0 .. 3.49 s: four files, the last one open
        t = k * 10 * MS
        w.write(CLOCK[0], clock(t), t)
        if len(w.files) > len(per_file):
            per_file.append([])
        per_file[-1].append((CLOCK[0], t, clock(t)))
        if k == 320:
            w.flush()  # a first chunk of the open file on disk: 3.03 .. 3.20 s
    w.flush()
    assert len(w.files) == len(per_file) == 4
    bag = Path(shutil.copytree(w.path, tmp_path / "killed"))  # as a SIGKILL would leave it
    w.close()  # the complete bag: where the chunks of the last file are
    last = bag / "bag_3.mcap"
    with (tmp_path / "bag" / "bag_3.mcap").open("rb") as f:
        chunks = [(c.chunk_start_offset, c.chunk_length)
                  for c in make_reader(f).get_summary().chunk_indexes]
    assert len(chunks) == 2
    start, length = chunks[1] if last_kept else chunks[0]
    os.truncate(last, start + length // 2)  # cut in the middle of a chunk
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError, match="bag_3.mcap"):
        list(read_messages(bag))

    meta = recover(bag)["rosbag2_bagfile_information"]
    kept = per_file[:3] + ([per_file[3][:18]] if last_kept else [])  # 3.03 .. 3.20 s
    names = [f"bag_{i}.mcap" for i in range(len(kept))]
    assert info(bag) == meta
    assert meta["relative_file_paths"] == names
    assert sorted(p.name for p in bag.iterdir()) == sorted([*names, "metadata.yaml"])
    assert [f["message_count"] for f in meta["files"]] == [len(m) for m in kept]
    for name, expected in zip(names, kept, strict=True):
        assert file_messages(bag / name) == expected
    assert [(m.topic, m.log_time_ns, m.data) for m in read_messages(bag)] == \
        [m for messages in kept for m in messages]
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == sum(map(len, kept))


def test_recover_rewrites_a_complete_split_bag_unchanged(tmp_path):
    w, _ = split_bag_out_of_order(tmp_path / "bag")
    w.close()
    before = {p: file_messages(tmp_path / "bag" / p)
              for p in info(tmp_path / "bag")["relative_file_paths"]}
    meta = recover(tmp_path / "bag")["rosbag2_bagfile_information"]
    assert meta == info(tmp_path / "bag") == w.metadata()["rosbag2_bagfile_information"]
    assert len(before) == 5
    for name, messages in before.items():  # each file, in log-time order (was file order)
        assert file_messages(tmp_path / "bag" / name) == sorted(messages, key=lambda m: m[1])


def test_writer_refuses_negative_limits(tmp_path):
    with pytest.raises(ValueError, match="max_size"):
        BagWriter(tmp_path / "a", max_size=-1)
    with pytest.raises(ValueError, match="max_duration_ns"):
        BagWriter(tmp_path / "b", max_duration_ns=-1)


def test_mpd_bag_info_shows_every_file(tmp_path, capsys):
    w = writer(tmp_path / "bag", max_duration_ns=3000 * MS)
    for k in range(1001):
        w.write(CLOCK[0], clock(k * 10 * MS), k * 10 * MS)
    w.close()
    assert bag_cli.main(["info", str(tmp_path / "bag")]) == 0
    out = capsys.readouterr().out
    assert "Files:       4" in out
    for name, count in (("bag_0", 301), ("bag_1", 301), ("bag_2", 301), ("bag_3", 98)):
        line = next(x for x in out.splitlines() if f"{name}.mcap" in x)
        assert line.split()[-2] == str(count), line
        assert f"{(tmp_path / 'bag' / f'{name}.mcap').stat().st_size} B" in line


def test_mpd_record_passes_the_split_options(monkeypatch):
    made = []
    monkeypatch.setattr(recorder, "Recorder", lambda *a, **kw: made.append((a, kw)))
    monkeypatch.setattr(recorder, "run", lambda factory, argv: factory() or 0)
    assert recorder.main(["b", "--max-bag-duration", "2.5", "--max-bag-size", "1000"]) == 0
    follow = {"csv": None, "quiet": False, "set_point": None, "live": None}  # no time series
    assert made[-1][1] == {"max_duration": 2.5, "max_size": 1000, "controller_state": True,
                           **follow}
    assert recorder.main(["b", "--no-controller-state"]) == 0
    assert made[-1][1] == {"max_duration": 0.0, "max_size": 0, "controller_state": False,
                           **follow}
    assert recorder.main(["b", "--csv", "t.csv", "--quiet"]) == 0
    assert made[-1][1]["csv"] == Path("t.csv") and made[-1][1]["quiet"]


@pytest.mark.parametrize("option,value", [("--max-bag-duration", "-1"),
                                          ("--max-bag-duration", "inf"),
                                          ("--max-bag-duration", "nan"),
                                          ("--max-bag-duration", "ten"),
                                          ("--max-bag-size", "-5"),
                                          ("--max-bag-size", "1.5")])
def test_mpd_record_refuses_bad_split_options(monkeypatch, capsys, option, value):
    monkeypatch.setattr(recorder, "run", lambda factory, argv: pytest.fail("ran"))
    with pytest.raises(SystemExit) as exc:
        recorder.main(["b", option, value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}" in err and repr(value) in err

"""rosbag2-compatible MCAP bags: writing with a bounded loss on crash, metadata, recovery, reading.

A bag is a folder with one ``.mcap`` file and ``metadata.yaml`` (rosbag2 format version 9),
as ``ros2 bag record`` writes it: profile ``ros2``, schemas with encoding ``ros2msg`` holding
the full concatenated message definition, channels with encoding ``cdr`` and their offered
QoS in the channel metadata (``offered_qos_profiles``), and the bag metadata repeated in an
MCAP metadata record ``rosbag2``. Log times are simulation time, taken from the stamp that
every rig message carries first (``std_msgs/Header`` or ``builtin_interfaces/Time``).

Crash safety: the writer closes its chunk and flushes the file every ``flush_period`` wall
seconds, so a SIGKILL loses at most that much; :func:`recover` rewrites what is on disk into
a complete bag.
"""

from __future__ import annotations

import math
import os
import struct
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, Writer

from .msgdefs import full_definition

_STAMP = struct.Struct("<iI")


def stamp_ns(data: bytes | memoryview) -> int | None:
    """The first field's stamp (ns) of a little-endian CDR message, if it is plausible."""
    if len(data) < 12 or data[1] != 0x01:
        return None
    sec, nsec = _STAMP.unpack_from(data, 4)
    if sec < 0 or nsec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nsec


def qos_dicts(profiles: Sequence[object]) -> list[dict]:
    """rosbag2 v9 QoS dicts of rclpy QoSProfiles (as offered by the publishers)."""
    out = []
    for q in profiles:
        def dur(d) -> dict:
            ns = d.nanoseconds if hasattr(d, "nanoseconds") else 0
            # rosbag2 writes "infinite" durations as the maximum of its types
            if ns <= 0 or ns >= 2**63 - 1:
                return {"sec": 2147483647, "nsec": 4294967295}
            return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
        out.append({
            "history": q.history.name.lower(), "depth": int(q.depth),
            "reliability": q.reliability.name.lower(),
            "durability": q.durability.name.lower(),
            "deadline": dur(q.deadline), "lifespan": dur(q.lifespan),
            "liveliness": q.liveliness.name.lower(),
            "liveliness_lease_duration": dur(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
        })
    return out


@dataclass
class _Topic:
    name: str
    type_name: str
    channel_id: int
    qos: list[dict]
    count: int = 0


@dataclass
class BagWriter:
    """Writes a rosbag2 bag folder incrementally; ``close()`` completes it."""

    path: Path
    flush_period: float = 1.0
    ros_distro: str = "kilted"
    file_name: str = ""
    topics: dict[str, _Topic] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"bag folder {self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.file = self.path / (self.file_name or f"{self.path.name}_0.mcap")
        self._stream = self.file.open("wb")
        self._writer = Writer(self._stream, compression=CompressionType.NONE)
        self._writer.start(profile="ros2", library="mpd_rig recorder")
        self._schemas: dict[str, int] = {}
        self._next_flush = time.monotonic() + self.flush_period
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.closed = False

    def add_topic(self, name: str, type_name: str, qos: Sequence[dict] = ()) -> None:
        """Register a topic of ROS type ``pkg/msg/Type`` with its offered QoS."""
        if name in self.topics:
            return
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding="ros2msg",
                data=full_definition(type_name).encode("utf-8"))
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=schema_id,
            metadata={"offered_qos_profiles": yaml.safe_dump(list(qos), sort_keys=False)})
        self.topics[name] = _Topic(name, type_name, channel_id, list(qos))

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Append one serialized (CDR) message at sim time log_time_ns."""
        t = self.topics[topic]
        self._writer.add_message(channel_id=t.channel_id, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns, sequence=t.count)
        t.count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)
        now = time.monotonic()
        if now >= self._next_flush:
            self.flush()
            self._next_flush = now + self.flush_period

    def flush(self) -> None:
        """Close the current chunk and push everything to the file."""
        self._writer.flush()
        os.fsync(self._stream.fileno())

    def metadata(self) -> dict:
        """The rosbag2 v9 metadata of what has been written."""
        return build_metadata(self.file.name, [
            (t.name, t.type_name, t.qos, t.count) for t in self.topics.values()],
            self.start_ns, self.end_ns, self.ros_distro)

    def close(self) -> None:
        """Write the summary, the rosbag2 metadata record and metadata.yaml."""
        if self.closed:
            return
        meta = self.metadata()
        self._writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            meta["rosbag2_bagfile_information"], sort_keys=False)})
        self._writer.finish()
        self._stream.close()
        write_metadata(self.path, meta)
        self.closed = True


def build_metadata(file_name: str, topics: Sequence[tuple[str, str, list[dict], int]],
                   start_ns: int | None, end_ns: int | None, ros_distro: str = "kilted") -> dict:
    """rosbag2 metadata (format version 9) for one MCAP file."""
    start = start_ns or 0
    duration = max(0, (end_ns or start) - start)
    count = sum(c for *_, c in topics)
    return {"rosbag2_bagfile_information": {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": type_name,
                                "serialization_format": "cdr",
                                "offered_qos_profiles": qos, "type_description_hash": ""},
             "message_count": n}
            for name, type_name, qos, n in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": {},
        "ros_distro": ros_distro,
    }}


def write_metadata(bag: Path, meta: Mapping) -> None:
    """Write metadata.yaml atomically."""
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(dict(meta), sort_keys=False), encoding="utf-8")
    tmp.replace(bag / "metadata.yaml")


def mcap_file(bag: str | Path) -> Path:
    """The MCAP file of a bag folder (or the file itself)."""
    bag = Path(bag)
    if bag.is_file():
        return bag
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise FileNotFoundError(f"{bag}: expected one .mcap file, found {len(files)}")
    return files[0]


@dataclass(frozen=True)
class RawMessage:
    """A message as stored: topic, ROS type, sim time (ns) and CDR bytes."""

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes


class BagError(ValueError):
    """A file that is not a readable MCAP bag."""


def read_messages(bag: str | Path, topics: Sequence[str] | None = None
                  ) -> Iterator[RawMessage]:
    """Messages of a complete bag in log-time order (optionally only some topics).

    Raises :class:`BagError` with the file's name for a file that is not MCAP or is cut short
    (``mpd-bag recover`` repairs a bag whose writer died).
    """
    path = mcap_file(bag)
    with path.open("rb") as f:
        try:
            reader = make_reader(f)
            for schema, channel, message in reader.iter_messages(topics=topics,
                                                                 log_time_order=True):
                yield RawMessage(channel.topic, schema.name if schema else "",
                                 message.log_time, bytes(message.data))
        except (McapError, struct.error, EOFError) as exc:
            raise BagError(f"{path}: not a readable MCAP bag ({type(exc).__name__}: {exc}); "
                           f"a bag whose recorder died can be repaired with mpd-bag recover"
                           ) from None


def recover(bag: str | Path) -> dict:
    """Rewrite a bag whose writer died (no summary, no metadata) into a complete bag.

    Reads the file record by record (mcap's NonSeekingReader), stops at the first truncated
    record, and writes a new complete MCAP file and metadata.yaml in place. Returns the
    metadata. A complete bag is rewritten unchanged in content.
    """
    bag = Path(bag)
    src = mcap_file(bag)
    channels: dict[int, tuple[str, str, list[dict]]] = {}
    messages: list[tuple[int, int, bytes]] = []
    with src.open("rb") as f:
        reader = NonSeekingReader(f, validate_crcs=False)
        try:  # file order: a truncated tail ends the iteration, the rest is kept
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if channel.id not in channels:
                    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "[]"))
                    channels[channel.id] = (channel.topic, schema.name, qos or [])
                messages.append((channel.id, message.log_time, bytes(message.data)))
        except (EndOfFile, McapError, EOFError, struct.error, ValueError):
            pass
    work = bag / ".recovering"
    if work.exists():
        for p in work.iterdir():
            p.unlink()
        work.rmdir()
    writer = BagWriter(work, flush_period=math.inf, file_name=src.name)
    for topic, type_name, qos in channels.values():
        writer.add_topic(topic, type_name, qos)
    for cid, log_time, data in sorted(messages, key=lambda m: m[1]):
        writer.write(channels[cid][0], data, log_time)
    writer.close()
    writer.file.replace(src)
    (work / "metadata.yaml").replace(bag / "metadata.yaml")
    work.rmdir()
    return writer.metadata()


def read_run(bag: str | Path) -> tuple[dict, list[float]]:
    """A recorded rig run as offline-style columns, and the sim times of applied changes."""
    from rclpy.serialization import deserialize_message

    from .assembly import RunAssembler
    from .msgdefs import message_class

    run = RunAssembler()
    event_times: list[float] = []
    classes: dict[str, type] = {}
    wanted = ("TopsideMeasurement", "BottomholeTruth", "BottomholeEstimate", "ChokeCommand",
              "ControllerState", "AppliedChange")
    for m in read_messages(bag):
        if not m.type_name.startswith("mpd_interfaces/") or \
                m.type_name.rsplit("/", 1)[-1] not in wanted:
            continue
        cls = classes.get(m.type_name)
        if cls is None:
            cls = classes[m.type_name] = message_class(m.type_name)
        msg = deserialize_message(m.data, cls)
        if m.type_name.endswith("/AppliedChange"):
            if msg.accepted:
                event_times.append(m.log_time_ns * 1e-9)
        else:
            run.add(msg)
    if not run.rows:
        raise ValueError(f"{bag}: no rig samples (mpd/topside, mpd/truth, ...) in the bag")
    return run.columns(), sorted(set(event_times))

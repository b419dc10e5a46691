"""rosbag2-compatible MCAP bags: writing with a bounded loss on crash, metadata, recovery, reading.

A bag is a folder with the ``.mcap`` files ``<folder>_0.mcap``, ``<folder>_1.mcap``, ...
(more than one when split by duration or size) and ``metadata.yaml`` (rosbag2 format version
9) listing them, as ``ros2 bag record`` writes it. Each file is a standalone MCAP file:
profile ``ros2``, schemas with encoding ``ros2msg`` holding the full concatenated message
definition, channels with encoding ``cdr`` and their offered QoS in the channel metadata
(``offered_qos_profiles``), and the bag metadata up to that file repeated in an MCAP metadata
record ``rosbag2``. Log times are simulation time, taken from the stamp that every rig message
carries first (``std_msgs/Header`` or ``builtin_interfaces/Time``).

Crash safety: the writer closes its chunk and flushes the file every ``flush_period`` wall
seconds, and completes a file when it splits, so a SIGKILL loses at most that much;
:func:`recover` rewrites what is on disk into a complete bag.
"""

from __future__ import annotations

import heapq
import math
import os
import re
import struct
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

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
    qos: list[dict]
    count: int = 0


@dataclass
class _File:
    """One MCAP file of a bag: its writer (None once the file is complete: the writer keeps
    every chunk index of its file in memory), its channel ids and what it holds."""

    path: Path
    stream: BinaryIO
    writer: Writer | None
    schemas: dict[str, int] = field(default_factory=dict)
    channels: dict[str, int] = field(default_factory=dict)
    count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    written: int = 0  # bytes in the stream when last looked at
    pending: int = 0  # bytes of the records in the open chunk, not yet in the stream

    def size(self) -> int:
        """The file's size (bytes) once its open chunk is written."""
        return self.written + self.pending

    def account(self, nbytes: int) -> None:
        """Count a record of about nbytes just handed to the writer."""
        tell = self.stream.tell()
        if tell != self.written:  # a chunk went to the stream, with every pending record
            self.written, self.pending = tell, 0
        else:
            self.pending += nbytes


_RECORD_BYTES = 47  # what a record adds in a chunk besides its payload, at most (bytes)


@dataclass
class BagWriter:
    """Writes a rosbag2 bag folder incrementally; ``close()`` completes it.

    Splits like ``ros2 bag record --max-bag-duration/--max-bag-size``: before a message is
    written, the current file is completed and ``<folder>_<N+1>.mcap`` started when the
    file's size (bytes) is at least ``max_size`` or the message's log time is more than
    ``max_duration_ns`` after the file's earliest one; 0 does not split. Every file is a
    standalone MCAP file (all topics registered again, summary, ``rosbag2`` record).
    """

    path: Path
    flush_period: float = 1.0
    ros_distro: str = "kilted"
    file_name: str = ""  # of the first file; default <folder>_0.mcap
    max_duration_ns: int = 0
    max_size: int = 0
    topics: dict[str, _Topic] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.max_duration_ns < 0 or self.max_size < 0:
            raise ValueError(f"max_duration_ns ({self.max_duration_ns}) and max_size "
                             f"({self.max_size}) must be >= 0 (0: no split)")
        self.path = Path(self.path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"bag folder {self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.files: list[_File] = []
        self._open(self.file_name or f"{self.path.name}_0.mcap")
        self._next_flush = time.monotonic() + self.flush_period
        self.closed = False

    @property
    def file(self) -> Path:
        """The MCAP file being written."""
        return self.files[-1].path

    def _open(self, file_name: str) -> None:
        stream = (self.path / file_name).open("wb")
        writer = Writer(stream, compression=CompressionType.NONE)
        writer.start(profile="ros2", library="mpd_rig recorder")
        self.files.append(_File(self.path / file_name, stream, writer, written=stream.tell()))
        for t in self.topics.values():  # rosbag2 registers every topic in each file
            self._register(t)

    def _register(self, t: _Topic) -> None:
        f = self.files[-1]
        schema_id = f.schemas.get(t.type_name)
        if schema_id is None:
            definition = full_definition(t.type_name).encode("utf-8")
            schema_id = f.schemas[t.type_name] = f.writer.register_schema(
                name=t.type_name, encoding="ros2msg", data=definition)
            f.account(len(definition) + len(t.type_name) + _RECORD_BYTES)
        qos = yaml.safe_dump(t.qos, sort_keys=False)
        f.channels[t.name] = f.writer.register_channel(
            topic=t.name, message_encoding="cdr", schema_id=schema_id,
            metadata={"offered_qos_profiles": qos})
        f.account(len(qos) + len(t.name) + _RECORD_BYTES)

    def add_topic(self, name: str, type_name: str, qos: Sequence[dict] = ()) -> None:
        """Register a topic of ROS type ``pkg/msg/Type`` with its offered QoS."""
        if name in self.topics:
            return
        self.topics[name] = _Topic(name, type_name, list(qos))
        self._register(self.topics[name])

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Append one serialized (CDR) message at sim time log_time_ns."""
        t = self.topics[topic]
        f = self.files[-1]
        if f.count and (self.max_size and f.size() >= self.max_size
                        or self.max_duration_ns
                        and log_time_ns - f.start_ns > self.max_duration_ns):
            self.split()
            f = self.files[-1]
        f.writer.add_message(channel_id=f.channels[topic], log_time=log_time_ns, data=data,
                             publish_time=log_time_ns, sequence=t.count)
        if self.max_size:
            f.account(len(data) + _RECORD_BYTES)
        t.count += 1
        f.count += 1
        f.start_ns = log_time_ns if f.start_ns is None else min(f.start_ns, log_time_ns)
        f.end_ns = log_time_ns if f.end_ns is None else max(f.end_ns, log_time_ns)
        now = time.monotonic()
        if now >= self._next_flush:
            self.flush()
            self._next_flush = now + self.flush_period

    def flush(self) -> None:
        """Close the current chunk and push everything to the file."""
        f = self.files[-1]
        f.writer.flush()
        os.fsync(f.stream.fileno())
        f.account(0)

    def split(self, file_name: str = "") -> None:
        """Complete the current file and continue in a new one (default ``<folder>_<N>.mcap``).

        Raises ValueError if the current file has no message yet.
        """
        if not self.files[-1].count:
            raise ValueError(f"{self.file}: no message written yet, nothing to split")
        self._finish()
        self._open(file_name or f"{self.path.name}_{len(self.files)}.mcap")

    def _finish(self) -> dict:
        """Complete the current file with the metadata so far (also returned)."""
        f = self.files[-1]
        meta = self.metadata()
        f.writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            meta["rosbag2_bagfile_information"], sort_keys=False)})
        f.writer.finish()
        f.stream.flush()
        os.fsync(f.stream.fileno())
        f.stream.close()
        f.writer = None  # a long run split into files keeps no finished file's chunk index
        return meta

    def metadata(self) -> dict:
        """The rosbag2 v9 metadata of what has been written, all files."""
        return build_metadata(
            [(f.path.name, f.start_ns, f.end_ns, f.count) for f in self.files],
            [(t.name, t.type_name, t.qos, t.count) for t in self.topics.values()],
            self.ros_distro)

    def close(self) -> None:
        """Write the last file's summary and rosbag2 metadata record, and metadata.yaml."""
        if self.closed:
            return
        write_metadata(self.path, self._finish())
        self.closed = True


def build_metadata(files: Sequence[tuple[str, int | None, int | None, int]],
                   topics: Sequence[tuple[str, str, list[dict], int]],
                   ros_distro: str = "kilted") -> dict:
    """rosbag2 metadata (format version 9) of MCAP files (name, start ns, end ns, count)."""
    def span(start_ns: int | None, end_ns: int | None) -> dict:
        start = start_ns or 0
        return {"starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": max(0, (end_ns or start) - start)}}

    starts = [s for _, s, _, _ in files if s is not None]
    ends = [e for _, _, e, _ in files if e is not None]
    bag = span(min(starts, default=None), max(ends, default=None))
    return {"rosbag2_bagfile_information": {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": bag["duration"],
        "starting_time": bag["starting_time"],
        "message_count": sum(c for *_, c in topics),
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": type_name,
                                "serialization_format": "cdr",
                                "offered_qos_profiles": qos, "type_description_hash": ""},
             "message_count": n}
            for name, type_name, qos, n in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [name for name, *_ in files],
        "files": [{"path": name, **span(start, end), "message_count": count}
                  for name, start, end, count in files],
        "custom_data": {},
        "ros_distro": ros_distro,
    }}


def write_metadata(bag: Path, meta: Mapping) -> None:
    """Write metadata.yaml atomically."""
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(dict(meta), sort_keys=False), encoding="utf-8")
    tmp.replace(bag / "metadata.yaml")


class BagError(ValueError):
    """A file that is not a readable MCAP bag."""


_NUMBERED = re.compile(r".*_(\d+)\.mcap")


def bag_files(bag: str | Path) -> list[Path]:
    """The MCAP files of a bag folder in order (or the file itself).

    From ``relative_file_paths`` of metadata.yaml; without it, the ``<name>_<N>.mcap`` files
    by N, or the folder's single ``.mcap`` file. FileNotFoundError if there are none, a listed
    one is missing or the files are not numbered; BagError if metadata.yaml is unreadable.
    """
    bag = Path(bag)
    if bag.is_file():
        return [bag]
    if not bag.is_dir():
        raise FileNotFoundError(f"{bag}: no such bag folder or MCAP file")
    meta_path = bag / "metadata.yaml"
    if meta_path.is_file():
        try:
            meta = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
            listed = meta["rosbag2_bagfile_information"].get("relative_file_paths")
        except (yaml.YAMLError, TypeError, KeyError, AttributeError) as exc:
            raise BagError(f"{meta_path}: not rosbag2 metadata ({type(exc).__name__}: {exc})"
                           ) from None
        if listed:
            files = [bag / name for name in listed]
            missing = [str(p) for p in files if not p.is_file()]
            if missing:
                raise FileNotFoundError(f"{bag}: files listed in metadata.yaml are missing: "
                                        f"{missing}")
            return files
    files = sorted(bag.glob("*.mcap"))
    numbered = {int(m.group(1)): p for p in files if (m := _NUMBERED.fullmatch(p.name))}
    if files and len(numbered) == len(files):
        return [numbered[n] for n in sorted(numbered)]
    if len(files) == 1:
        return files
    raise FileNotFoundError(f"{bag}: expected .mcap files (one, or numbered <name>_N.mcap), "
                            f"found {[p.name for p in files]}")


@dataclass(frozen=True)
class RawMessage:
    """A message as stored: topic, ROS type, sim time (ns), CDR bytes and the definition of
    its type the bag stores ("" for none, or for today's)."""

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes
    schema: str = ""


def _schema_text(schema) -> str:
    """The stored definition of a ``ros2msg`` schema ("" for none or another encoding)."""
    if schema is None or schema.encoding != "ros2msg":
        return ""
    return bytes(schema.data).decode("utf-8", errors="replace")


def _file_messages(path: Path, topics: Sequence[str] | None) -> Iterator[RawMessage]:
    with path.open("rb") as f:
        try:
            reader = make_reader(f)
            texts: dict[int, str] = {}  # schema id -> its definition, decoded once
            for schema, channel, message in reader.iter_messages(topics=topics,
                                                                 log_time_order=True):
                key = schema.id if schema else 0
                if key not in texts:
                    texts[key] = _schema_text(schema)
                yield RawMessage(channel.topic, schema.name if schema else "",
                                 message.log_time, bytes(message.data), texts[key])
        except (McapError, struct.error, EOFError) as exc:
            raise BagError(f"{path}: not a readable MCAP bag ({type(exc).__name__}: {exc}); "
                           f"a bag whose recorder died can be repaired with mpd-bag recover"
                           ) from None


def read_messages(bag: str | Path, topics: Sequence[str] | None = None
                  ) -> Iterator[RawMessage]:
    """Messages of a complete bag, all its files, in log-time order (optionally some topics).

    Raises :class:`BagError` with the file's name for a file that is not MCAP or is cut short
    (``mpd-bag recover`` repairs a bag whose writer died).
    """
    yield from heapq.merge(*(_file_messages(p, topics) for p in bag_files(bag)),
                           key=lambda m: m.log_time_ns)


def _recoverable(path: Path) -> tuple[dict[str, tuple[str, list[dict]]],
                                      list[tuple[str, int, bytes]]]:
    """The topics (type, QoS) and messages (topic, log time, data) of a file up to its cut."""
    topics: dict[str, tuple[str, list[dict]]] = {}
    messages: list[tuple[str, int, bytes]] = []
    with path.open("rb") as f:
        reader = NonSeekingReader(f, validate_crcs=False)
        try:  # file order: a truncated tail ends the iteration, the rest is kept
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if channel.topic not in topics:
                    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "[]"))
                    topics[channel.topic] = (schema.name, qos or [])
                messages.append((channel.topic, message.log_time, bytes(message.data)))
        except (EndOfFile, McapError, EOFError, struct.error, ValueError):
            pass
    return topics, messages


def recover(bag: str | Path) -> dict:
    """Rewrite a bag whose writer died (no summary, no metadata) into a complete bag.

    Reads each file record by record (mcap's NonSeekingReader), stops at its first truncated
    record, and writes new complete MCAP files of the same names and metadata.yaml in place;
    a file of a split bag with no complete message (killed just after a split) is removed.
    Returns the metadata. A complete bag is rewritten unchanged in content.
    """
    bag = Path(bag)
    sources = [(p, *_recoverable(p)) for p in bag_files(bag)]
    kept = [s for s in sources if s[2]] or sources[:1]
    work = bag / ".recovering"
    if work.exists():
        for p in work.iterdir():
            p.unlink()
        work.rmdir()
    writer = BagWriter(work, flush_period=math.inf, file_name=kept[0][0].name)
    for k, (src, topics, messages) in enumerate(kept):
        if k:
            writer.split(src.name)
        for topic, (type_name, qos) in topics.items():
            writer.add_topic(topic, type_name, qos)
        for topic, log_time, data in sorted(messages, key=lambda m: m[1]):
            writer.write(topic, data, log_time)
    writer.close()
    for f in writer.files:
        f.path.replace(bag / f.path.name)
    (work / "metadata.yaml").replace(bag / "metadata.yaml")
    work.rmdir()
    names = {f.path.name for f in writer.files}
    for src, *_ in sources:
        if src.name not in names:  # no complete message
            src.unlink()
    return writer.metadata()


"""The DDS settings of a rig whose nodes run on several hosts (docs/deployment.md, "Across hosts").

One host (the plant's) is the time source; the others reach it over UDP. What every process
of such a rig needs, as environment variables, is:

* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and ``ROS_STATIC_PEERS`` = the other hosts'
  addresses: discovery by unicast to those peers only (no multicast, nothing beyond them);
* ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``: no shared-memory transport, so samples between hosts
  that share /dev/shm (containers, network namespaces) still cross the network;
* ``FASTDDS_DEFAULT_PROFILES_FILE``: a Fast DDS profile (:func:`profile_xml`) that makes
  reliable writers send heartbeats every ``heartbeat_period`` s instead of Fast DDS's 3 s, so
  that a sample lost on a link is repaired within a fraction of a control period's worth of
  frames, not seconds later, with the rig's participant and reader profiles
  (``config/fastdds.xml``: announcements every 0.5 s, so a node that starts or restarts late
  is matched soon; a reader's first request to a new writer 1 ms after the match).

Pure: no rclpy; ``mpd-hosts-env`` (:mod:`mpd_rig.cli.hosts`) prints the lines for a shell.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..scenarios import config_dir

HEARTBEAT_PERIOD = 0.05  #: s, the reliable writers' heartbeat period (Fast DDS default: 3 s)


def _rig_profile(tag: str) -> str:
    """The ``<tag>`` profile of the rig's ``config/fastdds.xml``, as text."""
    path = config_dir() / "fastdds.xml"
    text = path.read_text(encoding="utf-8")
    start, end = text.find(f"<{tag} "), text.find(f"</{tag}>")
    if start < 0 or end < 0:
        raise ValueError(f"{path}: no <{tag}> profile")
    return text[start:end + len(f"</{tag}>")]


def participant_xml() -> str:
    """The ``<participant>`` profile of the rig's ``config/fastdds.xml`` (its participants
    announce themselves every 0.5 s), as text."""
    return _rig_profile("participant")


def reader_xml() -> str:
    """The ``<data_reader>`` profile of the rig's ``config/fastdds.xml`` (a reader asks a
    newly matched writer for what it missed 1 ms after the match), as text."""
    return _rig_profile("data_reader")


def profile_xml(heartbeat_period: float = HEARTBEAT_PERIOD) -> str:
    """A Fast DDS XML profile: the rig's participant and reader profiles
    (:func:`participant_xml`, :func:`reader_xml`), and the default data writer sends
    heartbeats every ``heartbeat_period`` s, the default data reader answers them at once.
    Nothing else is changed (the participant's transports and peers come from the
    environment)."""
    if not 0.001 <= heartbeat_period <= 10.0:
        raise ValueError(f"heartbeat_period must be in [0.001, 10] s, got {heartbeat_period!r}")
    sec = int(heartbeat_period)
    nanosec = round((heartbeat_period - sec) * 1e9)
    reader = reader_xml()
    if "</times>" not in reader:
        raise ValueError(f"{config_dir() / 'fastdds.xml'}: its <data_reader> has no <times>")
    reader = reader.replace("</times>", "  <heartbeat_response_delay><sec>0</sec><nanosec>0"
                                        "</nanosec></heartbeat_response_delay>\n      </times>")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- written by mpd-hosts-env: reliable repair within {heartbeat_period:g} s on lossy links -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    {participant_xml()}
    <data_writer profile_name="mpd_rig_writer" is_default_profile="true">
      <times>
        <heartbeat_period><sec>{sec}</sec><nanosec>{nanosec}</nanosec></heartbeat_period>
      </times>
    </data_writer>
    {reader}
  </profiles>
</dds>
"""


def host_env(peers: Sequence[str], profile: str | Path | None = None) -> dict[str, str]:
    """The environment of a rig process that reaches ``peers`` (IPv4 addresses or host
    names of the other hosts) by unicast UDP only; ``profile``: a file of
    :func:`profile_xml`."""
    if not peers:
        raise ValueError("at least one peer (another host's address) is needed")
    for peer in peers:
        if not peer or any(c in peer for c in "; \t"):
            raise ValueError(f"not a host address: {peer!r}")
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_STATIC_PEERS": ";".join(peers),
           "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    if profile is not None:
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(Path(profile).resolve())
    return env


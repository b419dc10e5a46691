"""The rig's Fast DDS profile: exported by scripts/env.sh, and loaded by Fast DDS cleanly.

What it buys (late joiners matched in under a second instead of up to 3 s) is a benchmark
figure: perf/bench_startup.py.
"""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PROFILE = ROOT / "config" / "fastdds.xml"
_NODE = ("import rclpy; rclpy.init(); n = rclpy.create_node('profile_probe'); "
         "n.destroy_node(); rclpy.shutdown(); print('node up')")


def _exported(extra: dict[str, str]) -> str:
    env = {k: v for k, v in os.environ.items() if k != "FASTDDS_DEFAULT_PROFILES_FILE"}
    out = subprocess.run(["bash", "-c", 'source scripts/env.sh && printf %s '
                          '"$FASTDDS_DEFAULT_PROFILES_FILE"'], cwd=ROOT, env=env | extra,
                         capture_output=True, text=True, check=True, timeout=30)
    return out.stdout


def test_env_sh_exports_the_profile_and_keeps_one_of_your_own():
    assert _exported({}) == str(PROFILE)
    assert _exported({"FASTDDS_DEFAULT_PROFILES_FILE": "/etc/mine.xml"}) == "/etc/mine.xml"


NS = {"d": "http://www.eprosima.com"}


def _default_profile_seconds(kind: str, duration: str) -> float:
    """The duration at path ``duration`` (sec + nanosec) of the profile's ``kind`` profile,
    which must be the default one."""
    profile = ET.parse(PROFILE).getroot().find(f"d:profiles/d:{kind}", NS)
    assert profile.get("is_default_profile") == "true"
    element = profile.find(duration, NS)
    return int(element.find("d:sec", NS).text) + int(element.find("d:nanosec", NS).text) * 1e-9


def test_the_profile_announces_every_half_second_as_the_default_participant():
    assert _default_profile_seconds(
        "participant", "d:rtps/d:builtin/d:discovery_config/d:leaseAnnouncement") \
        == pytest.approx(0.5)


def test_the_default_reader_asks_a_new_writer_for_what_it_missed_within_a_millisecond():
    """A stock ``ros2 topic pub --once`` sends on its first match and leaves 0.1 s later; the
    sample a reader drops because it has not matched the writer yet comes again only when
    the reader asks, so the reader must ask soon (Fast DDS's default: 70 ms)."""
    assert _default_profile_seconds("data_reader", "d:times/d:initial_acknack_delay") \
        == pytest.approx(0.001)


def _start_node(profile: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, FASTDDS_DEFAULT_PROFILES_FILE=str(profile))
    return subprocess.run([sys.executable, "-c", _NODE], env=env, capture_output=True,
                          text=True, timeout=60)


@pytest.mark.ros  # starts a node
def test_fast_dds_loads_the_profile_without_errors(tmp_path):
    good = _start_node(PROFILE)
    assert good.returncode == 0 and "node up" in good.stdout
    assert "Error" not in good.stdout + good.stderr, good.stdout + good.stderr
    # the check can fail: Fast DDS reports a profile it cannot parse
    bad = tmp_path / "bad.xml"
    bad.write_text(PROFILE.read_text().replace("<sec>0</sec>", "<sec>zero</sec>"))
    broken = _start_node(bad)
    assert "XMLPARSER" in broken.stdout + broken.stderr


@pytest.mark.ros  # starts a node
def test_the_across_hosts_profile_carries_the_participant_profile(tmp_path):
    from mpd_rig.processes.hosts import participant_xml, profile_xml

    text = profile_xml()
    assert participant_xml() in text and "<heartbeat_period>" in text
    across = tmp_path / "hosts.xml"
    across.write_text(text)
    node = _start_node(across)
    assert node.returncode == 0 and "Error" not in node.stdout + node.stderr

"""mpd-hosts-env: the environment and the Fast DDS profile of a rig process across hosts
(their effect on a rig in network namespaces is tested in test/test_hosts.py)."""

import xml.etree.ElementTree as ET

import pytest
from mpd_rig.cli.hosts import main
from mpd_rig.processes.hosts import host_env, profile_xml

NS = {"d": "http://www.eprosima.com"}


def test_profile_sets_the_heartbeat_of_the_default_writer():
    root = ET.fromstring(profile_xml(0.25))
    writer = root.find("d:profiles/d:data_writer", NS)
    assert writer.get("is_default_profile") == "true"
    period = writer.find("d:times/d:heartbeat_period", NS)
    assert (period.find("d:sec", NS).text, period.find("d:nanosec", NS).text) == \
        ("0", "250000000")
    period = ET.fromstring(profile_xml(1.5)).find(".//d:heartbeat_period", NS)
    assert (period.find("d:sec", NS).text, period.find("d:nanosec", NS).text) == \
        ("1", "500000000")


def test_profile_keeps_the_rigs_reader_times_and_answers_heartbeats_at_once():
    times = ET.fromstring(profile_xml()).find("d:profiles/d:data_reader/d:times", NS)
    assert [t.tag.split("}")[1] for t in times] == ["initial_acknack_delay",
                                                  "heartbeat_response_delay"]
    acknack = times.find("d:initial_acknack_delay", NS)
    assert (acknack.find("d:sec", NS).text, acknack.find("d:nanosec", NS).text) == \
        ("0", "1000000")  # as config/fastdds.xml
    response = times.find("d:heartbeat_response_delay", NS)
    assert (response.find("d:sec", NS).text, response.find("d:nanosec", NS).text) == ("0", "0")


@pytest.mark.parametrize("bad", [0.0, -1.0, 11.0, float("nan")])
def test_profile_refuses_a_heartbeat_out_of_range(bad):
    with pytest.raises(ValueError, match="heartbeat_period"):
        profile_xml(bad)


def test_env_is_unicast_udp_to_the_peers(tmp_path):
    env = host_env(["10.0.0.2", "rig-ctl"], tmp_path / "p.xml")
    assert env == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                   "ROS_STATIC_PEERS": "10.0.0.2;rig-ctl",
                   "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
                   "FASTDDS_DEFAULT_PROFILES_FILE": str((tmp_path / "p.xml").resolve())}
    for bad in ([], ["a;b"], [""]):
        with pytest.raises(ValueError):
            host_env(bad)


def test_cli_writes_the_profile_and_prints_exports(tmp_path, capsys):
    profile = tmp_path / "dds.xml"
    assert main(["--peer", "10.0.0.2", "--peer", "10.0.0.3", "--profile", str(profile),
                 "--heartbeat", "0.1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "export ROS_STATIC_PEERS='10.0.0.2;10.0.0.3'" in lines
    assert f"export FASTDDS_DEFAULT_PROFILES_FILE={profile.resolve()}" in lines
    assert "<nanosec>100000000</nanosec>" in profile.read_text()
    for argv in (["--peer", "10.0.0.2;x"], ["--peer", "10.0.0.2", "--heartbeat", "0"], []):
        with pytest.raises(SystemExit) as e:
            main(argv + ["--profile", str(profile)])
        assert e.value.code == 2

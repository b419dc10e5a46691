"""The live view (mpd_rig.observers.live) with a Foxglove WebSocket client: the channels it
advertises, the values it serves (exactly the rows given, NaN kept), the sim time, the alarms,
a client that never reads, a port in use, and the layout file in config/."""

from __future__ import annotations

import json
import math
import socket
import sys
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest
from mpd_rig.observers.live import (
    ALARMS,
    CHANNELS,
    LAYOUT_FILE,
    PLOTS,
    LiveView,
    LiveViewError,
    layout_json,
    parse_address,
)
from mpd_rig.timeseries import COLUMNS

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "test" / "tools"))
from foxglove_client import FoxgloveClient  # noqa: E402


def _rows(n: int, t0: float = 1.0) -> dict[str, np.ndarray]:
    """n rows of every column, each value distinct (column index + step / 7), one NaN."""
    steps = np.arange(n)
    cols = {c: i + steps / 7.0 for i, c in enumerate(COLUMNS)}
    cols["t"] = t0 + steps * 0.01
    cols["r"][:1] = math.nan  # no controller state yet
    return cols


@pytest.fixture
def view():
    live = LiveView(port=0)
    yield live
    live.close()


@pytest.fixture
def client(view):
    c = FoxgloveClient(view.url)
    c.until(lambda: len(c.channels) == len(CHANNELS) + 1, 10.0, "the advertised channels")
    yield c
    c.close()


def _subscribed(view: LiveView, topics) -> bool:
    return all(view.samples[t].has_sinks() if t in view.samples else view.alarms.has_sinks()
               for t in topics)


def _subscribe(view: LiveView, client: FoxgloveClient, topics) -> None:
    client.subscribe(topics)
    client.until(lambda: _subscribed(view, topics), 10.0, "the subscriptions to arrive")


def test_every_column_is_in_one_channel_and_the_channels_are_advertised(view, client):
    assert sorted(c for cols in CHANNELS.values() for c in cols) == sorted(COLUMNS[1:])
    assert set(client.channels) == {*CHANNELS, ALARMS}
    assert "time" in client.server_info["capabilities"]  # the clock follows sim time
    assert quote(view.url, safe="") in view.app_url  # the web app opens this server
    for topic, columns in CHANNELS.items():
        channel = client.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg")
        fields = [line.split()[1] for line in channel["schema"].splitlines()
                  if line and not line.startswith("#")]
        assert fields == ["t", *columns]


def test_subscribed_channels_receive_every_row_exactly_at_its_sim_time(view, client):
    rows = _rows(50)
    topics = ["/mpd/live/bottomhole", "/mpd/live/adaptive"]
    _subscribe(view, client, topics)
    assert view.publish(rows) == 2 * 50  # the unsubscribed channels are not encoded
    client.until(lambda: all(len(client.messages[t]) == 50 for t in topics) and client.times,
                 10.0, "every row on both channels")
    for topic in topics:
        for i, got in enumerate(client.messages[topic]):
            assert got.timestamp == round(rows["t"][i] * 1e9)
            for c in ("t", *CHANNELS[topic]):
                want, value = rows[c][i], getattr(got.value, c)
                assert value == want or (math.isnan(want) and math.isnan(value)), (topic, i, c)
    assert client.times[-1] == round(rows["t"][-1] * 1e9)
    assert set(client.messages) == set(topics)


def test_a_subscribed_client_takes_the_rows_published_just_before_the_close():
    view = LiveView(port=0)
    client = FoxgloveClient(view.url, decode=False)
    try:
        client.until(lambda: len(client.channels) == len(CHANNELS) + 1, 10.0, "the channels")
        _subscribe(view, client, list(CHANNELS))
        view.publish(_rows(2000))  # the end of a run: 10 000 messages queued at the close
        view.close()
        with pytest.raises(ConnectionError):
            client.until(lambda: False, 60.0, "the server to close the connection")
        assert [len(client.messages[t]) for t in CHANNELS] == [2000] * len(CHANNELS)
    finally:
        client.close()


def test_alarms_are_served_as_raised_and_cleared(view, client):
    _subscribe(view, client, [ALARMS])
    view.alarm(12.5, "controller", "safe_hold", True, "feedback stale")
    view.alarm(14.0, "controller", "safe_hold", False, "")
    client.until(lambda: len(client.messages[ALARMS]) == 2, 10.0, "two alarms")
    raised, cleared = client.messages[ALARMS]
    assert raised.timestamp == 12_500_000_000
    assert raised.value == {"t": 12.5, "node": "controller", "code": "safe_hold",
                            "active": True, "message": "feedback stale"}
    assert cleared.value["active"] is False


@pytest.mark.timeout(180)  # a publisher that waited for the client would hang here
def test_a_client_that_never_reads_loses_the_oldest_messages_not_the_publisher():
    view = LiveView(port=0, backlog=1000)
    idle = FoxgloveClient(view.url)
    # a small receive buffer of the client's (the kernel's own grows to tcp_rmem's maximum,
    # 32 MB here): what the server cannot hand to the kernel waits in its backlog
    idle.conn.stream.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8192)
    try:
        idle.until(lambda: len(idle.channels) == len(CHANNELS) + 1, 10.0, "the channels")
        topic = "/mpd/live/choke"
        _subscribe(view, idle, [topic])
        n = 60  # 60 000 messages while the client reads none: more than the server's send
        for k in range(n):  # buffer can hold (tcp_wmem's maximum, 4 MB) besides its backlog
            view.publish(_rows(1000, t0=10.0 * k))
        assert view.published == n * 1000
        idle.conn.stream.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        while idle.read(1.0):  # now what the server kept for it
            pass
        got = idle.messages[topic]
        assert len(got) < n * 1000  # dropped ...
        assert got[-1].timestamp == round((10.0 * (n - 1) + 999 * 0.01) * 1e9)  # ... the oldest
    finally:
        idle.close()
        view.close()


def test_rows_without_columns_are_refused_and_unstampable_ones_not_served(view, client):
    rows = _rows(3)
    with pytest.raises(ValueError, match="without the columns"):
        view.publish({c: v for c, v in rows.items() if c != "z_c"})
    topic = "/mpd/live/choke"
    _subscribe(view, client, [topic, ALARMS])
    assert view.publish({**rows, "t": np.array([math.nan, -1.0, 2.0])}) == 1
    assert view.publish({**rows, "t": np.array([1e10, 3.0, math.inf])}) == 1
    for bad in (math.nan, -1.0, 1e10):
        view.alarm(bad, "plant", "x", True, "")
    view.alarm(4.0, "plant", "x", False, "")
    client.until(lambda: len(client.messages[topic]) == 2 and client.messages[ALARMS], 10.0,
                 "the rows and the alarm with a usable sim time")
    assert [m.value.t for m in client.messages[topic]] == [2.0, 3.0]
    assert [m.value.z_c for m in client.messages[topic]] == [rows["z_c"][2], rows["z_c"][1]]
    assert [m.value["t"] for m in client.messages[ALARMS]] == [4.0]
    assert view.unstamped == 2 + 2 + 3
    assert view.publish(_rows(0)) == 0


def test_a_port_in_use_is_a_clear_error():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(LiveViewError, match=f"cannot serve on 127.0.0.1:{port} .*in use"):
            LiveView(port=port)


def test_addresses_are_host_and_port_with_the_host_local_by_default():
    assert parse_address("8765") == ("127.0.0.1", 8765)
    assert parse_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_address("0") == ("127.0.0.1", 0)
    for bad in ("", "x", "65536", ":80", "host:", "-1", "80.5"):
        with pytest.raises(ValueError, match=r"\[HOST:\]PORT"):
            parse_address(bad)


def _leaves(tree) -> list[str]:
    return [tree] if isinstance(tree, str) else _leaves(tree["first"]) + _leaves(tree["second"])


def test_the_layout_file_is_the_layout_and_plots_served_fields():
    path = ROOT / "config" / LAYOUT_FILE
    assert path.read_text() == layout_json(), \
        f"regenerate it: python -m mpd_rig.observers.live > config/{LAYOUT_FILE}"
    layout = json.loads(path.read_text())
    panels = layout["configById"]
    assert sorted(_leaves(layout["layout"])) == sorted(panels)  # every panel shown once
    plotted = [p["value"] for k, c in panels.items() if k.startswith("Plot!")
               for p in c["paths"]]
    served = [f"{topic}.{c}" for topic, columns in CHANNELS.items() for c in columns]
    assert sorted(plotted) == sorted(served)  # every served column plotted, once
    assert sum(len(c) for c in PLOTS.values()) == len(served)
    assert panels["RawMessages!alarms"]["topicPath"] == ALARMS

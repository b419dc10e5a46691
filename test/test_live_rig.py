"""The live view of a running rig (``run_rig.sh --live``: ``mpd-record --live`` in a recorded
run, ``mpd-monitor --live`` in one without a bag): a Foxglove WebSocket client connects to the
observer's server, sees the channels advertised, subscribes to every one and receives, while
the rig runs, every row of the run's time series CSV with its values and sim time, and every
alarm the observer prints; a port in use stops the run at its start with the reason."""

import dataclasses
import math
import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mpd_rig.observers.live import ALARMS, CHANNELS
from mpd_rig.processes.launcher import executable, wait_until
from mpd_rig.timeseries import read_csv

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test" / "tools"))
from foxglove_client import FoxgloveClient  # noqa: E402

DURATION = 70.0  # s sim: topside_dropout's outage from 60 to 65 s raises and clears alarms
TIMEOUT = 240.0  # wall s on a loaded 2-core machine


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_a_client_receives_every_row_of_the_csv_and_every_alarm_while_the_rig_runs(rig):
    r = rig(scenario="topside_dropout", wait_for=("estimator", "controller", "recorder"),
            params={"plant": {"duration": DURATION}})
    run = dataclasses.replace(r.run_plan("timeseries.csv", "bag"), live="127.0.0.1:0")
    observer = run.follower()
    assert observer == "recorder"  # a recorded run, as run_rig.sh starts by default
    plan = run.plan()
    assert plan[-1][0].name == "plant"
    for node, arguments in plan[:-1]:  # the plant once the client has subscribed
        r.start(node.name, [executable(node.executable), *arguments])
    wait_until(lambda: "live view on ws://" in r.log(observer) or not r.alive(observer),
               TIMEOUT, "the observer's live view")
    url = re.search(r"live view on (ws://\S+)", r.log(observer))[1]
    client = FoxgloveClient(url)
    try:
        client.until(lambda: set(client.channels) == {*CHANNELS, ALARMS}, 30.0,
                     "the advertised channels")
        client.subscribe([*CHANNELS, ALARMS])
        wait_until(lambda: r.log(observer).count("subscribed to /mpd/live/") == 6, 30.0,
                   "the observer to report the subscriptions")
        r.start_node("plant")
        with pytest.raises(ConnectionError):  # the observer's end closes the connection
            client.until(lambda: False, TIMEOUT, "the end of the run")
    finally:
        client.close()
    assert r.wait("plant", TIMEOUT) == 0, r.log("plant")[-3000:]
    assert r.wait(observer, 60.0) == 0, r.log(observer)[-3000:]
    csv = read_csv(r.workdir / "timeseries.csv")
    n = len(csv["t"])
    assert n == round(DURATION / 0.01) + 1
    for topic, columns in CHANNELS.items():
        got = client.messages[topic]
        assert len(got) == n, topic
        for i, m in enumerate(got):
            assert m.timestamp == round(csv["t"][i] * 1e9), (topic, i)
            for c in ("t", *columns):
                assert _same(getattr(m.value, c), csv[c][i]), (topic, i, c)
    lost = (csv["t"] > 60.5) & (csv["t"] < 64.5)  # the outage: no top-side samples
    assert np.isnan(csv["p_pump"][lost]).all() and not np.isnan(csv["p_bit"]).any()
    printed = re.findall(r"t = +([\d.]+) s  (ALARM|cleared) (\w+)/(\w+)", r.log(observer))
    served = [(f"{a.value['t']:.2f}", "ALARM" if a.value["active"] else "cleared",
               a.value["node"], a.value["code"]) for a in client.messages[ALARMS]]
    assert {"topside_stale", "safe_hold"} <= {code for *_, code in served}
    assert served == printed
    assert client.times and client.times[-1] == round(csv["t"][-1] * 1e9)


def test_a_port_in_use_stops_run_rig_at_its_start_with_the_reason(tmp_path, domain_id):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run(["bash", str(ROOT / "scripts" / "run_rig.sh"), "--domain",
                               str(domain_id), "--out", str(tmp_path / "run"), "--quiet",
                               "--no-record", "--live", str(port), "--duration", "5"],
                              capture_output=True, text=True, cwd=ROOT, timeout=TIMEOUT)
    assert proc.returncode == 1, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "run_rig: monitor died (exit 2)" in proc.stderr
    assert f"live view: cannot serve on 127.0.0.1:{port} " in proc.stderr
    assert "Address already in use" in proc.stderr
    log = (tmp_path / "run" / "logs" / "plant.log").read_text()
    assert "starting time" not in log  # stopped before the run began

"""scripts/run_rig.sh, the README's main command: a run to its end, a node that dies, Ctrl-C,
bad arguments, and which process exits first at the run's end."""

import contextlib
import os
import shlex
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from mpd_rig.offline.simulation import simulate
from mpd_rig.scenarios import get_scenario
from mpd_rig.timeseries import read_csv

ROOT = Path(__file__).resolve().parents[1]
RUN_RIG = ROOT / "scripts" / "run_rig.sh"
TIMEOUT = 240.0  # wall s for a short run on a loaded 2-core machine
NODES = ("plant", "estimator", "controller", "recorder")  # a recorded run's one observer


def _as_from_a_terminal() -> None:
    """SIGINT at its default in the child, as in a command typed at a terminal: bash cannot trap
    a signal ignored on its entry, and a pytest started as a background job of a shell without
    job control (``pytest ... &`` in a script) has SIGINT ignored, which its children inherit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(domain_id: int, out: Path, *args: str, env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(["bash", str(RUN_RIG), "--domain", str(domain_id), "--out", str(out),
                             "--quiet", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env=env, preexec_fn=_as_from_a_terminal)


def _stand_ins(folder: Path, scripts: dict[str, str]) -> dict[str, str]:
    """The environment of a run_rig.sh that starts each executable NAME of ``scripts`` as the
    bash script given (first on PATH: the script starts the rig's executables by name), in
    which $REAL is the executable it stands in for and $MARKS a folder for its marks."""
    (folder / "bin").mkdir()
    (folder / "marks").mkdir()
    for name, body in scripts.items():
        real = shutil.which(name)
        assert real, f"{name} is not on PATH"
        script = folder / "bin" / name
        script.write_text(f"#!/usr/bin/env bash\nREAL={shlex.quote(real)}\n{body}")
        script.chmod(0o755)
    return {**os.environ, "PATH": f"{folder / 'bin'}:{os.environ['PATH']}",
            "MARKS": str(folder / "marks")}


def observer_first(observer: str) -> dict[str, str]:
    """Stand-ins: the observer's process (``observer``: mpd-record or mpd-monitor) marks its
    exit; the plant's, once its node has left the graph, waits for that mark and 2 s more: the
    plant's process ends after the observer's, as a plant slow to exit under load does."""
    return {
        observer: '"$REAL" "$@" && rc=0 || rc=$?\ntouch "$MARKS/observer"\nexit $rc\n',
        "plant_node": '"$REAL" "$@" && rc=0 || rc=$?\n'
                      'for _ in $(seq 1200); do [[ -e "$MARKS/observer" ]] && break; sleep 0.1; '
                      'done\nsleep 2\ntouch "$MARKS/plant"\nexit $rc\n',
    }


def _rig_processes(domain_id: int) -> dict[int, str]:
    """pid -> command line of every process running in this test's ROS domain."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes().split(b"\0")
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain_id}".encode() in environ and "python" in cmdline:
            found[int(entry.name)] = cmdline
    return found


@pytest.fixture(autouse=True)
def _no_leftovers(domain_id):
    """Whatever a failing run_rig.sh left running in this test's domain is killed after it."""
    yield
    for pid in _rig_processes(domain_id):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def _wait_for_time_to_start(out: Path) -> None:
    deadline = time.monotonic() + TIMEOUT
    log = out / "logs" / "plant.log"
    while not (log.exists() and "starting time" in log.read_text()):
        assert time.monotonic() < deadline, "the plant never started time"
        time.sleep(0.2)


def test_a_run_goes_to_its_end_and_is_the_offline_run(tmp_path, domain_id):
    out = tmp_path / "run"
    proc = _start(domain_id, out, "--scenario", "paper_pump_drop", "--duration", "10")
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, stdout[-2000:] + stderr[-2000:]
    assert f"run_rig: done; time series in {out}/timeseries.csv" in stdout
    assert f"run_rig: bag in {out}/bag" in stdout
    for node in NODES:
        assert (out / "logs" / f"{node}.log").stat().st_size > 0, node
    assert (out / "bag" / "metadata.yaml").exists()
    scenario = get_scenario("paper_pump_drop")
    offline = simulate(type(scenario)(**{**scenario.__dict__, "duration": 10.0})).data
    ros = read_csv(out / "timeseries.csv")
    assert len(ros["t"]) == 1001
    assert np.array_equal(ros["p_bit"], offline["p_bit"]) and np.array_equal(ros["u_c"],
                                                                              offline["u_c"])
    assert not _rig_processes(domain_id)


@pytest.mark.parametrize("observer,args", [("mpd-record", ()),
                                           ("mpd-monitor", ("--no-record",))])
def test_an_observer_that_finishes_before_the_plants_process_ends_is_no_death(
        tmp_path, domain_id, observer, args):
    # the run's one observer: the recorder of a recorded run, the monitor without recording
    out = tmp_path / "run"
    env = _stand_ins(tmp_path, observer_first(observer))
    proc = _start(domain_id, out, "--scenario", "paper_pump_drop", "--duration", "2", *args,
                  env=env)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, stdout[-2000:] + stderr[-2000:]
    assert "died" not in stderr and f"run_rig: done; time series in {out}" in stdout, stderr
    marks = tmp_path / "marks"  # the stand-ins ran, and the observer's process ended first
    assert (marks / "observer").stat().st_mtime < (marks / "plant").stat().st_mtime
    assert len(read_csv(out / "timeseries.csv")["t"]) == 201
    # run_rig.sh shows the observer's log as it grows (its progress, its closing lines)
    assert f"{observer}: wrote 201 samples to {out}/timeseries.csv" in stdout, stdout[-2000:]
    logs = sorted(f.stem for f in (out / "logs").iterdir())
    assert logs == sorted(["plant", "estimator", "controller",
                           "monitor" if args else "recorder"])
    assert not _rig_processes(domain_id)


def test_a_process_that_ends_with_exit_0_before_the_runs_end_is_named(tmp_path, domain_id):
    out = tmp_path / "run"
    proc = _start(domain_id, out, "--mode", "free", "--duration", "600", "--end-wait", "3")
    _wait_for_time_to_start(out)
    (recorder,) = [pid for pid, cmd in _rig_processes(domain_id).items() if "mpd-record" in cmd]
    os.kill(recorder, signal.SIGTERM)  # it closes its bag, writes its time series, exits 0
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 1, stdout[-2000:] + stderr[-2000:]
    assert "run_rig: recorder ended (exit 0) but the plant did not end the run within 3 s, " \
        f"see {out}/logs/recorder.log" in stderr, stderr
    assert not _rig_processes(domain_id)


def test_a_node_that_dies_is_named_and_the_rest_are_stopped(tmp_path, domain_id):
    out = tmp_path / "run"
    proc = _start(domain_id, out, "--mode", "free", "--duration", "600")
    _wait_for_time_to_start(out)
    (estimator,) = [pid for pid, cmd in _rig_processes(domain_id).items()
                    if "estimator_node" in cmd]
    os.kill(estimator, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 1, stdout[-2000:] + stderr[-2000:]
    assert f"run_rig: estimator died (exit -9), see {out}/logs/estimator.log" in stderr \
        or f"run_rig: estimator died (exit 137), see {out}/logs/estimator.log" in stderr, stderr
    assert not _rig_processes(domain_id)


def test_an_interrupted_run_stops_every_process_and_exits_130(tmp_path, domain_id):
    out = tmp_path / "run"
    proc = _start(domain_id, out, "--mode", "free", "--duration", "600")
    _wait_for_time_to_start(out)
    time.sleep(2.0)  # some of the run in the time series
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 130, stdout[-2000:] + stderr[-2000:]
    assert f"run_rig: interrupted; partial time series in {out}/timeseries.csv" in stdout
    assert not _rig_processes(domain_id)
    assert len(read_csv(out / "timeseries.csv")["t"]) > 100
    assert (out / "bag" / "metadata.yaml").exists()  # the recorder closed its bag


def test_bad_arguments_exit_2_with_the_reason(tmp_path, domain_id):
    for args, reason in ((["--mode", "fast"], "--mode must be lockstep or free"),
                         (["--scale", "-1", "--mode", "free"], "--scale must be a positive number"),
                         (["--bogus"], "unknown option --bogus"),
                         (["--end-wait", "0"], "--end-wait must be a whole number of seconds"),
                         (["--design", "fast"], "could not plan the rig")):
        proc = _start(domain_id, tmp_path / "run", *args)
        stdout, stderr = proc.communicate(timeout=TIMEOUT)
        assert proc.returncode == 2 and f"run_rig: error: {reason}" in stderr, (args, stderr)

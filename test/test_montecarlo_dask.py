"""Monte Carlo on Dask workers: a seed gives the same results in process, on 1 and on 2 worker
processes and through a scheduler's address; bad workers, an unreachable scheduler and a worker
with other code are refused with a clear message (exit 2, no traceback)."""

import json
import socket

import dask.config
import pytest
from distributed import Client, LocalCluster
from mpd_rig.cli.montecarlo import main
from mpd_rig.montecarlo import study as mc
from mpd_rig.montecarlo.workers import InProcess, Study, WorkersError, open_workers
from mpd_rig.scenarios import get_scenario

pytestmark = pytest.mark.timeout(600)
SAME = ("plants", "per_run", "summary", "l1_win_rate_iae")


#: the study's settings for these short runs (36 s, the bounds from 35 s)
SHORT = mc.Settings(duration=36.0, oscillation=mc.Oscillation(window=1.0))


def short_scenario():
    """paper_integrated shortened to 36 s (its bounds start at 35 s)."""
    scenario = get_scenario("paper_integrated")
    return type(scenario)(**{**scenario.__dict__, "duration": 36.0})


def cluster(workers):
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                        dashboard_address=":0")


@pytest.mark.slow
def test_a_seed_gives_the_same_results_in_process_and_on_1_or_2_workers(tmp_path):
    scenario = short_scenario()

    def study(folder, workers):
        return Study(scenario, 7, 3, tmp_path / folder, 3, SHORT).run(workers)

    reference = study("in_process", InProcess())
    for n in (1, 2):
        with open_workers(workers=n) as workers:
            assert workers.description.startswith(f"on {n} local worker process")
            result = study(f"workers_{n}", workers)
        for key in SAME:
            assert result[key] == reference[key], (n, key)
    assert len(reference["plants"]["tau"]) == 7


@pytest.mark.slow
def test_the_command_line_runs_on_local_workers_and_on_a_scheduler(tmp_path, capsys,
                                                                   scenario_file):
    args = [str(scenario_file), "-n", "3", "--seed", "4", "--no-plot", "--duration", "36",
            "--oscillation-window", "1"]
    results = {}
    with cluster(1) as running:
        for name, extra in (("in_process", []), ("workers", ["--workers", "2"]),
                            ("scheduler", ["--scheduler", running.scheduler_address])):
            assert main([*args, *extra, "--out", str(tmp_path / name)]) == 0
            results[name] = json.loads((tmp_path / name / "results.json").read_text())
    out = capsys.readouterr().out
    assert "on 2 local worker processes" in out and "on the workers of tcp://" in out
    for name in ("workers", "scheduler"):
        for key in SAME:
            assert results[name][key] == results["in_process"][key], (name, key)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bad_workers_and_unusable_schedulers_exit_2_with_a_message(tmp_path, capsys):
    args = ["paper_integrated", "-n", "3", "--no-plot", "--out", str(tmp_path / "out")]
    with dask.config.set({"distributed.comm.timeouts.connect": "3s"}), cluster(0) as empty:
        cases = {("--workers", "0"): "--workers needs at least one worker, got 0",
                 ("--scheduler", "nowhere"): "cannot connect to the Dask scheduler at 'nowhere'",
                 ("--scheduler", f"tcp://127.0.0.1:{free_port()}"):
                     "cannot connect to the Dask scheduler at 'tcp://127.0.0.1:",
                 ("--scheduler", empty.scheduler_address):
                     f"the Dask scheduler at {empty.scheduler_address} has no worker after 3s"}
        for extra, message in cases.items():
            assert main([*args, *extra]) == 2, extra
            err = capsys.readouterr().err
            assert f"mpd-montecarlo: error: {message}" in err, err
            assert "Traceback" not in err
    for extra in (["--workers", "two"], ["--workers", "1", "--scheduler", "tcp://h:1"]):
        with pytest.raises(SystemExit) as exit_:
            main([*args, *extra])
        assert exit_.value.code == 2
        assert "Traceback" not in capsys.readouterr().err


@pytest.mark.slow
def test_a_worker_with_other_code_or_a_failing_chunk_stops_the_study(tmp_path):
    scenario = short_scenario()
    with cluster(1) as running, Client(running) as client:
        for i, (patch, message) in enumerate((
                ("w.code_version = lambda: 'mpd_rig 0.0.1 sha256:0'",
                 r"a worker on .* runs other code \(mpd_rig 0\.0\.1 sha256:0; here mpd_rig "),
                ("def fail(*args):\n    raise OSError('disk full')\nw.run_chunk = fail",
                 r"chunk 0 failed on the Dask workers: OSError: disk full"))):
            if i:
                client.restart()  # a fresh worker, without the patch of the case before
            client.run(exec, f"import mpd_rig.montecarlo.workers as w\n{patch}", {})
            with open_workers(scheduler=running.scheduler_address) as on_cluster, \
                    pytest.raises(WorkersError, match=message):
                Study(scenario, 2, 1, tmp_path / "chunks", 2, SHORT).run(on_cluster)
        assert not list((tmp_path / "chunks").glob("chunk_*"))  # nothing stored from them

"""Monte Carlo partial results: a killed study resumes where it stopped, with the same results;
another study's, a corrupt or a foreign chunk's files are refused with a clear message."""

import io
import json
import signal
import subprocess
import sys
import textwrap
from dataclasses import replace

import pytest
from mpd_rig.cli.montecarlo import ProgressBar, main
from mpd_rig.montecarlo import study as mc
from mpd_rig.montecarlo.store import MANIFEST, StoreError
from mpd_rig.montecarlo.workers import InProcess, Study
from mpd_rig.scenarios import get_scenario

pytestmark = pytest.mark.timeout(600)


#: the study's settings for these short runs (36 s, the bounds from 35 s)
SHORT = mc.Settings(duration=36.0, oscillation=mc.Oscillation(window=1.0))
SHORT_ARGS = ["--duration", "36", "--oscillation-window", "1"]


def short_scenario(r=340.0):
    scenario = get_scenario("paper_integrated")
    initial = scenario.initial | {"controller": scenario.initial["controller"] | {"r": r}}
    return type(scenario)(**{**scenario.__dict__, "duration": 36.0, "initial": initial})




def files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.slow
def test_a_killed_study_resumes_where_it_stopped(tmp_path, scenario_file, capsys):
    killed, fresh = tmp_path / "killed", tmp_path / "fresh"
    # chunks of 2 plants (--chunk): 3 plants make two chunks, the last of one plant
    args = [str(scenario_file), "-n", "3", "--chunk", "2", "--seed", "5", "--no-plot",
            *SHORT_ARGS]
    # the study is killed (SIGKILL, no clean-up) as its second chunk starts
    script = textwrap.dedent(f"""
        import os, signal
        from mpd_rig.montecarlo import workers as study_workers
        from mpd_rig.cli.montecarlo import main
        run_chunk, started = study_workers.run_chunk, []
        def run_or_die(*args):
            started.append(args)
            if len(started) == 2:
                os.kill(os.getpid(), signal.SIGKILL)
            return run_chunk(*args)
        study_workers.run_chunk = run_or_die
        main({[*args, "--out", str(killed)]!r})
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    stored = files(killed / "chunks")
    assert sorted(stored) == ["chunk_000000.npz", MANIFEST]
    assert not (killed / "results.json").exists()

    assert main([*args, "--out", str(killed)]) == 0
    assert "1 of 2 chunks resumed" in capsys.readouterr().out
    after = files(killed / "chunks")
    assert sorted(after) == ["chunk_000000.npz", "chunk_000001.npz", MANIFEST]
    assert all(after[name] == data for name, data in stored.items())  # kept, not rerun
    assert main([*args, "--out", str(fresh)]) == 0
    a, b = (json.loads((d / "results.json").read_text()) for d in (killed, fresh))
    assert a["resumed_chunks"] == 1 and b["resumed_chunks"] == 0
    assert a["chunk"] == 2 and len(a["plants"]["tau"]) == 3
    for key in ("plants", "per_run", "summary", "l1_win_rate_iae"):
        assert a[key] == b[key], key


@pytest.mark.slow
def test_a_resume_refuses_another_study(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "chunks"
    scenario = short_scenario()
    Study(scenario, 4, 1, folder, 2, SHORT).run(InProcess())
    before = files(folder)
    others = {"seed": dict(seed=2), "runs": dict(n=5), "chunk": dict(chunk=3),
              "scenario_sha256": dict(scenario=short_scenario(341.0)),
              # another range of the delay error e, τ_0 = τ (1 + e), is another study
              "tau_0_error": dict(settings=replace(SHORT, tau_0_error=(-0.5, 0.4))),
              "duration": dict(settings=replace(SHORT, duration=37.0)),
              "oscillation": dict(settings=replace(SHORT, oscillation=mc.Oscillation(2.0)))}
    for key, change in others.items():
        kwargs = dict(scenario=scenario, n=4, seed=1, chunk=2, settings=SHORT) | change
        with pytest.raises(StoreError, match=f"another study .*{key}: "):
            Study(folder=folder, **kwargs)
    with monkeypatch.context() as m:
        m.setitem(mc.RANGES, "tau", (0.0, 2.0, False))
        with pytest.raises(StoreError, match="another study .*ranges: "):
            Study(scenario, 4, 1, folder, 2, SHORT)
    manifest = json.loads((folder / MANIFEST).read_text())
    (folder / MANIFEST).write_text(json.dumps(manifest | {"code_version": "mpd_rig 0.0.1"}))
    with pytest.raises(StoreError, match="another study .*code_version: 'mpd_rig 0.0.1' there"):
        Study(scenario, 4, 1, folder, 2, SHORT)
    (folder / MANIFEST).write_bytes(before[MANIFEST])
    assert files(folder) == before  # nothing was touched
    assert len(Study(scenario, 4, 1, folder, 2, SHORT).done) == 2  # the same study resumes



@pytest.mark.slow
def test_the_command_line_refuses_another_study_or_a_corrupt_chunk(tmp_path, scenario_file,
                                                                    capsys):
    out = tmp_path / "study"
    args = [str(scenario_file), "-n", "3", "--no-plot", *SHORT_ARGS, "--out", str(out)]
    assert main([*args, "--seed", "1"]) == 0
    capsys.readouterr()
    before = files(out / "chunks")
    chunk = out / "chunks" / "chunk_000000.npz"
    for setup, seed, message in (
            (lambda: None, "2", "holds partial results of another study (seed: 1 there, 2 here"),
            (lambda: chunk.write_bytes(before[chunk.name][:100]), "1", "unreadable chunk file")):
        setup()
        assert main([*args, "--seed", seed]) == 2
        err = capsys.readouterr().err
        assert f"mpd-montecarlo: error: {out / 'chunks'}" in err and message in err, err
        assert "Traceback" not in err
    assert files(out / "chunks") == before | {chunk.name: before[chunk.name][:100]}
    # another chunk size is another study (other plants for the seed); no chunk is refused
    assert main([*args, "--seed", "1", "--chunk", "2"]) == 2
    assert "chunk: 1000 there, 2 here" in capsys.readouterr().err
    assert main([*args[:-1], str(tmp_path / "other"), "--chunk", "0"]) == 2
    assert "need at least one plant per chunk, got 0" in capsys.readouterr().err


@pytest.mark.slow
def test_corrupt_or_foreign_chunk_files_are_refused(tmp_path):
    folder = tmp_path / "chunks"
    scenario = short_scenario()
    Study(scenario, 2, 1, folder, 1, SHORT).run(InProcess())  # chunk size 1: 2 chunk files

    def refused(match):
        with pytest.raises(StoreError, match=match):
            Study(scenario, 2, 1, folder, 1, SHORT)

    good = files(folder)
    (folder / "chunk_000001.npz").write_bytes(good["chunk_000001.npz"][:200])  # truncated
    refused(r"chunk_000001.npz: unreadable chunk file .*remove it")
    (folder / "chunk_000001.npz").write_bytes(good["chunk_000000.npz"])  # another chunk's
    refused(r"chunk_000001.npz: its plants are not those of this study's chunk")
    (folder / "chunk_000001.npz").write_bytes(good["chunk_000001.npz"])
    (folder / MANIFEST).write_text("{not json")
    refused(r"manifest.json: unreadable manifest")
    (folder / MANIFEST).unlink()
    refused(r"chunk files without manifest.json")


def test_progress_bar_lines_off_a_terminal():
    stream = io.StringIO()
    bar = ProgressBar(stream)
    for done in (300, 400, 450, 700, 1000):  # 300 resumed, then chunks of various sizes
        bar(done, 1000)
    lines = stream.getvalue().splitlines()
    assert [line.split("] ")[1].split(",")[0] for line in lines] == [
        "300/1000 plants", "400/1000 plants", "700/1000 plants", "1000/1000 plants"]
    assert lines[0].startswith("[" + "#" * 9 + ".")
    assert "left" in lines[1] and "left" not in lines[-1]

"""The rig's one table of processes (mpd_rig.processes.rig_plan): run_rig.sh, the launch file
and the tests' launcher start from it."""

import ast
import re
import shlex
import subprocess
from datetime import datetime
from pathlib import Path

import pytest
from mpd_rig.processes.launcher import executable
from mpd_rig.processes.rig_plan import (
    END_WAIT,
    NODES,
    ProcessDiedError,
    RigRun,
    RunWatch,
    launch_run,
    run_folder,
)
from mpd_rig.scenarios import DEFAULT_SCENARIO, config_dir, scenario_path

ROOT = Path(__file__).resolve().parent.parent


def test_the_plant_starts_last_and_waits_for_every_other_process():
    run = RigRun("s.yaml", "free", 20.0, 60.0, bag="b")
    plan = run.plan()
    assert [n.name for n, _ in plan] == ["estimator", "controller", "recorder", "plant"]
    plant = dict(plan)[NODES[-1]]
    assert "wait_for:=estimator,controller,recorder" in plant
    assert {"time_mode:=free", "time_scale:=20.0", "duration:=60.0",
            "scenario_file:=s.yaml"} <= set(plant)
    assert plant[plant.index("--params-file") + 1] == str(config_dir() / "plant.yaml")
    without = RigRun(csv=None).plan()
    assert [n.name for n, _ in without] == ["estimator", "controller", "plant"]
    assert "wait_for:=estimator,controller" in dict(without)[NODES[-1]]


def test_a_run_has_one_observer_the_recorder_of_a_recorded_run_else_the_monitor():
    run = RigRun("s.yaml", bag="b", bag_split=("--max-bag-size", "100"), namespace="rig2",
                 quiet=False)
    plan = dict((n.name, args) for n, args in run.plan())
    assert list(plan) == ["estimator", "controller", "recorder", "plant"]
    recorder = plan["recorder"]
    assert recorder[:recorder.index("--ros-args")] == [
        "b", "--max-bag-size", "100", "--csv", "timeseries.csv"]
    assert "__ns:=/rig2" in recorder
    assert run.follower() == "recorder"
    # without a bag: the monitor; without a CSV either: no observer
    assert [n.name for n, _ in RigRun().plan()] == [
        "estimator", "controller", "monitor", "plant"]
    assert RigRun().follower() == "monitor" and RigRun(csv=None).follower() is None
    alone = RigRun(csv=None, bag="b")  # a bag without a time series: records until stopped
    assert [n.name for n in alone.started()] == ["estimator", "controller", "recorder", "plant"]
    assert alone.arguments(NODES[3]) == ["b"]
    assert alone.awaited() == ["estimator", "controller", "recorder"]
    assert alone.follower() is None


def test_a_namespace_moves_every_process_and_its_clock():
    for node, args in RigRun(namespace="rig2", bag="b").plan():
        assert args[args.index("-r") + 1] == "__ns:=/rig2", node.name
        assert "/clock:=/rig2/clock" in args, node.name
    monitor = RigRun(quiet=False).arguments(NODES[2])
    assert monitor == ["--csv", "timeseries.csv"]  # no namespace: no ROS arguments at all


def test_a_controller_of_your_own_takes_the_controllers_place():
    run = RigRun("s.yaml", bag="b", controller_command=["python", "my_ctrl.py", "--fast"])
    plan = dict((n.name, (n, args)) for n, args in run.plan())
    node, args = plan["controller"]
    assert (node.executable, node.package) == ("python", "")
    assert args[:4] == ["my_ctrl.py", "--fast", "--ros-args", "-r"]
    assert "__node:=controller" in args and "--params-file" not in args  # not ours
    assert {"use_sim_time:=true", "scenario_file:=s.yaml"} <= set(args)
    unrecorded = RigRun("s.yaml", controller_command=["python", "my_ctrl.py"])
    for observer, observed in (("recorder", run), ("monitor", unrecorded)):
        args = dict((n.name, a) for n, a in observed.plan())[observer]
        assert "--no-controller-state" in args  # it may publish no state
        # r of the progress line: the scenario's and the well's
        assert args[args.index("--scenario") + 1] == "s.yaml"
        assert args[args.index("--well") + 1] == str(config_dir() / "well.yaml")
    assert "--no-controller-state" not in dict(RigRun(bag="b").plan())[NODES[3]]
    assert "--no-controller-state" not in dict(RigRun().plan())[NODES[2]]
    given = RigRun(controller_command=["ctrl"], params_files={"controller": "/c.yaml"})
    args = dict((n.name, a) for n, a in given.plan())["controller"]
    assert args[args.index("--params-file") + 1] == "/c.yaml"


def test_bad_runs_are_refused():
    for bad in ({"mode": "fast"}, {"scale": 0.0}, {"duration": -1.0},
                {"params_files": {"monitor": "x.yaml"}}):
        with pytest.raises(ValueError):
            RigRun(**bad)
    with pytest.raises(ValueError, match="unknown design 'fast'; the designs are: default"):
        RigRun(design="fast")
    with pytest.raises(ValueError, match="not for a controller command of your own"):
        RigRun(design="paper", controller_command=["ctrl"])


def test_a_design_is_our_controllers_parameter():
    args = dict((n.name, a) for n, a in RigRun(design="paper").plan())
    assert "design:=paper" in args["controller"]
    assert not any("design:=" in a for name, argv in args.items() if name != "controller"
                   for a in argv)
    assert not any("design:=" in a for a in dict(
        (n.name, a) for n, a in RigRun().plan())["controller"])


def test_the_live_view_is_the_option_of_the_observer_that_writes_the_time_series():
    for run, observer in ((RigRun(live="0.0.0.0:9000", namespace="rig2", bag="bag"), "recorder"),
                          (RigRun(live="0.0.0.0:9000", namespace="rig2"), "monitor")):
        plan = dict((n.name, a) for n, a in run.plan())
        argv = plan[observer]
        assert argv[argv.index("--live"):argv.index("--ros-args")] == ["--live", "0.0.0.0:9000"]
        assert not any("--live" in a for name, a in plan.items() if name != observer)
    assert "--live" not in dict((n.name, a) for n, a in RigRun().plan())["monitor"]
    with pytest.raises(ValueError, match="observer that writes the time series"):
        RigRun(csv=None, live="8765")
    with pytest.raises(ValueError, match=r"\[HOST:\]PORT"):
        RigRun(live="host:")
    out = subprocess.run([executable("mpd-rig-plan"), "--csv", "t.csv", "--bag", "b", "--live",
                          "8766"], capture_output=True, text=True, timeout=60, check=True).stdout
    assert "\t--live\t8766" in next(line for line in out.splitlines()
                                     if line.startswith("recorder"))


def test_every_executable_is_a_console_script_of_its_package():
    for node in NODES:
        setup = (ROOT / "src" / node.package / "setup.py").read_text()
        cfg = (ROOT / "src" / node.package / "setup.cfg").read_text()
        assert re.search(rf"['\"]{re.escape(node.executable)} = ", setup + cfg), node


def test_the_launch_file_declares_what_launch_run_reads():
    path = ROOT / "src" / "mpd_rig" / "launch" / "rig.launch.py"
    tree = ast.parse(path.read_text())
    (args,) = [n.value for n in tree.body if isinstance(n, ast.Assign)
               and getattr(n.targets[0], "id", "") == "ARGUMENTS"]
    # a default is a string, or the one constant the launch file imports: DEFAULT_SCENARIO
    names = {"DEFAULT_SCENARIO": DEFAULT_SCENARIO}
    defaults = {k.value: names[v.elts[0].id] if isinstance(v.elts[0], ast.Name)
                else v.elts[0].value for k, v in zip(args.keys, args.values, strict=True)}
    run = launch_run(defaults)  # the launch file's defaults make a valid run
    assert run.scenario_file == str(scenario_path(DEFAULT_SCENARIO).resolve())
    assert defaults["scenario"] == DEFAULT_SCENARIO and run.design == ""
    assert launch_run({**defaults, "design": "gentle"}).design == "gentle"
    assert run.live == "" and launch_run({**defaults, "live": "8765"}).live == "8765"
    assert run.duration > 0 and run.mode == "lockstep" and run.bag.endswith("bag")
    assert launch_run({**defaults, "record": "false", "duration": "30"}).bag is None
    with pytest.raises(ValueError, match="record"):
        launch_run({**defaults, "record": "maybe"})


def test_mpd_rig_plan_prints_the_table_for_run_rig_sh(tmp_path):
    out = subprocess.run([executable("mpd-rig-plan"), "--mode", "lockstep", "--scale", "1.0",
                          "--duration", "12.0", "--csv", str(tmp_path / "ts.csv"), "--bag",
                          str(tmp_path / "bag"), "--max-bag-duration", "5", "--params-file",
                          "plant", str(tmp_path / "p.yaml")],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    lines = [line.split("\t") for line in out.splitlines()]
    assert [line[0] for line in lines] == ["estimator", "controller", "recorder", "plant"]
    assert lines[2][1:] == ["mpd-record", str(tmp_path / "bag"), "--max-bag-duration", "5",
                            "--csv", str(tmp_path / "ts.csv"), "--quiet"]
    assert str(tmp_path / "p.yaml") in lines[3] and "duration:=12.0" in lines[3]
    bad = subprocess.run([executable("mpd-rig-plan"), "--params-file", "pump", "x.yaml"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown nodes ['pump']" in bad.stderr
    for design, rc in (("paper", 0), ("fast", 2)):
        out = subprocess.run([executable("mpd-rig-plan"), "--design", design],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == rc, out.stderr
    assert "-p\tdesign:=paper" in subprocess.run(
        [executable("mpd-rig-plan"), "--design", "paper"], capture_output=True, text=True,
        timeout=60).stdout


def test_mpd_rig_plan_prints_one_hosts_processes_as_shell_lines(tmp_path):
    # docs/deployment.md, "Across hosts": each host starts its own processes of the one plan
    base = [executable("mpd-rig-plan"), "--mode", "free", "--csv", str(tmp_path / "t s.csv")]
    out = subprocess.run(base + ["--only", "plant,monitor", "--shell"], capture_output=True,
                         text=True, timeout=60, check=True).stdout.splitlines()
    assert [shlex.split(line)[0] for line in out] == ["mpd-monitor", "plant_node"]
    assert shlex.split(out[0])[1:3] == ["--csv", str(tmp_path / "t s.csv")]  # quoted
    assert "time_mode:=free" in shlex.split(out[1])
    # the plant still waits for every process of the run, wherever it runs
    assert "wait_for:=estimator,controller,monitor" in shlex.split(out[1])
    bad = subprocess.run(base + ["--only", "pump"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "['pump']" in bad.stderr


def test_a_launch_writes_a_new_folder_per_run_and_refuses_a_used_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    now = datetime(2030, 1, 2, 3, 4, 5)
    first = run_folder("", "paper_steps", now)
    assert first == tmp_path / "runs" / "20300102_030405_paper_steps"
    first.mkdir(parents=True)
    assert run_folder("", "paper_steps", now) == first.with_name(first.name + "_2")
    values = {"scenario": DEFAULT_SCENARIO, "mode": "lockstep", "scale": "1.0",
              "namespace": "", "duration": "", "record": "true", "out": ""}
    run = launch_run(values)  # the default: a new folder below the working directory
    assert Path(run.csv).parent.parent == tmp_path / "runs"
    assert Path(run.csv).parent.name.endswith("_" + DEFAULT_SCENARIO)
    assert run.bag == str(Path(run.csv).parent / "bag")
    # a folder given with out:= is taken when new or empty, refused when it holds anything
    assert run_folder("new", "s", now) == tmp_path / "new"
    (tmp_path / "empty").mkdir()
    assert launch_run({**values, "out": "empty"}).csv == str(tmp_path / "empty" /
                                                               "timeseries.csv")
    (tmp_path / "used" / "bag").mkdir(parents=True)
    (tmp_path / "file").write_text("x")
    for used in ("used", "file"):
        with pytest.raises(ValueError, match=f"out:={used}: .* is not an empty folder"):
            launch_run({**values, "out": used})


def test_the_launch_ends_the_run_as_run_rig_sh_does():
    names = ["estimator", "controller", "monitor", "plant"]
    # a process that dies, at once or later: the run is stopped, naming it
    with pytest.raises(ProcessDiedError, match=r"monitor died \(exit 2\)"):
        RunWatch(names).exited("monitor", 2)
    watch = RunWatch(names)
    with pytest.raises(ProcessDiedError, match="plant died"):
        watch.exited("plant", -9)
    assert watch.exited("monitor", 1) == ""  # the exits of the stop that follows
    # the run's end: the plant exits 0, then the monitor after writing the end
    watch = RunWatch(names)
    assert watch.exited("plant", 0) == ""
    assert watch.exited("controller", 0) == ""
    assert watch.exited("monitor", 0) == "end"
    assert watch.exited("estimator", 1) == ""  # stopped by the launch
    assert RunWatch(["estimator", "controller", "plant"]).exited("plant", 0) == "end"
    # a recorded run: its observer, the recorder, ends the launch
    recorded = RunWatch(["estimator", "controller", "recorder", "plant"], "recorder")
    assert recorded.exited("plant", 0) == "" and recorded.exited("recorder", 0) == "end"
    alone = RunWatch(["estimator", "controller", "recorder", "plant"], None)
    assert alone.exited("plant", 0) == "end"  # a recorder without a time series: stopped
    # the monitor (or a controller of your own) done before the plant's exit 0: the run
    # ends when the plant ends in time, else the process counts as dead
    watch = RunWatch(names)
    assert watch.exited("monitor", 0) == "wait"
    assert watch.exited("plant", 0) == "end"
    watch.check("monitor")
    watch = RunWatch(names)
    assert watch.exited("controller", 0) == "wait"
    with pytest.raises(ProcessDiedError, match=f"controller ended .* within {END_WAIT:g} s"):
        watch.check("controller")
    # Ctrl-C: the launch stops everything, no exit counts
    watch = RunWatch(names)
    watch.stopping()
    assert watch.exited("plant", 130) == ""


def test_the_launch_file_watches_every_process_through_the_run_watch():
    text = (ROOT / "src" / "mpd_rig" / "launch" / "rig.launch.py").read_text()
    assert "run = launch_run(values)" in text  # the folder checks before any action
    assert "watch = RunWatch(list(actions), run.follower())" in text
    assert ("[RegisterEventHandler(OnProcessExit(target_action=action, on_exit=on_exit(name)))"
            "\n            for name, action in actions.items()]") in text
    assert "verdict = watch.exited(name, event.returncode)" in text
    assert "OpaqueFunction(function=lambda _c: watch.check(name))" in text
    assert "OnShutdown(on_shutdown=lambda _e, _c: watch.stopping())" in text

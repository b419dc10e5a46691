"""Bring your own controller: the example controller node (examples/pi_controller.py) in place
of ours, end to end, and what the rig does when such a controller is slow, sends garbage or
dies (README, "Bring your own controller")."""

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from mpd_rig.processes.launcher import executable
from mpd_rig.timeseries import read_csv

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "pi_controller.py"
FAULTY = ROOT / "test" / "controllers" / "faulty_pi.py"
RUN_TIMEOUT = 240.0
MODE_PI = 3.0

SCENARIO = """name: external_step
description: a set-point step for a controller of your own
duration: {duration}
initial:
  controller: {{r: 320.0}}
events:
  - {{t: 10.0, node: controller, parameter: r, value: 330.0}}
"""


def run(rig, tmp_path, command, duration=60.0, mode="lockstep", controller=None,
        label="run"):
    """A rig with ``command`` as its controller, run and then stopped (the next run shares
    the domain); returns (time series, processes, the controller's exit code or None if it
    was still running)."""
    scenario = tmp_path / f"{label}.yaml"
    scenario.write_text(SCENARIO.format(duration=duration))
    params = {"plant": {"time_mode": mode, "time_scale": 4.0, "duration": duration},
              "controller": dict(controller or {})}
    r = rig(label, scenario=str(scenario), params=params, controller_command=command)
    r.start_rig()
    assert r.wait("plant", RUN_TIMEOUT) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0, r.log("monitor")[-3000:]
    code = None if r.alive("controller") else r.wait("controller", 1.0)
    r.stop_all()
    return read_csv(r.workdir / "timeseries.csv"), r, code


def test_the_example_controller_runs_the_rig_in_lock_step(rig, tmp_path):
    data, r, code = run(rig, tmp_path, [sys.executable, str(EXAMPLE)])
    assert code is None, r.log("controller")
    assert len(data["t"]) == 6001
    assert not np.isnan(data["u_c"]).any(), "a control instant went unanswered"
    assert (data["mode"] == MODE_PI).all()
    # bumpless start at zero error: the first command is the plant's own opening
    assert abs(data["u_c"][0] - data["z_c"][0]) < 1e-9
    # the scenario's set-point step (file, not our controller) reached it and it tracks
    before, after = data["t"] < 10.0, data["t"] >= 40.0
    assert np.max(np.abs(data["p_bit"][before] - 320.0)) < 0.05
    assert np.max(np.abs(data["p_bit"][after] - 330.0)) < 1.0
    assert "rejected choke command" not in r.log("plant")


def test_a_slow_controller_changes_nothing_in_lock_step(rig, tmp_path):
    # the lock-step plant waits for each answer, so 50 ms of wall time per command is
    # invisible in the result: the run is the fast run, sample for sample
    fast, _, _ = run(rig, tmp_path, [sys.executable, str(EXAMPLE)], duration=10.0,
                     label="fast")
    slow, r, _ = run(rig, tmp_path, [sys.executable, str(FAULTY)], duration=10.0, label="slow",
                     controller={"fault": "slow", "delay": 0.05})
    assert len(slow["t"]) == 1001
    assert np.array_equal(fast["p_bit"], slow["p_bit"])
    assert np.array_equal(fast["u_c"], slow["u_c"])
    assert "command_stale" not in r.log("plant")


def test_a_controller_late_with_its_first_command_is_waited_for(rig, tmp_path):
    # before the first command there is nothing to hold: the lock-step plant waits up to its
    # start_timeout (re-sending the frame), not command_timeout, so the run is the normal one
    fast, _, _ = run(rig, tmp_path, [sys.executable, str(EXAMPLE)], duration=10.0,
                     label="prompt")
    late, r, _ = run(rig, tmp_path, [sys.executable, str(FAULTY)], duration=10.0,
                     label="late", controller={"fault": "late", "delay": 4.0})
    assert np.array_equal(fast["p_bit"], late["p_bit"])
    log = r.log("plant")
    assert "re-sending the frame of sample 0" in log and "command_stale" not in log


def test_garbage_commands_are_refused_and_change_nothing(rig, tmp_path):
    clean, r, _ = run(rig, tmp_path, [sys.executable, str(EXAMPLE)], duration=20.0,
                      label="clean")
    assert "mpd/choke_command 401 accepted, 0 rejected" in r.log("plant")
    dirty, r, _ = run(rig, tmp_path, [sys.executable, str(FAULTY)], duration=20.0,
                      label="garbage", controller={"fault": "garbage"})
    # the plant's state is the clean run's: not one refused command was applied (the
    # monitor's u_c column records the commands as published, refused ones included)
    assert np.array_equal(clean["p_bit"], dirty["p_bit"])
    assert np.array_equal(clean["z_c"], dirty["z_c"])
    log = r.log("plant")
    assert "rejected choke command for step 0: u_c = nan is not an opening" in log
    # five refused per command of the 401; at step 0 the "step − 1" one is the valid one again
    assert "mpd/choke_command 402 accepted, 2004 rejected" in log, log[-2000:]


def test_a_controller_that_dies_leaves_the_last_opening_and_an_alarm(rig, tmp_path):
    data, r, code = run(rig, tmp_path, [sys.executable, str(FAULTY)], duration=20.0,
                        label="dies", controller={"fault": "die", "fault_at": 5.0})
    assert code == 3
    log = r.log("plant")
    assert "command_stale" in log, log[-3000:]
    late = data["t"] >= 5.0
    held = data["u_c"][late]
    assert np.all(held == held[0]), "the plant must hold the last command"
    assert len(data["t"]) == 2001  # the run went on to its end


@pytest.mark.wallclock
@pytest.mark.parametrize("scale", [2.0])
def test_the_example_controller_runs_free_running(rig, tmp_path, scale):
    scenario = tmp_path / "free.yaml"
    scenario.write_text(SCENARIO.format(duration=30.0))
    params = {"plant": {"time_mode": "free", "time_scale": scale, "duration": 30.0}}
    r = rig("free", scenario=str(scenario), params=params,
            controller_command=[sys.executable, str(EXAMPLE)])
    r.start_rig()
    assert r.wait("plant", RUN_TIMEOUT) == 0, r.log("plant")[-3000:]
    assert r.wait("monitor", 60.0) == 0
    data = read_csv(r.workdir / "timeseries.csv")
    answered = data["t"] >= 1.0
    assert not np.isnan(data["u_c"][answered]).any()
    assert (data["mode"][answered] == MODE_PI).all()
    assert data["p_bit"][-1] > 325.0  # the step at 10 s was followed


def test_a_live_event_reaches_the_example_controller(rig, tmp_path, ros, spin_until):
    # `mpd-event controller r 330 --at 10` as the example receives it: a ScenarioEvent on
    # mpd/events, relayed by the plant on mpd/relayed_events, applied at its stamp; the plant
    # starts time only once this test subscribes
    from mpd_common.ros.time import to_time_msg
    from mpd_interfaces.msg import ScenarioEvent, TopsideFrame

    node, _ = ros
    scenario = tmp_path / "flat.yaml"
    scenario.write_text(SCENARIO.format(duration=50.0).split("events:")[0])
    params = {"plant": {"time_mode": "lockstep", "duration": 50.0,
                        "wait_for": "estimator,controller,monitor,tester"}}
    r = rig("live", scenario=str(scenario), params=params,
            controller_command=[sys.executable, str(EXAMPLE)])
    run = r.run_plan("timeseries.csv")
    run.quiet = False  # the monitor's progress lines: r without a controller state
    for process, arguments in run.plan():
        r.start(process.name, [executable(process.executable), *arguments])
    from rclpy.qos import DurabilityPolicy, QoSProfile

    # transient local, as mpd-event publishes; the plant is the one subscriber
    events = node.create_publisher(ScenarioEvent, "/mpd/events", QoSProfile(
        depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    spin_until(lambda: any(i.node_name == "controller" for i in
                           node.get_subscriptions_info_by_topic("/mpd/relayed_events")),
               "the controller's subscription to the relayed events")
    spin_until(lambda: events.get_subscription_count() >= 2
               and [i.node_name for i in node.get_subscriptions_info_by_topic(
                   "/mpd/events")] == ["plant", "plant"], "the plant's two subscriptions alone")
    events.publish(ScenarioEvent(node="controller", parameter="r", value="330.0",
                                 stamp_apply=to_time_msg(10.0), source="test"))
    node.create_subscription(TopsideFrame, "/mpd/topside", lambda m: None, 2000)
    spin_until(lambda: not r.alive("plant"), "the end of the run", timeout=RUN_TIMEOUT)
    assert r.wait("monitor", 60.0) == 0
    data = read_csv(r.workdir / "timeseries.csv")
    assert np.max(np.abs(data["p_bit"][data["t"] < 10.0] - 320.0)) < 0.05
    assert np.max(np.abs(data["p_bit"][data["t"] >= 40.0] - 330.0)) < 1.0
    # the progress lines take r from the scenario (320) and the relayed event (330 at 10 s)
    lines = re.findall(r"^t = +([\d.]+) s .* r +(\S+) bar", r.log("monitor"), re.M)
    assert lines, r.log("monitor")
    assert all(float(r_) == (330.0 if float(t) >= 10.0 else 320.0) for t, r_ in lines), lines

"""Bad data fed into a running rig: rejected with a logged reason, nothing crashes."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from mpd_common.ros import topics
from mpd_common.ros.frames import make_frame
from mpd_common.ros.time import from_time_msg, to_time_msg
from mpd_interfaces.msg import (
    Alarm,
    BottomholeEstimateFrame,
    ChokeCommand,
    ControllerState,
    RigStatus,
    TopsideFrame,
)
from mpd_rig.cli.ros_client import set_parameters
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock

TIMEOUT = 60.0


def test_nan_command_and_nan_measurement_are_rejected(rig, ros, spin_until):
    node, executor = ros
    status, states = [], []
    node.create_subscription(RigStatus, topics.RIG_STATUS.name, status.append,
                             topics.RIG_STATUS.qos)
    state_sub = node.create_subscription(ControllerState, topics.CONTROLLER_STATE.name,
                                         states.append, topics.CONTROLLER_STATE.qos)
    node.create_subscription(TopsideFrame, topics.TOPSIDE.name, lambda m: None,
                             topics.TOPSIDE.qos)
    pub_cmd = node.create_publisher(ChokeCommand, topics.COMMAND.name, topics.COMMAND.qos)
    pub_top = node.create_publisher(TopsideFrame, topics.TOPSIDE.name, topics.TOPSIDE.qos)
    r = rig(scenario="paper_integrated", wait_for=("estimator", "controller", "tester"),
            params={"plant": {"pause_at": 5.0, "duration": 30.0}})
    for name in ("estimator", "controller", "plant"):
        r.start_node(name)

    spin_until(lambda: status and status[-1].paused, "the pause at 5 s")
    # matched both ways: the controller state is volatile, so a state published before the
    # controller's writer has matched this reader is lost (seen once on a loaded CI machine)
    spin_until(lambda: pub_top.get_subscription_count() >= 2 and pub_cmd.get_subscription_count()
               >= 1 and state_sub.get_publisher_count() >= 1, "subscribers and publishers")
    settled = time.monotonic() + 0.5  # the writers' side of the match, as the observers' gate
    spin_until(lambda: time.monotonic() > settled, "the match to settle")
    bad_cmd = ChokeCommand(step=500, u_c=math.nan)
    pub_cmd.publish(bad_cmd)
    pub_cmd.publish(ChokeCommand(step=500, u_c=1.7))
    bad = make_frame(TopsideFrame, step=[500], t=[5.0], dt=0.01, p_pump=[math.nan],
                     p_choke=[20.0], q_pump=[0.01], q_choke=[0.013], q_back=[0.003], z_c=[0.3],
                     u_c_held=[0.3], telemetry_count=[0])
    pub_top.publish(bad)
    spin_until(lambda: "rejected choke command" in r.log("plant")
               and "rejected top-side sample 500: p_pump = nan" in r.log("estimator"),
               "the rejections")
    spin_until(lambda: states and states[-1].step == 500, "the controller to answer step 500")
    assert states[-1].law == "hold" and math.isnan(states[-1].p_bit_fb)
    client = AsyncParameterClient(node, "plant")
    assert client.wait_for_services(timeout_sec=TIMEOUT)
    set_parameters(executor, client, [Parameter("paused", value=False)], TIMEOUT, "plant")
    spin_until(lambda: not r.alive("plant"), "the end of the run")
    assert r.wait("plant", 1.0) == 0, r.log("plant")[-2000:]
    assert r.alive("estimator") and r.alive("controller")
    late = [s for s in states if s.step > 1000]
    assert late and all(abs(s.p_bit_fb - 340.0) < 5.0 for s in late[-100:])
    assert "2 rejected so far" in r.log("plant") or "1 rejected so far" in r.log("plant")


def test_top_side_samples_that_never_arrive_are_counted_and_logged(rig, ros, spin_until):
    node, executor = ros
    estimates = []
    node.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name, estimates.append,
                             topics.ESTIMATE.qos)
    pub_top = node.create_publisher(TopsideFrame, topics.TOPSIDE.name, topics.TOPSIDE.qos)
    r = rig(scenario="paper_integrated")
    r.start_node("estimator")
    spin_until(lambda: pub_top.get_subscription_count() >= 1, "the estimator")

    def frame(steps):
        n = len(steps)
        return make_frame(TopsideFrame, step=steps, t=[0.01 * k for k in steps], dt=0.01,
                          p_pump=[150.0] * n, p_choke=[20.0] * n, q_pump=[0.01] * n,
                          q_choke=[0.013] * n, q_back=[0.003] * n, z_c=[0.3] * n,
                          u_c_held=[0.3] * n, telemetry_count=[0] * n)

    pub_top.publish(frame([0, 1, 2, 3, 4]))
    pub_top.publish(frame([10, 11, 12, 13, 14]))  # 5..9 never sent
    spin_until(lambda: sum(len(e.step) for e in estimates) >= 10, "the estimates")
    spin_until(lambda: "samples 5..9 never arrived on /mpd/topside (5 so far)"
               in r.log("estimator"), "the warning")
    assert [s for e in estimates for s in e.step] == [0, 1, 2, 3, 4, 10, 11, 12, 13, 14]
    wrong_dt = frame([15, 16, 17, 18, 19])
    wrong_dt.dt = 0.0
    pub_top.publish(wrong_dt)
    spin_until(lambda: "its dt = 0.0 s, but this node takes samples every 0.01 s"
               in r.log("estimator"), "the refusal of a frame with another dt")
    pub_top.publish(frame([15, 16, 17, 18, 19]))  # the same samples, right: taken
    spin_until(lambda: sum(len(e.step) for e in estimates) >= 15, "the estimates of 15..19")
    assert [s for e in estimates for s in e.step][10:] == [15, 16, 17, 18, 19]


def test_a_set_point_outside_the_window_is_clamped_with_an_alarm_that_clears(rig, ros,
                                                                             spin_until,
                                                                             tmp_path):
    node, _ = ros
    alarms: list[Alarm] = []
    node.create_subscription(Alarm, topics.ALARMS.name, alarms.append, topics.ALARMS.qos)
    scenario = tmp_path / "clamped.yaml"
    scenario.write_text("name: clamped\nduration: 12.0\ninitial:\n  controller: {r: 320.0}\n"
                        "events:\n"
                        "  - {t: 4.0, node: controller, parameter: r, value: 500.0}\n"
                        "  - {t: 8.0, node: controller, parameter: r, value: 340.0}\n")
    # the alarms keep a history (transient local): the test node need not be waited for
    r = rig(scenario=str(scenario), params={"plant": {"duration": 12.0}})
    r.start_rig()
    spin_until(lambda: not r.alive("plant"), "the end of the run")
    assert r.wait("plant", 1.0) == 0, r.log("plant")[-2000:]
    spin_until(lambda: len([a for a in alarms if a.code == "setpoint_clamped"]) >= 2,
               "the raise and the clear")
    raised, cleared = [a for a in alarms if a.code == "setpoint_clamped"]
    assert raised.active and not cleared.active
    # clamped into the window below p_frac = 420 bar (by the controller's margin)
    assert raised.value == 500.0 and 400.0 < raised.limit < 420.0
    assert raised.message == f"r = 500 bar is outside the window; using {raised.limit:g} bar"
    assert cleared.message == "r = 340 bar is inside the window again"
    assert 4.0 <= from_time_msg(raised.header.stamp) < 4.1
    assert 8.0 <= from_time_msg(cleared.header.stamp) < 8.1


def test_a_clock_that_goes_back_or_far_ahead_is_logged(rig, ros, spin_until):
    node, executor = ros
    pub = node.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
    diag = {}
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, lambda m: diag.update(
        {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}),
        topics.DIAGNOSTICS.qos)
    r = rig(scenario="paper_integrated")
    r.start_node("estimator")
    spin_until(lambda: pub.get_subscription_count() >= 1, "the estimator's /clock")

    def tick(t):  # one /clock message, given time to arrive (the reader keeps only the last)
        pub.publish(Clock(clock=to_time_msg(t)))
        settle = time.monotonic() + 0.5
        spin_until(lambda: time.monotonic() > settle, "the clock to arrive")

    for t in (5.0, 5.25, 2.0, 100.0):
        tick(t)
    spin_until(lambda: "/clock jumped ahead by 98.000 s" in r.log("estimator"), "the jump ahead")
    log = r.log("estimator")
    assert "/clock jumped back by 3.250 s, from t = 5.250 s to 2.000 s: is another node " \
           "publishing /clock? (1 so far)" in log
    assert "jumped ahead by 5.000" not in log  # the first /clock message sets the time
    assert log.count("/clock jumped") == 2  # 5.0 -> 5.25 is the clock going on
    spin_until(lambda: diag.get("mpd/estimator", {}).get("/clock jumps ahead") == "1",
               "the jumps on /diagnostics")
    assert diag["mpd/estimator"]["/clock jumps back"] == "1"

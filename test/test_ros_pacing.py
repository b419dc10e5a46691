"""Lock-step flow control: the plant holds time for a lagging observer, forgets a silent one."""

import re
import time

import pytest
from mpd_common.ros import topics
from mpd_interfaces.msg import ObserverProgress, RigStatus
from mpd_rig.cli.ros_client import set_parameters
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

# an observer is forgotten after a wall-time silence
pytestmark = pytest.mark.wallclock

TIMEOUT = 90.0


def test_plant_waits_for_a_lagging_observer_and_forgets_a_silent_one(rig, ros):
    node, executor = ros
    status: list[RigStatus] = []
    node.create_subscription(RigStatus, topics.RIG_STATUS.name, status.append,
                             topics.RIG_STATUS.qos)
    pub = node.create_publisher(ObserverProgress, topics.PROGRESS.name, topics.PROGRESS.qos)
    r = rig(scenario="paper_integrated", wait_for=("estimator", "controller"),
            params={"plant": {"duration": 100.0, "observer_max_lag": 300, "paused": True,
                              "observer_silence": 3.0}})
    r.start_rig(csv=None)

    def spin(seconds, report_step=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if report_step is not None:  # an observer that claims to be stuck at this step
                pub.publish(ObserverProgress(node="slow_observer", step=report_step))
            executor.spin_once(timeout_sec=0.05)

    # the plant starts paused and goes on once it has heard from the observer: discovery of
    # this test's publisher may come after the plant's own peers, and time may not run before
    deadline = time.monotonic() + TIMEOUT
    while "observer 'slow_observer' reports progress" not in r.log("plant"):
        assert time.monotonic() < deadline, "the plant never heard from the observer"
        spin(0.1, report_step=0)
    client = AsyncParameterClient(node, "plant")
    assert client.wait_for_services(timeout_sec=TIMEOUT)
    (res,) = set_parameters(executor, client, [Parameter("paused", value=False)], TIMEOUT,
                            "plant")
    assert res.successful, res.reason
    while not (status and status[-1].running and status[-1].step > 0):
        assert time.monotonic() < deadline, "the rig did not start"
        spin(0.1, report_step=0)
    spin(6.0, report_step=0)
    # the plant checks before each frame (5 samples, ending at the control instants 5, 10, ...):
    # the frame starting at step 301 would put it more than 300 steps ahead of step 0
    held = status[-1].step  # the next step to take: the newest out is 300
    assert held == 301, f"plant at step {held}; it should hold once 301 samples are out"
    spin(3.0, report_step=0)
    assert status[-1].step == held, "the plant advanced past a lagging observer"
    spin(3.0, report_step=1000)  # the observer catches up: time goes on
    assert status[-1].step == 1301
    spin(5.0)  # silent for more than observer_silence (3 s): forgotten, the run completes
    assert status[-1].step > 1301, "the plant still waits for an observer silent for 5 s"
    assert r.wait("plant", TIMEOUT) == 0, r.log("plant")[-2000:]
    assert "observer 'slow_observer' silent" in r.log("plant")
    # the plant says how long it held time for observers: about 9 s at step 301, the rest of
    # the 3 s at step 1301 and the 3 s of silence before it forgot the observer there
    held = float(re.search(r"held time for lagging observers: ([0-9.]+) s", r.log("plant"))[1])
    assert 10.0 < held < 25.0, held

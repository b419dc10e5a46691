"""A third-party choke controller for the MPD rig (README, "Bring your own controller"): PI on
the estimated bottomhole pressure, one ChokeCommand per control instant.
Run: scripts/run_rig.sh --controller "python examples/pi_controller.py"
"""
import contextlib
import math

import rclpy
from builtin_interfaces.msg import Time
from mpd_common import yamlio
from mpd_common.scenario import load_scenario
from mpd_interfaces.msg import BottomholeEstimateFrame, ChokeCommand, ScenarioEvent, TopsideFrame
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile

PERIOD, EPS = 0.05, 1e-6  # control period [s]; time tolerance [s]


def stamp(t: float) -> Time:
    sec, nanosec = divmod(round(t * 1e9), 10**9)
    return Time(sec=sec, nanosec=nanosec)


class PIController(Node):
    def __init__(self) -> None:
        super().__init__("controller")
        self.set_parameters([Parameter("use_sim_time", value=True)])  # the plant's /clock
        self.declare_parameter("r", 340.0)  # set-point [bar]
        self.declare_parameter("kp", -0.0465)  # opening per bar (the rig's SIMC PI)
        self.declare_parameter("ti", 17.7)  # integral time [s]
        self.pending = []  # (t [s], r [bar]): set-point changes still to come
        if path := self.declare_parameter("scenario_file", "").value:
            scenario = load_scenario(path)
            if "r" in scenario.initial.get("controller", {}):
                self.set_parameters([Parameter("r", value=float(
                    scenario.initial["controller"]["r"]))])
            self.pending = [(e.t, float(e.value)) for e in scenario.events
                            if e.node == "controller" and e.parameter == "r"]
        self.z_c, self.waiting = {}, None  # plant openings by step, until the first command
        self.u_i, self.next_t, self.last = None, 0.0, None
        self.pub = self.create_publisher(ChokeCommand, "mpd/choke_command", 2000)
        self.create_subscription(TopsideFrame, "mpd/topside", self.on_topside, 2000)
        self.create_subscription(BottomholeEstimateFrame, "mpd/estimate", self.on_estimate, 2000)
        # the events as the plant relays them (the plant alone takes mpd/events), with
        # their history: an event relayed before this subscription matched still comes
        self.create_subscription(ScenarioEvent, "mpd/relayed_events", self.on_event,
                                 QoSProfile(depth=100,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def on_topside(self, frame: TopsideFrame) -> None:
        if self.u_i is None:
            self.z_c.update(zip(frame.step, frame.z_c, strict=True))
            if self.waiting is not None:
                self.on_estimate(self.waiting)

    def on_event(self, msg: ScenarioEvent) -> None:
        if msg.node == "controller" and msg.parameter == "r":
            t = msg.stamp_apply.sec + msg.stamp_apply.nanosec * 1e-9
            self.pending.append((t, float(yamlio.load(msg.value))))

    def on_estimate(self, frame: BottomholeEstimateFrame) -> None:
        t, step = frame.t[-1], int(frame.step[-1])  # the newest sample is the last element
        if self.last is not None and step == self.last.step:
            return self.pub.publish(self.last)  # a re-sent frame: the same answer
        if t < self.next_t - EPS:
            return None  # no control instant in this frame
        if self.u_i is None and step not in self.z_c:
            self.waiting = frame  # its top-side frame is still on its way
            return None
        self.waiting = None
        for _, r in sorted(p for p in self.pending if p[0] <= t + EPS):
            self.set_parameters([Parameter("r", value=r)])
        self.pending = [p for p in self.pending if p[0] > t + EPS]
        kp, ti, r = (self.get_parameter(n).value for n in ("kp", "ti", "r"))
        p = frame.p_bit_est[-1]
        if self.u_i is None:  # bumpless start from the plant's opening
            self.u_i = self.z_c[step] - kp * (r - p)
        u = self.u_i  # hold on an invalid estimate
        if frame.valid[-1] and math.isfinite(p):
            self.u_i = min(max(self.u_i + kp * PERIOD / ti * (r - p), 0.0), 1.0)
            u = min(max(self.u_i + kp * (r - p), 0.0), 1.0)
        self.next_t = (math.floor(t / PERIOD + EPS) + 1) * PERIOD
        self.last = ChokeCommand(step=step, u_c=u, law="example_pi", mode=ChokeCommand.MODE_PI,
                                 next_stamp=stamp(self.next_t))
        self.last.header.stamp = stamp(t)
        self.pub.publish(self.last)
        return None


def main() -> None:
    rclpy.init()
    with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
        rclpy.spin(PIController())
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()

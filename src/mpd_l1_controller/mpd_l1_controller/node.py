"""The controller node: the L1 adaptive choke controller (eqs. 8-12, Remark 2) or the PI
baseline, selected by ``controller_type`` (live switching is bumpless).

With the PI baseline the ChokeCommand has mode MODE_PI and law "pi", and the L1 fields of
ControllerState (p_bit_hat, omega_hat, theta_hat, sigma_hat, eta_hat) are NaN.

Thin ROS shell over :class:`mpd_l1_controller.runtime.ControllerRuntime`, driven by the
estimates it receives. Sample k is processed once what it needs has arrived: the estimate
of sample k, the true p_bit of sample k when ``feedback`` is ``truth`` (decoupled mode), and,
before the first command, the top-side sample k (its measured opening starts the controller
bumplessly). At control instants it publishes the choke command and its state.
"""

from __future__ import annotations

from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.main import run
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import from_time_msg, to_time_msg
from mpd_interfaces.msg import (
    BottomholeEstimate,
    BottomholeTruth,
    ChokeCommand,
    ControllerState,
    TopsideMeasurement,
)
from rclpy.node import Node

from .design_check import format_report
from .parameters import SPECS
from .runtime import Command, ControllerRuntime

NODE_SPECS = {s.name: s for s in (
    ParamSpec("scenario_file", "", "scenario YAML whose controller section and events this "
              "node applies", read_only=True),
)}

_LAWS = {ChokeCommand.MODE_PI: "pi", ChokeCommand.MODE_MANUAL: "manual",
         ChokeCommand.MODE_HOLD: "hold"}  # the law string by mode; L1: the adaptive law's name
_KEEP = 2000  # samples of top-side / truth kept while waiting for the matching estimate


class ControllerNode(Node):
    """ROS shell of the controller runtime."""

    def __init__(self) -> None:
        super().__init__("controller")
        self.cfg, self.runtime, self.bridge = attach_runtime(self, "controller", SPECS, NODE_SPECS,
                                                             ControllerRuntime)
        self.pub_command = self.create_publisher(ChokeCommand, topics.COMMAND.name,
                                                 topics.COMMAND.qos)
        self.pub_state = self.create_publisher(ControllerState, topics.CONTROLLER_STATE.name,
                                               topics.CONTROLLER_STATE.qos)
        self.create_subscription(BottomholeEstimate, topics.ESTIMATE.name, self._on_estimate,
                                 topics.ESTIMATE.qos)
        # the measured opening is needed only to start bumplessly, the true p_bit only in
        # decoupled mode: those subscriptions exist only while needed (they cost callbacks)
        self._sub_topside = self.create_subscription(
            TopsideMeasurement, topics.TOPSIDE.name, self._on_topside, topics.TOPSIDE.qos)
        self._sub_truth = None
        self.last_step: int | None = None
        self._last_command: ChokeCommand | None = None
        self._estimates: dict[int, BottomholeEstimate] = {}
        self._truth: dict[int, float] = {}
        self._openings: dict[int, float] = {}
        self._update_subscriptions()
        report = format_report(self.runtime.design_check())
        self.get_logger().info(
            f"controller ready: {self.runtime.params['controller_type']}, law "
            f"{self.runtime.params['law']}, T = {self.runtime.T} s, "
            f"feedback {self.runtime.params['feedback']}\n{report}")

    def _update_subscriptions(self) -> None:
        truth = self.runtime.params["feedback"] == "truth"
        if truth and self._sub_truth is None:
            self._sub_truth = self.create_subscription(
                BottomholeTruth, topics.TRUTH.name, self._on_truth, topics.TRUTH.qos)
        elif not truth and self._sub_truth is not None:
            self.destroy_subscription(self._sub_truth)
            self._sub_truth = None
            self._truth.clear()
        if self.runtime.u_c is not None and self._sub_topside is not None:
            self.destroy_subscription(self._sub_topside)
            self._sub_topside = None
            self._openings.clear()

    def _on_topside(self, msg: TopsideMeasurement) -> None:
        if self.runtime.u_c is None:
            self._openings[msg.step] = msg.z_c
            while len(self._openings) > _KEEP:
                del self._openings[min(self._openings)]
            self._drain()

    def _on_truth(self, msg: BottomholeTruth) -> None:
        self._truth[msg.step] = msg.p_bit
        self._drain()

    def _on_estimate(self, msg: BottomholeEstimate) -> None:
        if self.last_step is not None and msg.step <= self.last_step:
            if msg.step == self.last_step and self._last_command is not None:
                self.pub_command.publish(self._last_command)  # a re-sent sample: answer again
            return
        self._estimates[msg.step] = msg
        self._drain()

    def _opening(self, step: int) -> float | None:
        """The measured opening at this step (or the nearest one seen), to start from."""
        if step in self._openings:
            return self._openings[step]
        if self._openings:
            return self._openings[min(self._openings, key=lambda k: abs(k - step))]
        return None

    def _drain(self) -> None:
        while self._estimates:
            step = min(self._estimates)
            p_true = None
            if self.runtime.params["feedback"] == "truth":
                if step not in self._truth:
                    return
                p_true = self._truth.pop(step)
                for old in [k for k in self._truth if k < step]:
                    del self._truth[old]
            z_c = 0.0
            if self.runtime.u_c is None:
                z_c = self._opening(step)
                if z_c is None:
                    return
            self._process(self._estimates.pop(step), p_true, z_c)
            self._update_subscriptions()

    def _process(self, est: BottomholeEstimate, p_true: float | None, z_c: float) -> None:
        t = from_time_msg(est.header.stamp)
        self.last_step = est.step
        p_est = est.p_bit_est if est.valid else float("nan")  # invalid: hold the opening
        result = self.runtime.process(t, p_est, p_true, z_c)
        self.bridge.record(result.applied)
        self.bridge.flush()
        if result.command is not None:
            self._publish(est, result.command)

    def _publish(self, est: BottomholeEstimate, cmd: Command) -> None:
        msg = ChokeCommand()
        msg.header.stamp = est.header.stamp
        msg.step = est.step
        msg.u_c = cmd.u_c
        out = cmd.output
        msg.saturated = bool(out.saturated) if out is not None else False
        msg.rate_limited = bool(out.rate_limited) if out is not None else False
        msg.mode = cmd.mode
        msg.law = _LAWS.get(cmd.mode) or str(self.runtime.params["law"])
        nxt = self.runtime.next_control_time()
        msg.next_stamp = to_time_msg(nxt if nxt is not None else 0.0)
        self._last_command = msg
        self.pub_command.publish(msg)
        state = ControllerState()
        state.header.stamp = est.header.stamp
        state.step = est.step
        state.r = cmd.r
        state.p_bit_fb = cmd.p_fb
        state.u_c = cmd.u_c
        state.feedback = str(self.runtime.params["feedback"])
        state.law = msg.law
        if out is not None:
            state.p_bit_hat, state.omega_hat = out.p_hat, out.omega_hat
            state.theta_hat, state.sigma_hat, state.eta_hat = (out.theta_hat, out.sigma_hat,
                                                               out.eta_hat)
        else:
            nan = float("nan")
            state.p_bit_hat = state.omega_hat = state.theta_hat = nan
            state.sigma_hat = state.eta_hat = nan
        self.pub_state.publish(state)


def main(args: list[str] | None = None) -> int:
    """Console entry point ``controller_node``."""
    return run(ControllerNode, args)

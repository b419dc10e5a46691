"""The controller node: the L1 adaptive choke controller (eqs. 8-12, Remark 2) or the PI
baseline, selected by ``controller_type`` (live switching is bumpless).

With the PI baseline the ChokeCommand has mode MODE_PI and law "pi", and the L1 fields of
ControllerState (p_bit_hat, omega_hat, theta_hat, sigma_hat, eta_hat) are NaN.

Thin ROS shell over :class:`mpd_l1_controller.runtime.ControllerRuntime`, driven by the
estimate frames it receives, sample by sample in order. Sample k is processed once what it
needs has arrived: the estimate of sample k, the true p_bit of sample k when ``feedback`` is
``truth`` (decoupled mode), and, before the first command, the top-side sample k (the choke
set-point the plant holds, ``u_c_held``, starts the controller bumplessly, also after a
restart mid-run). An L1 with ``input_scaling: sqrt_dp`` scales its input by the measured
p_choke of sample k, which the estimate frame carries. At control instants (normally the
newest sample of a frame) it publishes the choke command and its state.

Safety: estimates are checked on arrival (step against stamp, order, no stamp from the
future, p̄_bit inside the envelope); an unusable one in sequence is answered with a hold.
Without usable feedback for ``feedback_timeout`` s (sim) the node enters a safe hold: it
publishes the last valid opening at once and then once a second (alarms ``feedback_stale`` and
``safe_hold``), and restarts the adaptation bumplessly when feedback returns. The set-point is
clamped into the operating window; alarms when p̄_bit leaves [p_pore, p_frac].
"""

from __future__ import annotations

import math

from mpd_common.health import Alarms
from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.frames import admit_frame
from mpd_common.ros.health import NodeHealth
from mpd_common.ros.main import run
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import to_time_msg
from mpd_common.schedule import TIME_EPS
from mpd_common.validation import SampleGuard, frame_problem
from mpd_interfaces.msg import (
    BottomholeEstimateFrame,
    BottomholeTruthFrame,
    ChokeCommand,
    ControllerState,
    TopsideFrame,
)
from rclpy.node import Node

from .design_check import startup_report
from .designs import DESIGN_KEYS, design_values, resolve
from .runtime import MODE_HOLD, Command, ControllerRuntime
from .specs import SPECS, WELL

NODE_SPECS = {s.name: s for s in (
    ParamSpec("scenario_file", "", "scenario YAML whose controller section and events this "
              "node applies", read_only=True),
)}

_LAWS = {ChokeCommand.MODE_PI: "pi", ChokeCommand.MODE_MANUAL: "manual",
         ChokeCommand.MODE_HOLD: "hold"}  # the law string by mode; L1: the adaptive law's name
_KEEP = 2000  # samples of top-side / truth kept while waiting for the matching estimate
_STALE_CHECK = 0.25  # s sim: how often the age of the feedback is checked
_HOLD_REPEAT = 1.0  # s sim: how often the safe-hold command is repeated


def start_design(node: Node, given: dict[str, object], initial: dict[str, object]
                 ) -> tuple[dict[str, object], dict[str, object]]:
    """The named design as the node starts it: chosen by a parameter file or -p, else by the
    scenario, else the default; its values are the defaults of its parameters (a parameter
    file, -p or the scenario set over them). Logs every resolved value and its source."""
    mine = "parameter file or -p"
    res = resolve([(mine, {n: v for n, v in given.items() if n in DESIGN_KEYS + ("design",)}),
                   ("scenario", initial)], design_from=(mine, "scenario"))
    node.get_logger().info(res.report())
    initial = {n: v for n, v in initial.items() if n != "design"}
    return design_values(res.design) | {"design": res.design}, initial


def _nearest(seen: dict[int, float], step: int) -> float | None:
    """The value kept for ``step``, else the one of the nearest step seen (None if none)."""
    if step in seen:
        return seen[step]
    return seen[min(seen, key=lambda k: abs(k - step))] if seen else None


class ControllerNode(Node):
    """ROS shell of the controller runtime."""

    def __init__(self) -> None:
        super().__init__("controller")
        self.cfg, self.runtime, self.bridge = attach_runtime(
            self, "controller", SPECS, NODE_SPECS, ControllerRuntime, WELL, start_design)
        self.pub_command = self.create_publisher(ChokeCommand, topics.COMMAND.name,
                                                 topics.COMMAND.qos)
        self.pub_state = self.create_publisher(ControllerState, topics.CONTROLLER_STATE.name,
                                               topics.CONTROLLER_STATE.qos)
        self.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                 self._on_estimate, topics.ESTIMATE.live_qos)
        # the measured opening is needed only to start bumplessly, the true p_bit only in
        # decoupled mode: those subscriptions exist only while needed (they cost callbacks)
        self._sub_topside = self.create_subscription(
            TopsideFrame, topics.TOPSIDE.name, self._on_topside, topics.TOPSIDE.qos)
        self._sub_truth = None
        self.guard = SampleGuard(float(self.runtime.params["input_period"]),
                                 float(self.runtime.params["future_tolerance"]))
        self.health = NodeHealth(self, lambda: {"mode": self._mode_name(),
                                                "last step": self.guard.last_step,
                                                "samples never arrived": self.guard.skipped})
        self.create_timer(_STALE_CHECK, self._check_stale)  # sim time
        self._next_hold = 0.0
        self._last_command: ChokeCommand | None = None
        # step -> (t, p̄_bit or NaN, measured p_choke or NaN if unusable or not needed)
        self._estimates: dict[int, tuple[float, float, float]] = {}
        self._truth: dict[int, float] = {}
        self._openings: dict[int, float] = {}
        # input_scaling is read-only: with sqrt_dp every estimate frame must carry p_choke,
        # also under the PI, so that a live switch to the L1 finds it
        self._scaled = self.runtime.params["input_scaling"] == "sqrt_dp"
        self._update_subscriptions()
        report = startup_report(self.runtime.params.values, self.runtime.design_check())
        self.get_logger().info(
            f"controller ready: {self.runtime.params['controller_type']}, law "
            f"{self.runtime.params['law']}, T = {self.runtime.T} s, "
            f"feedback {self.runtime.params['feedback']}\n{report}")

    def _mode_name(self) -> str:
        if "safe_hold" in self.health.alarms.active:
            return "safe hold"
        return self._last_command.law if self._last_command is not None else "starting"

    def _update_subscriptions(self) -> None:
        truth = self.runtime.params["feedback"] == "truth"
        if truth and self._sub_truth is None:
            self._sub_truth = self.create_subscription(
                BottomholeTruthFrame, topics.TRUTH.name, self._on_truth, topics.TRUTH.live_qos)
        elif not truth and self._sub_truth is not None:
            self.destroy_subscription(self._sub_truth)
            self._sub_truth = None
            self._truth.clear()
        if self.runtime.u_c is not None and self._sub_topside is not None:
            self.destroy_subscription(self._sub_topside)
            self._sub_topside = None
            self._openings.clear()

    def _on_topside(self, msg: TopsideFrame) -> None:
        if self.runtime.u_c is not None:
            return
        problem = frame_problem(msg, ("u_c_held",))
        if problem:
            self.health.reject(topics.TOPSIDE.name, "top-side frame", problem)
            return
        for step, u in zip(msg.step, msg.u_c_held, strict=True):
            if not (math.isfinite(u) and 0.0 <= u <= 1.0):
                self.health.reject(topics.TOPSIDE.name, f"top-side sample {step}",
                                   f"u_c_held = {u!r} is not an opening in [0, 1]")
                continue
            self._openings[step] = u
        while len(self._openings) > _KEEP:
            del self._openings[min(self._openings)]
        self._drain()

    def _on_truth(self, msg: BottomholeTruthFrame) -> None:
        problem = frame_problem(msg, ("p_bit",))
        if problem:
            self.health.reject(topics.TRUTH.name, "truth frame", problem)
            return
        for step, p in zip(msg.step, msg.p_bit, strict=True):
            problem = self.runtime.feedback_problem(p)
            if problem:  # kept as NaN: that sample is answered with a hold
                self.health.reject(topics.TRUTH.name, f"true p_bit of step {step}", problem)
            self._truth[step] = math.nan if problem else p
        while len(self._truth) > _KEEP:
            del self._truth[min(self._truth)]
        self._drain()

    def _on_estimate(self, msg: BottomholeEstimateFrame) -> None:
        if self._scaled and msg.step and not msg.p_choke:
            self.health.reject(topics.ESTIMATE.name, "estimate frame",
                               "it carries no p_choke, which input_scaling = sqrt_dp needs for "
                               "every sample (an estimator of your own must fill it; bags "
                               "recorded before the frame carried it lack it)")
            return
        fields = ("t", "p_bit_est", "valid") + (("p_choke",) if self._scaled else ())
        feedback: dict[int, str] = {}  # sample -> why its estimate is unusable ("" if usable)
        choke: dict[int, str] = {}  # sample -> why its p_choke is unusable ("" if usable)

        def problem(i: int) -> str:
            feedback[i] = self._feedback_problem(msg, i)
            choke[i] = self._choke_problem(msg, i)
            return feedback[i] or choke[i]

        admission = admit_frame(msg, fields, self.guard, self.health, topics.ESTIMATE.name,
                                ("estimate frame", "estimate for step {}"), problem)
        if admission.resent and self._last_command is not None and not self._estimates:
            self.pub_command.publish(self._last_command)  # a re-sent frame: answer again
        for i, _ in admission.taken:  # unusable but in sequence: answered with a hold
            # an unusable p_choke alone leaves the feedback valid (it is not stale)
            valid = msg.valid[i] and not feedback[i]
            p_choke = msg.p_choke[i] if self._scaled and not choke[i] else math.nan
            self._estimates[msg.step[i]] = (msg.t[i], msg.p_bit_est[i] if valid else math.nan,
                                            p_choke)
        self._drain()

    def _feedback_problem(self, msg: BottomholeEstimateFrame, i: int) -> str:
        """Why the estimate of sample i is unusable feedback ("" if usable or marked invalid)."""
        return self.runtime.feedback_problem(msg.p_bit_est[i]) if msg.valid[i] else ""

    def _choke_problem(self, msg: BottomholeEstimateFrame, i: int) -> str:
        """Why the p_choke of sample i is unusable ("" if usable or not needed)."""
        return self.runtime.choke_problem(msg.p_choke[i]) if self._scaled else ""

    def _opening(self, step: int) -> float | None:
        """The choke set-point the plant holds at this step (or the nearest one seen).

        A fresh controller starts from it bumplessly; so does one restarted mid-run.
        """
        return _nearest(self._openings, step)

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
            t, p_est, p_choke = self._estimates.pop(step)
            self._process(step, t, p_est, p_true, z_c, p_choke if self._scaled else None)
            self._update_subscriptions()

    def _process(self, step: int, t: float, p_est: float, p_true: float | None,
                 z_c: float, p_choke: float | None) -> None:
        was_stale = self.runtime.feedback_stale(t)
        result = self.runtime.process(t, p_est, p_true, z_c, p_choke)
        self.bridge.record(result.applied)
        self.bridge.flush()
        cmd = result.command
        if cmd is None:
            return
        self._publish(to_time_msg(t), step, cmd)
        if cmd.mode != MODE_HOLD and (was_stale or self.health.alarms.active):
            self._next_hold = 0.0
            self.health.alarm("feedback_stale", False, t=t)
            self.health.alarm("safe_hold", False, t=t)
        if math.isfinite(cmd.p_fb):
            self._check_window(t, cmd.p_fb, cmd.r)

    def _check_window(self, t: float, p_fb: float, r: float) -> None:
        """Alarms when p̄_bit leaves [p_pore, p_frac] or the set-point had to be clamped."""
        w = self.runtime.window
        active = self.health.alarms.active
        side = w.violation(p_fb)
        for code, limit in (("below_pore", w.p_pore), ("above_frac", w.p_frac)):
            if (side == code) != (f"p_bit_est_{code}" in active):
                self.health.alarm(f"p_bit_est_{code}", side == code,
                                  f"p_bar_bit = {p_fb:.2f} bar, limit {limit:g} bar",
                                  Alarms.ERROR, p_fb, limit, t)
        r_set = float(self.runtime.params["r"])
        clamped = w.clamp(r_set)
        outside = clamped != r_set
        if outside != ("setpoint_clamped" in active):
            self.health.alarm("setpoint_clamped", outside,
                              f"r = {r_set:g} bar is outside the window; using {clamped:g} bar"
                              if outside else f"r = {r_set:g} bar is inside the window again",
                              Alarms.WARN, r_set, clamped, t)

    def _check_stale(self) -> None:
        """Sim-time timer: a safe hold while usable feedback has stopped coming."""
        now = self.health.now()
        if now is None or not self.runtime.feedback_stale(now):
            return
        age = now - self.runtime.t
        timeout = float(self.runtime.params["feedback_timeout"])
        self.health.alarm("feedback_stale", True, f"no usable estimate for {age:.2f} s",
                          Alarms.ERROR, age, timeout, now)
        self.health.alarm("safe_hold", True, f"holding the last valid opening "
                          f"{self.runtime.u_c:.4f}", Alarms.ERROR, self.runtime.u_c, t=now)
        nxt = self.runtime.next_control_time()
        if nxt is not None and now + TIME_EPS >= self._next_hold:
            # the hold opening, once on entering the hold and then once a second of sim time
            # (the plant keeps the last command anyway; a flood would only add load)
            self._next_hold = now + _HOLD_REPEAT
            stamp = to_time_msg(self.guard.last_t)
            self._publish(stamp, self.guard.last_step, self.runtime.hold(now))

    def _publish(self, stamp, step: int, cmd: Command) -> None:
        msg = ChokeCommand()
        msg.header.stamp = stamp
        msg.step = step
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
        state.header.stamp = stamp
        state.step = step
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

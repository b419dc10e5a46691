"""The plant node: integrates the well, publishes measurements, telemetry and /clock.

Thin ROS shell over :class:`mpd_plant_sim.runtime.PlantRuntime`. It is the rig's only time
source. Two time modes (parameter ``time_mode``):

* ``lockstep``: sample k is published, and at control instants the plant waits for the
  command computed from sample k before integrating to k + 1 (re-sending the sample
  meanwhile), so results do not depend on speed. Hold policy: without a command for
  ``command_timeout`` s (a killed or restarting estimator or controller) it keeps the last
  command, runs on at ``time_scale`` and raises ``command_stale`` until a command answering
  one of those samples returns; after ``lockstep_timeout`` s without any command it stops.
* ``free``: the plant runs ``time_scale`` times faster than the wall clock and applies
  commands when they arrive; it measures and publishes the real-time factor it achieves.

Commands are checked on arrival (an opening in [0, 1], a step the plant has published, a
stamp that matches the step); refused ones are counted and reported on ``/diagnostics``. The
plant raises alarms when the true p_bit leaves [p_pore, p_frac] and while the fault injection
``topside_dropout`` withholds the top-side measurements.
"""

from __future__ import annotations

import math
import time

from mpd_common.health import Alarms
from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.health import NodeHealth
from mpd_common.ros.main import NodeExit, run, shutdown_requested
from mpd_common.ros.parameters import as_parameters
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import from_time_msg, to_time_msg
from mpd_common.schedule import TIME_EPS
from mpd_common.validation import SampleGuard
from mpd_interfaces.msg import (
    BottomholeTelemetry,
    BottomholeTruth,
    ChokeCommand,
    RigStatus,
    TopsideMeasurement,
)
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from .pacing import ObserverPacer
from .parameters import SPECS
from .runtime import PlantRuntime, PlantSample

NODE_SPECS = {s.name: s for s in (
    ParamSpec("time_mode", "lockstep", "lockstep: wait for each control step's command; free: "
              "run time_scale times the wall clock", choices=("lockstep", "free"),
              read_only=True),
    ParamSpec("time_scale", 1.0, "free-running speed, sim seconds per wall second (lock-step: "
              "the speed while the command is held)", "", 0.01, 1000.0),
    ParamSpec("command_timeout", 3.0, "lock-step: wall time to wait for a command before "
              "holding the last one and running on at time_scale (alarm command_stale) until "
              "commands return", "s", 0.1, 600.0),
    ParamSpec("lockstep_timeout", 60.0, "lock-step: wall time without any command after "
              "which the plant stops with an error", "s", 0.1, 3600.0),
    ParamSpec("duration", 0.0, "sim time after which the plant stops the run (0: never)", "s",
              0.0, 1e7, read_only=True),
    ParamSpec("wait_for", "estimator,controller", "comma-separated nodes that must be up and "
              "matched before time starts", read_only=True),
    ParamSpec("start_timeout", 120.0, "wall time to wait for those nodes", "s", 1.0, 3600.0,
              read_only=True),
    ParamSpec("clock_period", 0.01, "sim-time period of /clock messages", "s", 0.001, 1.0,
              read_only=True),
    ParamSpec("scenario_file", "", "scenario YAML whose plant section and events this node "
              "applies", read_only=True),
    ParamSpec("observer_max_lag", 2000, "lock-step: hold time while the monitor or recorder "
              "is more than this many steps behind (their queues hold 10 000)", "steps", 100,
              9000),
    ParamSpec("paused", False, "hold simulated time; set false to go on"),
    ParamSpec("pause_at", 0.0, "sim time at which the plant pauses itself (0: never)", "s",
              0.0, 1e7),
)}

_RESEND_PERIOD = 0.5  # s wall: lock-step re-sends the waiting sample this often


class PlantNode(Node):
    """ROS shell of the plant runtime."""

    def __init__(self) -> None:
        super().__init__("plant")
        self.cfg, self.runtime, self.bridge = attach_runtime(self, "plant", SPECS, NODE_SPECS,
                                                             PlantRuntime)
        self.add_post_set_parameters_callback(self._node_params)
        self.pub_topside = self.create_publisher(TopsideMeasurement, topics.TOPSIDE.name,
                                                 topics.TOPSIDE.qos)
        self.pub_truth = self.create_publisher(BottomholeTruth, topics.TRUTH.name,
                                               topics.TRUTH.qos)
        self.pub_telemetry = self.create_publisher(BottomholeTelemetry, topics.TELEMETRY.name,
                                                   topics.TELEMETRY.qos)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
        self.pub_status = self.create_publisher(RigStatus, topics.RIG_STATUS.name,
                                                topics.RIG_STATUS.qos)
        self.sub_command = self.create_subscription(ChokeCommand, topics.COMMAND.name,
                                                    self._on_command,
                                                    topics.COMMAND.live_qos)  # no history
        self.lockstep = self.cfg["time_mode"] == "lockstep"
        self.pacer = ObserverPacer(self)
        self.running = False
        self.next_control = 0.0  # sim time of the next command to wait for (lock-step)
        self._command: ChokeCommand | None = None
        self.health = NodeHealth(self, lambda: {
            "step": self.runtime.step_index, "command held": self._held_from is not None,
            "topside dropout": self.runtime.topside_lost})
        self._held_from: int | None = None  # lock-step: first step of a command hold
        self._last_command_wall = time.monotonic()
        self.command_guard = SampleGuard(self.runtime.plant.dt)  # order of the commands
        self._topside_step = 0  # step of the newest top-side sample published
        self._telemetry_count = 0
        self._next_clock = 0.0
        self._sample: PlantSample | None = None
        self._topside_msg: TopsideMeasurement | None = None
        self._wall0 = self._sim0 = 0.0
        self._status_wall = 0.0
        self._rtf = 0.0
        self._rtf_window = (time.monotonic(), 0.0)
        self._start_deadline = time.monotonic() + float(self.cfg["start_timeout"])
        self.get_logger().info(
            f"plant ready: {self.cfg['time_mode']} mode, dt = {self.runtime.plant.dt} s, "
            f"p_bit(0) = {self.runtime.plant.p_bit:.3f} bar, waiting for "
            f"[{self.cfg['wait_for']}]")

    # ----- parameters the node handles itself
    def _node_params(self, params) -> None:
        for p in params:
            if p.name in NODE_SPECS:
                self.cfg[p.name] = p.value
                if p.name in ("time_scale", "paused"):  # re-anchor the free-running clock
                    self._wall0, self._sim0 = time.monotonic(), self.runtime.t
                self.get_logger().info(f"{p.name} set to {p.value!r}")

    # ----- commands
    def _on_command(self, msg: ChokeCommand) -> None:
        problem = self._command_problem(msg)
        if problem:
            self.health.reject(topics.COMMAND.name, f"choke command for step {msg.step}",
                               problem)
            return
        t = from_time_msg(msg.header.stamp)
        self.health.accept(topics.COMMAND.name, t)
        self.command_guard.accept(t, msg.step)
        if self.lockstep or self.runtime.step_index == 0:  # waited for in _wait_command
            self._command = msg
        else:
            self.runtime.command(msg.u_c)
            self._note_next(msg)

    def _command_problem(self, msg: ChokeCommand) -> str:
        """Why a command must be refused ("" if it can be applied)."""
        if not (math.isfinite(msg.u_c) and 0.0 <= msg.u_c <= 1.0):
            return f"u_c = {msg.u_c!r} is not an opening in [0, 1]"
        if msg.step > self.runtime.step_index:
            return f"step {msg.step} is ahead of the plant (step {self.runtime.step_index})"
        # the step must match the stamp and not go back (a re-sent command is fine)
        return self.command_guard.problem(from_time_msg(msg.header.stamp), msg.step)

    def _note_next(self, msg: ChokeCommand) -> None:
        nxt = from_time_msg(msg.next_stamp)
        if nxt > 0.0:
            self.next_control = nxt

    # ----- start-up
    def _ready(self) -> bool:
        wanted = [n.strip() for n in str(self.cfg["wait_for"]).split(",") if n.strip()]
        ns = self.get_namespace()  # nodes of this rig only: another rig may share the domain
        names = {n for n, n_ns in self.get_node_names_and_namespaces() if n_ns == ns}
        if any(n not in names for n in wanted):
            return False
        if self.pub_topside.get_subscription_count() < len(wanted):
            return False
        return "controller" not in wanted or self.sub_command.get_publisher_count() >= 1

    # ----- one step
    def _publish_sample(self, s: PlantSample) -> None:
        self.bridge.record(s.applied)
        stamp = to_time_msg(s.t)
        if s.t + TIME_EPS >= self._next_clock:
            self.pub_clock.publish(Clock(clock=stamp))
            self._next_clock = s.t + float(self.cfg["clock_period"])
        for w in s.telemetry:
            tm = BottomholeTelemetry()
            tm.header.stamp = stamp
            tm.sample_stamp = to_time_msg(w.sample_time)
            tm.sequence = w.sequence
            tm.p_bit = w.p_bit
            tm.q_bit = w.q_bit
            self.pub_telemetry.publish(tm)
            self._telemetry_count = w.sequence + 1
        truth = BottomholeTruth()
        truth.header.stamp = stamp
        truth.step = s.step
        truth.p_bit = s.p_bit
        truth.q_bit = s.q_bit
        self.pub_truth.publish(truth)
        self._check_window(s)
        if self.runtime.topside_lost:
            return
        y = s.topside
        m = TopsideMeasurement()
        m.header.stamp = stamp
        m.step = s.step
        m.p_pump, m.p_choke, m.q_pump = y.p_pump, y.p_choke, y.q_pump
        m.q_choke, m.q_back, m.z_c = y.q_choke, y.q_back, y.z_c
        m.u_c_held = self.runtime.plant.u_c
        m.telemetry_count = self._telemetry_count
        self._topside_msg = m
        self._topside_step = s.step
        self.pub_topside.publish(m)

    def _check_window(self, s: PlantSample) -> None:
        """Alarms when the true p_bit leaves [p_pore, p_frac], and on top-side dropout."""
        p = self.runtime.params
        for code, out, limit in (("p_bit_below_pore", s.p_bit < p["p_pore"], p["p_pore"]),
                                 ("p_bit_above_frac", s.p_bit > p["p_frac"], p["p_frac"])):
            if out != (code in self.health.alarms.active):
                self.health.alarm(code, out, f"p_bit = {s.p_bit:.2f} bar, limit {limit:g} bar",
                                  Alarms.ERROR, s.p_bit, float(limit), s.t)
        lost = self.runtime.topside_lost
        if lost != ("topside_dropout" in self.health.alarms.active):
            self.health.alarm("topside_dropout", lost, "fault injection: top-side "
                              "measurements are not published", Alarms.WARN, t=s.t)

    def _finish_if_done(self) -> None:
        duration = float(self.cfg["duration"])
        if duration > 0.0 and self.runtime.t > duration + TIME_EPS:
            self.running = False
            self._publish_status(force=True)
            raise NodeExit(0, f"duration {duration:g} s reached")

    def _publish_status(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._status_wall < 1.0:
            return
        w0, s0 = self._rtf_window
        full_window = now - w0 >= 0.9
        if full_window:  # the real-time factor over the last wall second
            self._rtf = (self.runtime.t - s0) / (now - w0)
            self._rtf_window = (now, self.runtime.t)
        self._status_wall = now
        msg = RigStatus()
        msg.header.stamp = to_time_msg(self.runtime.t)
        msg.step = self.runtime.step_index
        msg.sim_time = self.runtime.t
        msg.real_time_factor = self._rtf
        msg.time_scale = 0.0 if self.lockstep else float(self.cfg["time_scale"])
        msg.time_mode = str(self.cfg["time_mode"])
        msg.running = self.running
        msg.paused = bool(self.cfg["paused"])
        self.pub_status.publish(msg)
        if (not self.lockstep and self.running and full_window and not msg.paused
                and self.runtime.step_index > 0 and self._rtf < 0.9 * msg.time_scale):
            self.get_logger().warning(
                f"cannot keep time_scale {msg.time_scale:g}: achieved {self._rtf:.1f}x",
                throttle_duration_sec=10.0)

    # ----- main loop body, called by mpd_common.ros.main.run
    def spin_once(self, executor) -> None:
        if not self.running:
            executor.spin_once(timeout_sec=0.05)
            if self._ready():
                self.running = True
                self._wall0, self._sim0 = time.monotonic(), self.runtime.t
                self._rtf_window = (self._wall0, self._sim0)
                self.get_logger().info("all nodes matched: starting time")
            elif time.monotonic() > self._start_deadline:
                raise NodeExit(1, f"nodes [{self.cfg['wait_for']}] not up and matched within "
                                  f"{self.cfg['start_timeout']} s")
            self._publish_status()
            return
        pause_at = float(self.cfg["pause_at"])
        if pause_at > 0.0 and self.runtime.t + TIME_EPS >= pause_at:
            self.get_logger().info(f"pausing at t = {self.runtime.t:.3f} s (pause_at)")
            self.set_parameters(as_parameters({"paused": True, "pause_at": 0.0}))
            self._publish_status(force=True)
        if self.cfg["paused"]:
            executor.spin_once(timeout_sec=0.05)
        elif self.lockstep:
            self._lockstep_step(executor)
        elif self.runtime.step_index == 0:
            # free-running starts once the loop is closed: the first command has come back
            self._lockstep_step(executor)
            self._wall0, self._sim0 = time.monotonic(), self.runtime.t
            self._rtf_window = (self._wall0, self._sim0)
        else:
            self._free_steps(executor)
        self.bridge.flush()
        self._publish_status()

    def _lockstep_step(self, executor) -> None:
        self._finish_if_done()
        rt = self.runtime
        self._await_observers(executor, self._topside_step)
        s = rt.begin_step()
        self._publish_sample(s)
        if rt.topside_lost or self._held_from is not None:
            self._held_step(executor, s)
        elif s.t + TIME_EPS >= self.next_control:
            cmd = self._wait_command(executor, s)
            if cmd is None:
                self._start_hold(s)
            else:
                rt.command(cmd.u_c)
                self._note_next(cmd)
        else:
            executor.spin_once(timeout_sec=0.0)
        rt.end_step()

    def _start_hold(self, s: PlantSample) -> None:
        """Lock-step without commands: hold the last one, run on at time_scale."""
        self._held_from = s.step
        self._wall0, self._sim0 = time.monotonic(), s.t
        self.health.alarm("command_stale", True, f"no choke command for step {s.step} within "
                          f"{self.cfg['command_timeout']} s: holding the last opening, running "
                          f"at x{self.cfg['time_scale']}", Alarms.ERROR, t=s.t)

    def _held_step(self, executor, s: PlantSample) -> None:
        """One step while the command is held (or no sample is out): keep time_scale."""
        if self._held_from is None:  # top-side dropout: anchor the wall clock once
            self._held_from = s.step
            self._wall0, self._sim0 = time.monotonic(), s.t
        target = self._wall0 + (s.t - self._sim0) / float(self.cfg["time_scale"])
        while (wait := target - time.monotonic()) > 0.0 and not shutdown_requested():
            executor.spin_once(timeout_sec=wait)
        executor.spin_once(timeout_sec=0.0)
        cmd, self._command = self._command, None
        if cmd is not None:
            self.runtime.command(cmd.u_c)  # valid (checked on arrival): apply it
            self._last_command_wall = time.monotonic()
            if cmd.step >= self._held_from and not self.runtime.topside_lost:
                self._held_from = None  # it answers a sample of the hold: the loop is back
                self._note_next(cmd)
                self.health.alarm("command_stale", False, t=s.t)
        if time.monotonic() - self._last_command_wall > float(self.cfg["lockstep_timeout"]):
            raise NodeExit(1, f"no choke command for {self.cfg['lockstep_timeout']} s "
                              f"(t = {s.t:.3f} s); is the controller alive?")
        if shutdown_requested():
            raise NodeExit(0, "stopped by signal while holding the command")

    def _wait_command(self, executor, s: PlantSample) -> ChokeCommand | None:
        """The command answering a sample from the due control instant up to sample ``s``.

        Normally the due instant is ``s`` itself. After a hold the controller may still be
        answering samples the plant has passed: their commands are taken (late) until it has
        caught up. None after command_timeout (wall).
        """
        step = s.step
        start = time.monotonic()
        resend = start + _RESEND_PERIOD
        while True:
            cmd = self._command
            if cmd is not None and (self.next_control - TIME_EPS
                                    <= from_time_msg(cmd.header.stamp) <= s.t + TIME_EPS):
                self._command = None
                self._last_command_wall = time.monotonic()
                return cmd
            executor.spin_once(timeout_sec=0.05)
            if shutdown_requested():
                raise NodeExit(0, "stopped by signal while waiting for a command")
            now = time.monotonic()
            if now - start > float(self.cfg["command_timeout"]):
                return None
            if now > resend:
                self.get_logger().warning(f"re-sending sample {step} (no command "
                                          f"after {now - start:.1f} s)")
                self.pub_topside.publish(self._topside_msg)
                resend = now + _RESEND_PERIOD

    def _await_observers(self, executor, step: int) -> None:
        """Lock-step: hold time while an observer lags more than observer_max_lag steps."""
        max_lag = int(self.cfg["observer_max_lag"])
        while self.pacer.lagging(step, max_lag) is not None:
            executor.spin_once(timeout_sec=0.01)
            self._publish_status()
            if shutdown_requested():
                raise NodeExit(0, "stopped by signal while waiting for an observer")

    def _free_steps(self, executor) -> None:
        rt = self.runtime
        dt = rt.plant.dt
        scale = float(self.cfg["time_scale"])
        now = time.monotonic()
        target = self._sim0 + scale * (now - self._wall0)
        behind = 0
        while rt.t + dt <= target + TIME_EPS and behind < 200 and not shutdown_requested():
            self._finish_if_done()
            self._publish_sample(rt.begin_step())
            rt.end_step()
            behind += 1
            executor.spin_once(timeout_sec=0.0)
        if behind >= 200:  # far behind: re-anchor instead of bursting forever
            self._wall0, self._sim0 = now, rt.t
        wait = (rt.t + dt - target) / scale
        executor.spin_once(timeout_sec=max(0.0, min(wait, 0.05)))


    def close(self) -> None:
        """Announce the end of the run (a monitor or recorder stops on it)."""
        self.running = False
        self._publish_status(force=True)


def main(args: list[str] | None = None) -> int:
    """Console entry point ``plant_node``."""
    return run(PlantNode, args)

"""The plant node: integrates the well, publishes measurements, telemetry and /clock.

Thin ROS shell over :class:`mpd_plant_sim.runtime.PlantRuntime`, and the rig's only time
source. This module holds the node's parameters, command reception and start-up; the units
it composes do the rest: :mod:`.frames` (sample publishing, one frame per control period),
:mod:`.lockstep` and :mod:`.free_running` (the two time modes, parameter ``time_mode``),
:mod:`.alarms` and :mod:`.status`, :mod:`.pacing` (observers in lock-step).

Commands are checked when taken (an opening in [0, 1], a step the plant has published, a
stamp that matches the step): in lock-step on arrival, free-running when the plant next wakes
for a frame; refused ones are counted and reported on ``/diagnostics``.
"""

from __future__ import annotations

import math
import time

from mpd_common.parameters import ParamSpec
from mpd_common.ros import topics
from mpd_common.ros.health import NodeHealth
from mpd_common.ros.main import NodeExit, run
from mpd_common.ros.parameters import as_parameters
from mpd_common.ros.polled import PolledSubscription
from mpd_common.ros.runtime_node import attach_runtime
from mpd_common.ros.time import from_time_msg
from mpd_common.scenario import load_scenario
from mpd_common.schedule import TIME_EPS
from mpd_common.validation import MAX_FRAME_SPAN, SampleGuard
from mpd_interfaces.msg import ChokeCommand
from rclpy.node import Node
from rclpy.subscription import Subscription

from .alarms import PlantAlarms
from .frames import FrameEnd, FramePublisher
from .free_running import FreeRunningDriver
from .lockstep import LockstepDriver
from .pacing import ObserverPacer
from .runtime import PlantRuntime, PlantSample
from .specs import SPECS, WELL
from .status import StatusReporter

NODE_SPECS = {s.name: s for s in (
    ParamSpec("time_mode", "lockstep", "lockstep: wait for each control step's command; free: "
              "run time_scale times the wall clock", choices=("lockstep", "free"),
              read_only=True),
    ParamSpec("time_scale", 1.0, "free-running speed, sim seconds per wall second (lock-step: "
              "the speed while the command is held)", "", 0.01, 1000.0),
    ParamSpec("command_timeout", 3.0, "lock-step: wall time to wait for a command before "
              "holding the last one and running on at time_scale (alarm command_stale) until "
              "commands return (for the very first command: start_timeout); free-running: "
              "wall time without a command before command_stale is raised (the plant keeps "
              "the last command)", "s", 0.1, 600.0),
    ParamSpec("lockstep_timeout", 60.0, "lock-step: wall time without any command after "
              "which the plant stops with an error", "s", 0.1, 3600.0),
    ParamSpec("duration", 0.0, "sim time after which the plant stops the run (0: never)", "s",
              0.0, 1e7, read_only=True),
    ParamSpec("wait_for", "estimator,controller", "comma-separated nodes that must be up and "
              "matched before time starts", read_only=True),
    ParamSpec("start_timeout", 120.0, "wall time to wait for those nodes", "s", 1.0, 3600.0,
              read_only=True),
    ParamSpec("clock_period", 0.25, "shortest sim time between /clock messages; /clock goes "
              "out with a frame, stamped with its newest sample (the nodes' sim-time timers "
              "and logs need no more; the loop runs on the frames' stamps)", "s", 0.001, 1.0,
              read_only=True),
    ParamSpec("frame_period", 0.05, "longest sim time a frame of samples spans when no control "
              "instant ends it sooner (before the first command, while a command is held)",
              "s", 0.001, MAX_FRAME_SPAN, read_only=True),
    ParamSpec("scenario_file", "", "scenario YAML whose plant section, events and excitation "
              "this node applies", read_only=True),
    ParamSpec("observer_max_lag", 2000, "lock-step: hold time while the monitor or recorder "
              "is more than this many steps behind (their queues hold 10 000)", "steps", 100,
              9000),
    ParamSpec("observer_silence", 10.0, "lock-step: wall time after an observer's last "
              "progress report after which the plant no longer waits for it (a killed monitor "
              "or recorder cannot stall the rig)", "s", 1.0, 600.0),
    ParamSpec("paused", False, "hold simulated time; set false to go on"),
    ParamSpec("pause_at", 0.0, "sim time at which the plant pauses itself (0: never)", "s",
              0.0, 1e7),
)}

class PlantNode(Node):
    """ROS shell of the plant runtime."""

    def __init__(self) -> None:
        super().__init__("plant")
        self.cfg, self.runtime, self.bridge = attach_runtime(self, "plant", SPECS, NODE_SPECS,
                                                             PlantRuntime, WELL)
        if self.cfg["scenario_file"]:  # the scenario's test signal at the plant input (T6/T7)
            self.runtime.plant.excitation = load_scenario(self.cfg["scenario_file"]).excitation
        self.add_post_set_parameters_callback(self._node_params)
        dt = self.runtime.plant.dt
        self.frames = FramePublisher(self, dt, float(self.cfg["frame_period"]),
                                     float(self.cfg["clock_period"]))
        self.status = StatusReporter(self, str(self.cfg["time_mode"]))
        self.lockstep = self.cfg["time_mode"] == "lockstep"
        # no history; lock-step waits for each command, free-running takes them out when it
        # wakes, by arrival (a command does not wake it; other messages and requests do)
        self.sub_command: Subscription | PolledSubscription = (
            self.create_subscription(ChokeCommand, topics.COMMAND.name, self._on_command,
                                     topics.COMMAND.live_qos) if self.lockstep else
            PolledSubscription(self, ChokeCommand, topics.COMMAND.name,
                               topics.COMMAND.live_qos))
        self.pacer = ObserverPacer(self)
        self.lockstep_driver = LockstepDriver(self)
        self.free_driver = FreeRunningDriver(self)
        self.running = False
        self._command: ChokeCommand | None = None
        self.health = NodeHealth(self, lambda: {
            "step": self.runtime.step_index,
            "command held": self.lockstep_driver.held_from is not None,
            "topside dropout": self.runtime.topside_lost})
        self.alarms = PlantAlarms(self.health, self.runtime)
        self.command_guard = SampleGuard(dt)  # order of the commands
        self._start_deadline = time.monotonic() + float(self.cfg["start_timeout"])
        self._started_wall = 0.0  # wall time at which time started
        self.get_logger().info(
            f"plant ready: {self.cfg['time_mode']} mode, dt = {dt} s, "
            f"p_bit(0) = {self.runtime.plant.p_bit:.3f} bar, waiting for "
            f"[{self.cfg['wait_for']}]")

    # ----- parameters the node handles itself
    def _node_params(self, params) -> None:
        for p in params:
            if p.name in NODE_SPECS:
                self.cfg[p.name] = p.value
                if p.name in ("time_scale", "paused"):  # re-anchor the free-running clock
                    self.free_driver.anchor()
                    self.status.restart(self.runtime.t)
                self.get_logger().info(f"{p.name} set to {p.value!r}")

    # ----- commands
    def poll_commands(self) -> None:
        """Free-running: take the commands that came since the last call (none in lock-step,
        where they arrive by callback)."""
        if isinstance(self.sub_command, PolledSubscription):
            for msg, arrival in self.sub_command.take():
                self._on_command(msg, arrival)

    def _on_command(self, msg: ChokeCommand, arrival: float | None = None) -> None:
        """Check a command that arrived at ``arrival`` (s, monotonic; None: now)."""
        problem = self._command_problem(msg)
        if problem:
            self.health.reject(topics.COMMAND.name, f"choke command for step {msg.step}",
                               problem)
            return
        t = from_time_msg(msg.header.stamp)
        self.health.accept(topics.COMMAND.name, t)
        self.command_guard.accept(t, msg.step)
        if self.lockstep or self.runtime.step_index == 0:  # the lock-step driver takes it
            self._command = msg
        else:  # the free-running driver applies it from the first sample due after now
            self.announce(msg)
            self.free_driver.commanded(msg.u_c, self.runtime.t,
                                       time.monotonic() if arrival is None else arrival)

    def _command_problem(self, msg: ChokeCommand) -> str:
        """Why a command must be refused ("" if it can be applied)."""
        if not (math.isfinite(msg.u_c) and 0.0 <= msg.u_c <= 1.0):
            return f"u_c = {msg.u_c!r} is not an opening in [0, 1]"
        if msg.step > self.runtime.step_index:
            return f"step {msg.step} is ahead of the plant (step {self.runtime.step_index})"
        # the step must match the stamp and not go back (a re-sent command is fine)
        return self.command_guard.problem(from_time_msg(msg.header.stamp), msg.step)

    def peek_command(self) -> ChokeCommand | None:
        """The newest valid command not yet taken (lock-step), if any."""
        self.poll_commands()
        return self._command

    def take_command(self) -> ChokeCommand | None:
        """Take the newest valid command (lock-step): it is not returned again."""
        self.poll_commands()
        cmd, self._command = self._command, None
        return cmd

    def apply_command(self, msg: ChokeCommand) -> None:
        """Apply a command from the current sample on; note the control instant it announces."""
        self.runtime.command(msg.u_c)
        self.announce(msg)

    def announce(self, msg: ChokeCommand) -> None:
        """Note the control instant a command announces, where the frame after it ends (a
        command without ``next_stamp``, or with one not after its stamp, is awaited again a
        ``frame_period`` later)."""
        stamp, nxt = from_time_msg(msg.header.stamp), from_time_msg(msg.next_stamp)
        if not self.frames.announce(stamp, nxt) and nxt > 0.0:
            self.get_logger().warning(
                f"choke command for step {msg.step}: next_stamp {nxt:.3f} s is not after its "
                f"stamp {stamp:.3f} s; the next command is awaited {self.cfg['frame_period']} s "
                "after it", throttle_duration_sec=10.0)

    # ----- samples
    def take_sample(self) -> tuple[PlantSample, FrameEnd]:
        """Measure the current sample (due changes first) and hand it to the frame publisher."""
        rt = self.runtime
        s = rt.begin_step()
        self.bridge.record(s.applied)
        end = self.frames.add(s, rt.plant.u_c, rt.topside_lost)
        self.alarms.check(s)
        return s, end

    # ----- start-up
    def _ready(self) -> bool:
        wanted = [n.strip() for n in str(self.cfg["wait_for"]).split(",") if n.strip()]
        ns = self.get_namespace()  # nodes of this rig only: another rig may share the domain
        names = {n for n, n_ns in self.get_node_names_and_namespaces() if n_ns == ns}
        if any(n not in names for n in wanted):
            return False
        if self.frames.pub_topside.get_subscription_count() < len(wanted):
            return False
        return "controller" not in wanted or self.sub_command.get_publisher_count() >= 1

    def pause_due(self) -> bool:
        """True when the next sample is at or after ``pause_at`` (the plant pauses first)."""
        pause_at = float(self.cfg["pause_at"])
        return pause_at > 0.0 and self.runtime.t + TIME_EPS >= pause_at

    def finish_if_done(self) -> None:
        """Stop the run (publishing what is pending) once ``duration`` is reached."""
        duration = float(self.cfg["duration"])
        if duration > 0.0 and self.runtime.t > duration + TIME_EPS:
            self.frames.publish()
            self._report_end()
            self.running = False
            self.publish_status(force=True)
            raise NodeExit(0, f"duration {duration:g} s reached")

    def publish_status(self, force: bool = False) -> None:
        """The rig status, once a wall second (or now if ``force``)."""
        self.status.publish(self.runtime.step_index, self.runtime.t, self.running,
                            bool(self.cfg["paused"]),
                            0.0 if self.lockstep else float(self.cfg["time_scale"]), force)

    # ----- main loop body, called by mpd_common.ros.main.run
    def spin_once(self, executor) -> None:
        if not self.running:
            executor.spin_once(timeout_sec=0.05)
            if self._ready():
                self.running = True
                self._started_wall = time.monotonic()
                self.free_driver.anchor()
                self.status.restart(self.runtime.t)
                self.get_logger().info("all nodes matched: starting time")
            elif time.monotonic() > self._start_deadline:
                raise NodeExit(1, f"nodes [{self.cfg['wait_for']}] not up and matched within "
                                  f"{self.cfg['start_timeout']} s")
            self.publish_status()
            return
        if self.pause_due():
            self.get_logger().info(f"pausing at t = {self.runtime.t:.3f} s (pause_at)")
            self.set_parameters(as_parameters({"paused": True, "pause_at": 0.0}))
            self.publish_status(force=True)
        if self.cfg["paused"]:
            self.frames.publish()  # what is pending goes out while time stands
            executor.spin_once(timeout_sec=0.05)
        elif self.lockstep:
            self.lockstep_driver.run_frame(executor)
        elif self.runtime.step_index == 0:
            # free-running starts once the loop is closed: the first command has come back
            self.lockstep_driver.run_frame(executor)
            self.free_driver.anchor()
            self.status.restart(self.runtime.t)
        else:
            self.free_driver.run(executor)
        self.bridge.flush()
        self.publish_status()

    def close(self) -> None:
        """Announce the end of the run (a monitor or recorder stops on it); log how long time
        was held for lagging observers."""
        self.frames.publish()
        self._report_end()
        self.running = False
        self.publish_status(force=True)

    def destroy_node(self) -> None:
        if isinstance(self.sub_command, PolledSubscription):
            self.sub_command.destroy()
        super().destroy_node()

    def _report_end(self) -> None:
        """Log (once, at the end of the run) the inputs accepted and refused and, in
        lock-step, how long time was held for lagging observers."""
        if not self.running:
            return
        self.get_logger().info(self.health.summary())
        if not self.lockstep:
            return
        wall = time.monotonic() - self._started_wall
        held = self.lockstep_driver.observer_wait
        self.get_logger().info(f"held time for lagging observers: {held:.3f} s of {wall:.3f} s "
                               f"wall ({100 * held / max(wall, 1e-9):.2f} %)")


def main(args: list[str] | None = None) -> int:
    """Console entry point ``plant_node``."""
    return run(PlantNode, args)

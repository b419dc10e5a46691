"""The rig monitor: follows a running rig, prints progress, and writes its time series.

It prints every alarm raised or cleared. It subscribes to every sample stream and assembles
them by plant step into the same columns as the offline ``mpd-sim``
(:mod:`mpd_rig.observers.assembly`),
so a ROS run and an offline run of the same scenario compare line by line. The CSV is written
as the run goes (the rows that can no longer change, a few times a wall second), so the
monitor's memory stays flat however long the run. It ends when the run is over and the plant
has left, or on SIGINT/SIGTERM.
"""

from __future__ import annotations

import bisect
import math
import sys
import time
from pathlib import Path

import yaml
from mpd_common import yamlio
from mpd_common.ros import topics
from mpd_common.ros.main import NodeExit
from mpd_common.ros.time import from_time_msg
from mpd_common.scenario import load_scenario
from mpd_common.well import default_well_file, load_well
from mpd_interfaces.msg import (
    Alarm,
    BottomholeEstimateFrame,
    BottomholeTruthFrame,
    ChokeCommand,
    ControllerState,
    RigStatus,
    ScenarioEvent,
    TopsideFrame,
)
from rclpy.node import Node

from ..timeseries import COLUMNS, CsvWriter
from .assembly import RunAssembler
from .live import LiveView, parse_address
from .readiness import NO_STATE_OPTION, ProgressReporter, TopsideGate, required

_NAN = math.nan
_STORE_PERIOD = 0.25  # s wall: how often the final rows go to the CSV


class SetPoint:
    """r (bar) over sim time as the scenario and the events set it: the progress line's r
    while no controller state has come (a controller of your own may publish none)."""

    def __init__(self, scenario: str | Path | None = None,
                 well: str | Path | None = None) -> None:
        """r from the scenario's initial controller section, else the well's operating
        point; the scenario's r events."""
        loaded = load_scenario(scenario) if scenario else None
        initial = loaded.initial.get("controller", {}) if loaded else {}
        self.initial = float(initial["r"]) if "r" in initial else \
            load_well(well or default_well_file())["operating_point.r"]
        self._changes: list[tuple[float, float]] = []
        for e in loaded.events if loaded else ():
            if e.node == "controller" and e.parameter == "r":
                self.add(e.t, e.value)

    def add(self, t: float, value: object) -> None:
        """A change of r to ``value`` at ``t`` (s); one that is no number is left out (the
        controller refuses it)."""
        if isinstance(value, int | float) and not isinstance(value, bool) \
                and math.isfinite(value):
            bisect.insort(self._changes, (float(t), float(value)))

    def on_event(self, m: ScenarioEvent) -> None:
        """A relayed event: an r change for the controller at its ``stamp_apply``, else when
        the plant took it (its header stamp)."""
        if m.node == "controller" and m.parameter == "r":
            t = from_time_msg(m.stamp_apply) or from_time_msg(m.header.stamp)
            try:
                self.add(t, yamlio.load(m.value))
            except yaml.YAMLError:  # no number: the controller refuses it
                return

    def at(self, t: float) -> float:
        """r at sim time ``t`` (s)."""
        i = bisect.bisect_right(self._changes, (t, math.inf))
        return self._changes[i - 1][1] if i else self.initial


class Monitor(Node):
    """Collects the rig's samples by step, appends the final rows to the CSV (if given) and
    reports progress once a wall second."""

    def __init__(self, name: str = "monitor", quiet: bool = False,
                 csv: Path | None = None, controller_state: bool = True,
                 set_point: SetPoint | None = None, live: LiveView | None = None) -> None:
        """``set_point``: r for the progress line while no controller state has come
        (default: the well's); ``live``: serves the final rows and the alarms as they come
        (closed with the monitor)."""
        super().__init__(name)
        self.set_point = set_point or SetPoint()
        self.quiet = quiet
        self.csv = csv
        self._drain_until: float | None = None
        self._quiet_since = 0.0
        self._seen = 0
        self.run = RunAssembler(controller_state=controller_state)
        self.writer = CsvWriter(csv, COLUMNS) if csv else None
        self.live = live
        self._last_store = 0.0
        self.status: RigStatus | None = None
        self.plant_seen = False
        self._last_print = 0.0
        self._last_graph = 0.0
        self._ended_since = 0.0
        subs = {}
        # truth, estimate, command, state: subscribed by the gate, with the history offered
        as_offered = {self.resolve_topic_name(topic.name): self._subscriber(msg_type, topic)
                      for msg_type, topic in ((BottomholeTruthFrame, topics.TRUTH),
                                              (BottomholeEstimateFrame, topics.ESTIMATE),
                                              (ChokeCommand, topics.COMMAND),
                                              (ControllerState, topics.CONTROLLER_STATE))}
        sub = self.create_subscription(RigStatus, topics.RIG_STATUS.name, self._on_status,
                                       topics.RIG_STATUS.qos)
        subs[sub.topic_name] = sub
        self.create_subscription(Alarm, topics.ALARMS.name, self._on_alarm, topics.ALARMS.qos)
        self.create_subscription(ScenarioEvent, topics.RELAYED_EVENTS.name,
                                 self.set_point.on_event, topics.RELAYED_EVENTS.qos)
        self.progress_reporter = ProgressReporter(self)
        TopsideGate(self, subs, lambda: self.create_subscription(
            TopsideFrame, topics.TOPSIDE.name, self._on_topside, topics.TOPSIDE.qos),
            awaited=required(controller_state), as_offered=as_offered)

    def _subscriber(self, msg_type: type, topic: topics.Topic):
        """A function subscribing this monitor's assembler to ``topic`` with a given profile."""
        return lambda qos: self.create_subscription(msg_type, topic.name, self._take, qos)

    def _take(self, m) -> None:
        """Into the time series; what the assembler refuses is logged (throttled)."""
        refused = self.run.refused
        self.run.add(m)
        if self.run.refused > refused:
            self.get_logger().warning(
                f"refused {self.run.last_refusal} ({self.run.refused} refused so far)",
                throttle_duration_sec=5.0)

    def _on_topside(self, m: TopsideFrame) -> None:
        self._take(m)
        if m.step:
            self.progress_reporter.saw(m.step[-1], m.header.stamp, self.run.received)

    def _on_alarm(self, m: Alarm) -> None:
        """Print every alarm raised or cleared, with its sim time."""
        state = "ALARM" if m.active else "cleared"
        text = f": {m.message}" if m.active and m.message else ""
        print(f"t = {from_time_msg(m.header.stamp):8.2f} s  {state} {m.node}/{m.code}{text}",
              flush=True)
        if self.live is not None:
            self.live.alarm(from_time_msg(m.header.stamp), m.node, m.code, m.active, m.message)

    def _on_status(self, m: RigStatus) -> None:
        if not m.running and m.step > 0 and (self.status is None or self.status.running):
            self._ended_since = time.monotonic()
        self.status = m

    def _plant_present(self) -> bool | None:
        """Whether the plant is in the graph (checked at most twice a second; None: not now)."""
        now = time.monotonic()
        if now - self._last_graph < 0.5:
            return None
        self._last_graph = now
        return "plant" in self.get_node_names()

    def finished(self) -> bool:
        """True once the run is over and the plant has left (after delivering its samples).

        The plant exits only when its subscribers have acknowledged every sample (or after a
        bounded wait), so by then everything it published is in this node's queues.
        """
        present = self._plant_present()
        if present is None:
            return False
        gone = self.plant_seen and not present
        self.plant_seen = self.plant_seen or present
        status = self.status
        ended = status is not None and not status.running and status.step > 0
        return gone or (ended and time.monotonic() > self._ended_since + 60.0)

    def progress(self) -> None:
        """Print sim time, real-time factor and p_bit against r, once a wall second."""
        now = time.monotonic()
        if self.quiet or now - self._last_print < 1.0:
            return
        row, r, u = self.run.latest()
        if not row:
            return
        if math.isnan(r):  # no controller state yet, or none at all
            r = self.set_point.at(row["t"])
        self._last_print = now
        rtf = self.status.real_time_factor if self.status else _NAN
        print(f"t = {row['t']:8.2f} s  x{rtf:5.1f}  p_bit {row.get('p_bit', _NAN):8.3f}  "
              f"p_est {row.get('p_bit_est', _NAN):8.3f}  r {r:6.1f} bar  u_c {u:.3f}",
              flush=True)

    def store(self) -> None:
        """Append the rows that can no longer change to the CSV (without one: drop them),
        at most every _STORE_PERIOD wall seconds."""
        now = time.monotonic()
        if now - self._last_store < _STORE_PERIOD:
            return
        self._last_store = now
        rows = self.run.pop_final()
        if self.writer is not None:
            self.writer.append(rows)
        if self.live is not None:
            self.live.publish(rows)

    def spin_once(self, executor) -> None:
        """Main-loop body: collect, store, print progress; once the run ended, drain what is
        queued.

        A fast lock-step run can leave thousands of samples queued for this process: once the
        run is over it stops after 0.5 s without a new sample (at most 60 s later).
        """
        executor.spin_once(timeout_sec=0.1)
        self.store()
        self.progress()
        now = time.monotonic()
        if self._drain_until is None and self.finished():
            self._drain_until = now + 60.0
            self._quiet_since = now
        if self._drain_until is not None:
            n = self.run.received
            if n != self._seen:
                self._seen, self._quiet_since = n, now
            if now - self._quiet_since > 0.5 or now > self._drain_until:
                raise NodeExit(0, "run finished")

    def close(self) -> None:
        """Append the remaining rows and close the CSV, if asked for; report late values."""
        rows = self.run.pop_all()
        if self.live is not None:
            self.live.publish(rows)
            self.live.close()
        if self.writer is not None:
            self.writer.append(rows)
            self.writer.close()
            print(f"mpd-monitor: wrote {self.writer.rows} samples to {self.csv}", flush=True)
        print(f"mpd-monitor: {self.run.late} late values (samples, commands or states that "
              f"came after their row was written: not in the time series)", flush=True)
        if self.run.refused:
            print(f"mpd-monitor: {self.run.refused} messages refused, not in the time series "
                  f"(the last: {self.run.last_refusal})", flush=True)


def main(argv: list[str] | None = None) -> int:
    """``mpd-monitor [--csv FILE] [--quiet] [--bag DIR [split options]]``: follow a rig until
    its run ends; with ``--bag``, the recorder runs as a second node of this process."""
    import argparse

    from mpd_common.ros.main import run

    from .recorder import Recorder, add_split_arguments

    parser = argparse.ArgumentParser(prog="mpd-monitor", description=__doc__)
    parser.add_argument("--csv", type=Path, help="write the time series here (as the run goes)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--name", default="monitor", help="node name")
    parser.add_argument(NO_STATE_OPTION, action="store_true", help="the controller publishes "
                        "no ControllerState (one of your own): do not wait for it")
    parser.add_argument("--scenario", type=Path, help="the run's scenario file: r of the "
                        "progress line while no controller state comes (with the events)")
    parser.add_argument("--well", type=Path, help="the run's well file: r of the progress line "
                        "without a scenario's (default: the installed one)")
    parser.add_argument("--bag", type=Path, help="also record every rig topic to this bag "
                        "folder, as `mpd-record BAG` would, with a node named recorder in this "
                        "process (one process for both observers: the rig's publishers deliver "
                        "to one process less); the bag is closed when the monitor ends")
    parser.add_argument("--live", metavar="[HOST:]PORT", help="serve the run to Foxglove as it "
                        "goes: a Foxglove WebSocket server on HOST (default 127.0.0.1), PORT "
                        "(0: a free one); config/foxglove_layout.json plots it")
    add_split_arguments(parser)
    args, ros_args = parser.parse_known_args(argv if argv is not None else sys.argv[1:])
    if args.bag is None and (args.max_bag_duration or args.max_bag_size):
        parser.error("--max-bag-duration and --max-bag-size need --bag")
    state = not args.no_controller_state
    set_point = SetPoint(args.scenario, args.well)
    try:
        address = parse_address(args.live) if args.live is not None else None
    except ValueError as exc:
        parser.error(str(exc))

    def monitor() -> Monitor:
        """The monitor, with its live view if asked for (a port in use: OSError)."""
        live = LiveView(*address, report=lambda text: print(
            f"mpd-monitor: live view: {text}", flush=True)) if address else None
        if live is not None:
            print(f"mpd-monitor: live view on {live.url} (Foxglove: Open connection, "
                  f"Foxglove WebSocket; or {live.app_url})", flush=True)
        try:
            return Monitor(args.name, args.quiet, args.csv, state, set_point, live)
        except BaseException:
            if live is not None:
                live.close()
            raise

    def nodes() -> list[Node]:
        if args.bag is None:
            return [monitor()]
        # the recorder first: a bag folder it refuses leaves the CSV untouched
        recorder = Recorder(args.bag, max_duration=args.max_bag_duration,
                            max_size=args.max_bag_size, controller_state=state)
        try:
            return [monitor(), recorder]
        except BaseException:  # whatever stops the monitor: the bag is closed, then re-raised
            recorder.close()
            recorder.destroy_node()
            raise

    return run(nodes, [sys.argv[0], *ros_args])

"""Following a run: its time series, its progress line, its alarms and its end.

What the monitor and the recording observer share, without their subscriptions: each gives
:class:`RunFollower` the messages it decoded (the monitor from typed subscriptions, the
recorder from the CDR bytes it also writes to the bag), and calls :meth:`RunFollower.tick`
from its main loop. The rows come from one :class:`~mpd_rig.observers.assembly.RunAssembler`
and go to the CSV as the run goes (the rows that can no longer change, a few times a wall
second), so memory stays flat however long the run. :meth:`RunFollower.tick` raises
``NodeExit(0)`` once the run is over, the plant has left and what it sent is taken.
"""

from __future__ import annotations

import argparse
import bisect
import math
import time
from collections.abc import Callable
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
)
from rclpy.node import Node

from ..timeseries import COLUMNS, CsvWriter
from .assembly import RunAssembler
from .live import DEFAULT_HOST, LiveView, parse_address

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


class RunFollower:
    """The time series (to ``csv``, if given), the progress line (unless ``quiet``) and the
    run's end, for the observer ``node`` (``prog`` names it in its closing lines)."""

    def __init__(self, node: Node, prog: str, quiet: bool = False, csv: Path | None = None,
                 controller_state: bool = True, set_point: SetPoint | None = None,
                 live: LiveView | None = None) -> None:
        """``set_point``: r for the progress line while no controller state has come
        (default: the well's); ``live``: serves the final rows and the alarms as they come
        (closed with the follower)."""
        self.node = node
        self.live = live
        self.prog = prog
        self.set_point = set_point or SetPoint()
        self.quiet = quiet
        self.csv = csv
        self.run = RunAssembler(controller_state=controller_state)
        self.writer = CsvWriter(csv, COLUMNS) if csv else None
        self.status: RigStatus | None = None
        self.plant_seen = False
        self._drain_until: float | None = None
        self._quiet_since = 0.0
        self._seen = 0
        self._last_store = 0.0
        self._last_print = 0.0
        self._last_graph = 0.0
        self._ended_since = 0.0

    def streams(self) -> tuple[tuple[topics.Topic, type, Callable[[object], None]], ...]:
        """The topics the follower takes besides the top-side stream, each with its message
        type and handler (an observer subscribes them, or decodes them from raw data)."""
        return ((topics.TRUTH, BottomholeTruthFrame, self.take),
                (topics.ESTIMATE, BottomholeEstimateFrame, self.take),
                (topics.COMMAND, ChokeCommand, self.take),
                (topics.CONTROLLER_STATE, ControllerState, self.take),
                (topics.RIG_STATUS, RigStatus, self.on_status),
                (topics.ALARMS, Alarm, self.on_alarm),
                (topics.RELAYED_EVENTS, ScenarioEvent, self.on_event))

    def take(self, m) -> None:
        """A sample, command or state into the time series; what the assembler refuses is
        logged (throttled)."""
        refused = self.run.refused
        self.run.add(m)
        if self.run.refused > refused:
            self.node.get_logger().warning(
                f"refused {self.run.last_refusal} ({self.run.refused} refused so far)",
                throttle_duration_sec=5.0)

    def on_alarm(self, m: Alarm) -> None:
        """Print every alarm raised or cleared, with its sim time."""
        state = "ALARM" if m.active else "cleared"
        text = f": {m.message}" if m.active and m.message else ""
        print(f"t = {from_time_msg(m.header.stamp):8.2f} s  {state} {m.node}/{m.code}{text}",
              flush=True)
        if self.live is not None:
            self.live.alarm(from_time_msg(m.header.stamp), m.node, m.code, m.active, m.message)

    def on_status(self, m: RigStatus) -> None:
        if not m.running and m.step > 0 and (self.status is None or self.status.running):
            self._ended_since = time.monotonic()
        self.status = m

    def on_event(self, m: ScenarioEvent) -> None:
        """A relayed event (r of the progress line)."""
        self.set_point.on_event(m)

    def _plant_present(self) -> bool | None:
        """Whether the plant is in the graph (checked at most twice a second; None: not now)."""
        now = time.monotonic()
        if now - self._last_graph < 0.5:
            return None
        self._last_graph = now
        return "plant" in self.node.get_node_names()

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

    def tick(self) -> None:
        """Main-loop body after a spin: store, print progress; once the run ended, drain what
        is queued, then ``NodeExit(0)``.

        A fast lock-step run can leave thousands of samples queued for this process: once the
        run is over it stops after 0.5 s without a new sample (at most 60 s later).
        """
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
        """Append the remaining rows and close the CSV, if asked for; serve them and stop the
        live view, if any; report late values."""
        rows = self.run.pop_all()
        if self.writer is not None:
            self.writer.append(rows)
            self.writer.close()
            print(f"{self.prog}: wrote {self.writer.rows} samples to {self.csv}", flush=True)
        if self.live is not None:
            self.live.publish(rows)
            self.live.close()
        print(f"{self.prog}: {self.run.late} late values (samples, commands or states that "
              f"came after their row was written: not in the time series)", flush=True)
        if self.run.refused:
            print(f"{self.prog}: {self.run.refused} messages refused, not in the time series "
                  f"(the last: {self.run.last_refusal})", flush=True)


def add_follow_arguments(parser: argparse.ArgumentParser, csv_help: str) -> None:
    """The options of an observer that follows a run: ``--csv``, ``--quiet``, ``--scenario``
    and ``--well`` (r of the progress line without a controller state)."""
    parser.add_argument("--csv", type=Path, help=csv_help)
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--scenario", type=Path, help="the run's scenario file: r of the "
                        "progress line while no controller state comes (with the events)")
    parser.add_argument("--well", type=Path, help="the run's well file: r of the progress line "
                        "without a scenario's (default: the installed one)")
    parser.add_argument("--live", metavar="[HOST:]PORT", type=_address, help="serve the run to "
                        f"Foxglove as it goes: a Foxglove WebSocket server on HOST:PORT (host "
                        f"{DEFAULT_HOST} unless given; port 0: a free one); "
                        "config/foxglove_layout.json plots it")


def _address(text: str) -> str:
    """``--live``'s value, checked (argparse reports the ValueError's text)."""
    try:
        parse_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def with_live(make: Callable[[LiveView | None], Node], address: str | None,
              prog: str) -> Node:
    """``make(live)``: an observer with its live view on ``address`` (``[HOST:]PORT``; None:
    none), whose address is printed; the view is closed if the observer cannot be made.
    A port in use: OSError (``run`` reports it, exit 2)."""
    if address is None:
        return make(None)
    live = LiveView(*parse_address(address), report=lambda text: print(
        f"{prog}: live view: {text}", flush=True))
    print(f"{prog}: live view on {live.url} (Foxglove: Open connection, Foxglove WebSocket; "
          f"or {live.app_url})", flush=True)
    try:
        return make(live)
    except BaseException:
        live.close()
        raise

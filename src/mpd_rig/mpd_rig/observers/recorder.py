"""The recorder node: every rig topic, /clock and parameter events into a rosbag2 MCAP bag.

Raw subscriptions: the CDR bytes are written as they come, never decoded and re-encoded. They
are polled (:class:`~mpd_common.ros.polled.PolledSubscription`), every ``poll_period`` s of
wall time, not dispatched one by one: the recorder wakes a few dozen times a wall second
however fast the run, instead of once per message (six per control period in lock-step).
With ``--csv`` it is the run's one observer (a recorded run has no monitor): it also decodes
what the time series, the progress line and the run's end need (the sample streams, command,
controller state, status, alarms, relayed events), follows the run as the monitor does
(:class:`~mpd_rig.observers.follower.RunFollower`) and ends by itself with it.
Log times are sim time: the rig's messages' own stamps; messages stamped by other clocks
(parameter events) get the latest sim time seen. A channel is registered with the QoS its
publishers offer when its first message arrives. The file is flushed every second (wall), so
a SIGKILL loses at most that; SIGINT and SIGTERM close the bag completely
(``mpd-bag recover`` repairs a killed one).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from mpd_common.ros import topics
from mpd_common.ros.main import run
from mpd_common.ros.polled import PolledSubscription
from mpd_interfaces.msg import TopsideFrame
from rclpy.node import Node
from rclpy.qos import qos_profile_parameter_events
from rclpy.serialization import deserialize_message

from ..bags.bagio import BagWriter, qos_dicts, stamp_ns
from ..bags.msgdefs import message_class
from .follower import RunFollower, SetPoint, add_follow_arguments, with_live
from .live import LiveView
from .lost_messages import LostMessages
from .readiness import AS_OFFERED, NO_STATE_OPTION, ProgressReporter, TopsideGate, required

PARAMETER_EVENTS = ("/parameter_events", "rcl_interfaces/msg/ParameterEvent")


class Recorder(Node):
    """Records the given topics (default: all of the rig's, /clock and parameter events);
    with ``csv``, also follows the run: its time series, progress (unless ``quiet``), end."""

    def __init__(self, bag: Path, names: Sequence[str] | None = None, name: str = "recorder",
                 flush_period: float = 1.0, max_duration: float = 0.0, max_size: int = 0,
                 controller_state: bool = True, csv: Path | None = None, quiet: bool = True,
                 set_point: SetPoint | None = None, poll_period: float = 0.05,
                 live: LiveView | None = None) -> None:
        """``flush_period``, ``poll_period`` [s wall]: how often the bag is flushed, the
        subscriptions' queues taken; ``live``: the run's live view, with ``csv`` (closed
        with the recorder)."""
        super().__init__(name)
        self.poll_period = poll_period
        self._polled: dict[str, PolledSubscription] = {}  # resolved topic -> subscription
        if csv is not None and names:
            raise ValueError("a time series (--csv) needs every rig topic: no --topics")
        if live is not None and csv is None:
            raise ValueError("a live view follows the run's time series: it needs a csv")
        self.writer = BagWriter(bag, flush_period=flush_period,
                                max_duration_ns=round(max_duration * 1e9), max_size=max_size)
        wanted = [(t.name, t.type_name, t.qos) for t in topics.ALL]
        wanted.append((*PARAMETER_EVENTS, qos_profile_parameter_events))
        if names:
            known = {n.lstrip("/"): (n, ty, q) for n, ty, q in wanted}
            missing = [n for n in names if n.lstrip("/") not in known]
            if missing:
                raise ValueError(f"unknown topics {missing}; known: {sorted(known)}")
            wanted = [known[n.lstrip("/")] for n in names]
        self._types: dict[str, str] = {}
        self.lost = LostMessages(self)
        self._received = 0
        self._latest = 0  # the latest sim time (ns) seen in a sim-stamped message
        self._sim_stamped = {self.resolve_topic_name(t.name) for t in topics.ALL}
        self.follower = None if csv is None else RunFollower(
            self, "mpd-record", quiet, csv, controller_state, set_point, live)
        #: resolved topic -> (type, handler) of what is decoded besides writing it
        self._decoded = {} if self.follower is None else {
            self.resolve_topic_name(t.name): (kind, handle)
            for t, kind, handle in self.follower.streams()}
        subs = {}
        as_offered = {}  # truth, estimate, command, state: the gate subscribes to them
        offered = {t.name for t in AS_OFFERED}
        gated = None
        for topic, type_name, qos in wanted:
            resolved = self.resolve_topic_name(topic)
            self._types[resolved] = type_name
            if topic == topics.TOPSIDE.name:
                gated = (topic, type_name, qos, resolved)
            elif topic in offered:
                as_offered[resolved] = self._subscriber(topic, type_name, resolved)
            else:
                subs[resolved] = self._subscribe(topic, type_name, qos, resolved)
        self.progress_reporter = ProgressReporter(self)
        self._topside = self.resolve_topic_name(topics.TOPSIDE.name)
        if gated is not None:
            TopsideGate(self, subs, lambda: self._subscribe(*gated),
                        awaited=required(controller_state), as_offered=as_offered)
        else:  # no top-side stream to hold back: the offered streams now, volatile
            for spec in AS_OFFERED:
                make = as_offered.get(self.resolve_topic_name(spec.name))
                if make is not None:
                    make(spec.live_qos)
        self.create_timer(flush_period, self._flush)
        self.get_logger().info(f"recording {len(self._types)} topics to {self.writer.path}")

    def _subscribe(self, topic: str, type_name: str, qos, resolved: str) -> PolledSubscription:
        sub = PolledSubscription(self, message_class(type_name), topic, qos, raw=True,
                                 poll_lost=True)
        self._polled[resolved] = sub
        return sub

    def _take(self) -> None:
        """Everything queued on every subscription, topic by topic, and what DDS reported
        lost on it."""
        for topic, sub in list(self._polled.items()):
            for data, _ in sub.take():
                self._on_message(topic, data)
            self.lost.add(topic, sub.take_lost())

    def _subscriber(self, topic: str, type_name: str, resolved: str):
        """A function subscribing to ``topic`` with a given profile."""
        return lambda qos: self._subscribe(topic, type_name, qos, resolved)

    def _on_message(self, topic: str, data: bytes) -> None:
        self._received += 1
        if topic not in self.writer.topics:
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            self.writer.add_topic(topic, self._types[topic], qos_dicts(offered))
        log_time = stamp_ns(data) if topic in self._sim_stamped else None
        if log_time is None:  # e.g. parameter events, stamped by each node's own clock
            log_time = self._latest
        self._latest = max(self._latest, log_time)
        self.writer.write(topic, data, log_time)
        if topic == self._topside:
            m = deserialize_message(data, TopsideFrame)
            if self.follower is not None:
                self.follower.take(m)
            if m.step:
                self.progress_reporter.saw(m.step[-1], m.header.stamp, self._received)
            return
        decoded = self._decoded.get(topic)
        if decoded is not None:
            kind, handle = decoded
            handle(deserialize_message(data, kind))

    def spin_once(self, executor) -> None:
        """Main-loop body: timers and graph events for up to ``poll_period``, then take what
        came; following a run, the follower's turn (:meth:`RunFollower.tick`: ``NodeExit``
        once the run is over)."""
        executor.spin_once(timeout_sec=self.poll_period)
        self._take()
        if self.follower is not None:
            self.follower.tick()

    def _flush(self) -> None:
        if self.writer.topics:
            self.writer.flush()

    def drain(self, executor, quiet: float = 0.3, limit: float = 10.0) -> None:
        """Take what is still queued (until `quiet` s without a message, at most `limit` s)."""
        start = last = time.monotonic()
        count = self._received
        while time.monotonic() - last < quiet and time.monotonic() - start < limit:
            executor.spin_once(timeout_sec=0.05)
            self._take()
            if self._received != count:
                count, last = self._received, time.monotonic()

    def destroy_node(self) -> None:
        """The polled subscriptions first (they are not rclpy's), then the node."""
        for sub in self._polled.values():
            sub.destroy()
        self._polled.clear()
        super().destroy_node()

    def close(self) -> None:
        """Complete the bag (summary, metadata record, metadata.yaml), then the time series
        (if following a run)."""
        try:
            self.writer.close()
            counts = {t.name: t.count for t in self.writer.topics.values()}
            lost = self.lost.summary()
            print(f"mpd-record: {sum(counts.values())} messages on {len(counts)} topics in "
                  f"{self.writer.path}" + (f"; {lost} (DDS reported them lost)" if lost else ""),
                  flush=True)
        finally:
            if self.follower is not None:
                self.follower.close()


def _non_negative(kind: type, unit: str):
    """An argparse type: a finite number >= 0 of ``kind``."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of {unit}") from None
        if not 0 <= value < float("inf"):
            raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number of {unit} "
                                             f">= 0 (0: no split)")
        return value
    return parse


def add_split_arguments(parser: argparse.ArgumentParser) -> None:
    """``--max-bag-duration`` and ``--max-bag-size``, as ``ros2 bag record`` has them."""
    parser.add_argument("--max-bag-duration", type=_non_negative(float, "seconds"), default=0.0,
                        metavar="SECONDS", help="start a new file when the current one spans "
                        "more than this (sim time, s); 0 (default): no split")
    parser.add_argument("--max-bag-size", type=_non_negative(int, "bytes"), default=0,
                        metavar="BYTES", help="start a new file when the current one reaches "
                        "this size (bytes); 0 (default): no split")


def main(argv: list[str] | None = None) -> int:
    """``mpd-record BAG [--topics T ...] [--max-bag-duration S] [--max-bag-size B]
    [--csv FILE [--quiet]]``: record until SIGINT/SIGTERM (with ``--csv``: until the run
    ends), splitting the bag into several files like ``ros2 bag record``."""
    parser = argparse.ArgumentParser(prog="mpd-record", description=__doc__)
    parser.add_argument("bag", type=Path, help="bag folder to create (must not exist)")
    parser.add_argument("--topics", nargs="+", help="only these topics")
    parser.add_argument("--name", default="recorder", help="node name")
    add_split_arguments(parser)
    parser.add_argument(NO_STATE_OPTION, action="store_true", help="the controller publishes "
                        "no ControllerState (one of your own): do not wait for it")
    add_follow_arguments(parser, "also write the run's time series here (as mpd-monitor "
                         "does) and end with the run")
    args, ros_args = parser.parse_known_args(argv if argv is not None else sys.argv[1:])
    if args.csv is None and (args.quiet or args.scenario or args.well or args.live):
        parser.error("--quiet, --scenario, --well and --live need --csv")
    set_point = SetPoint(args.scenario, args.well) if args.csv else None
    return run(lambda: with_live(lambda live: Recorder(
        args.bag, args.topics, args.name, max_duration=args.max_bag_duration,
        max_size=args.max_bag_size, controller_state=not args.no_controller_state,
        csv=args.csv, quiet=args.quiet, set_point=set_point, live=live),
        args.live, "mpd-record"), [sys.argv[0], *ros_args])

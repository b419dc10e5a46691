"""``mpd-replay``: republish a recorded bag with its timing, like ``ros2 bag play``.

The recorded CDR bytes are published as they are (no decoding). Options: ``--rate``,
``--clock`` (publish /clock from bag time so sim-time nodes follow the bag; the recorded
/clock is then not replayed), topic selection and remapping, a start offset, looping (a late
subscriber to a topic with a history is handed the current loop's messages only, unless it
joins while the last loop's subscribers are still acknowledging its end:
:mod:`mpd_rig.bags.loop_publishers`), and waiting
for nodes and subscribers before starting (then ``--delay`` more, default 1 s, for the awaited
nodes' own matches). A bag recorded before the frame messages (one TopsideMeasurement,
BottomholeTruth, BottomholeEstimate per sample) is replayed as frames (:mod:`mpd_rig.bags.legacy`,
``--frame-samples``), so today's nodes take it; a message recorded under an older definition
of its type (an estimate frame without ``p_choke``, as the rig wrote before it carried one)
is re-encoded as today's type (:mod:`mpd_rig.bags.migrate`).

Recipe, re-estimating a recorded run with a live estimator (open loop)::

    mpd-replay runs/X/bag --topics /mpd/topside /mpd/telemetry --clock --rate 5 \\
        --wait-for estimator &
    estimator_node --ros-args --params-file config/estimator.yaml -p k1:=0.03 ...

and record or monitor the new /mpd/estimate beside the recorded one.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

from mpd_common.ros import topics
from mpd_common.ros.main import NodeExit, run, shutdown_requested
from mpd_common.ros.time import to_time_msg
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_parameter_events
from rosgraph_msgs.msg import Clock

from .bagio import RawMessage, read_messages
from .legacy import as_frames
from .loop_publishers import LoopPublishers
from .migrate import encode_current
from .msgdefs import message_class

_QOS = {"/" + t.name.lstrip("/"): t.qos for t in topics.ALL}
_QOS["/parameter_events"] = qos_profile_parameter_events


def _current(m: RawMessage) -> RawMessage:
    """The message as today's type (re-encoded if recorded under another definition)."""
    data = encode_current(m.type_name, m.schema, m.data)
    return m if data is m.data else replace(m, data=data, schema="")


class Replay(Node):
    """Plays a bag once (or in a loop) and then ends."""

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__("replay")
        self.args = args
        remap = dict(r.split(":=", 1) for r in args.remap)
        selected = {"/" + t.lstrip("/") for t in args.topics} if args.topics else None
        excluded = {"/" + t.lstrip("/") for t in args.exclude}
        if args.clock:
            excluded.add("/clock")
        self.messages = list(map(_current, as_frames(
            (m for m in read_messages(args.bag)
             if (selected is None or m.topic in selected) and m.topic not in excluded),
            args.frame_samples)))
        if not self.messages:
            raise ValueError(f"{args.bag}: nothing to replay with this topic selection")
        start = self.messages[0].log_time_ns + round(args.start_offset * 1e9)
        self.messages = [m for m in self.messages if m.log_time_ns >= start]
        self.outputs = LoopPublishers(self)  # a publisher per topic, renewed at each loop
        for m in self.messages:
            self.outputs.add(m.topic, message_class(m.type_name), remap.get(m.topic, m.topic),
                             _QOS.get(m.topic, QoSProfile(depth=1000)))
        self.clock = self.create_publisher(Clock, "/clock", topics.CLOCK.qos) if args.clock \
            else None
        self.wait_for = [n for n in args.wait_for.split(",") if n]
        self.started = False
        self.ready_since: float | None = None  # wall time the awaited nodes were first seen
        self.index = 0
        self.loops = 0
        self.rematching = False
        self.get_logger().info(f"replaying {len(self.messages)} messages on "
                               f"{sorted(self.outputs.by_topic)} at x{args.rate:g}")

    def _ready(self) -> bool:
        names = set(self.get_node_names())
        if any(n not in names for n in self.wait_for):
            return False
        return all(p.get_subscription_count() >= 1 for p in self.outputs.by_topic.values()) \
            if self.wait_for else True

    def spin_once(self, executor) -> None:
        self.outputs.retire()
        if self.rematching:  # a new loop waits for its publishers' subscribers
            executor.spin_once(timeout_sec=0.01)
            if self.outputs.matched():
                self.rematching = False
                self.t0_wall = time.monotonic()
            return
        if not self.started:
            executor.spin_once(timeout_sec=0.05)
            if self._ready() and self.ready_since is None:
                self.ready_since = time.monotonic()
            if self.ready_since is not None \
                    and time.monotonic() >= self.ready_since + self.args.delay:
                self.started = True
                self.t0_wall = time.monotonic()
                self.t0_bag = self.messages[0].log_time_ns
                self.next_clock = self.t0_bag
            return
        rate = self.args.rate
        for _ in range(200):  # a burst, then let the executor breathe
            if self.index >= len(self.messages):
                self._end_of_bag()
                return
            m = self.messages[self.index]
            if rate > 0.0:
                due = self.t0_wall + (m.log_time_ns - self.t0_bag) * 1e-9 / rate
                wait = due - time.monotonic()
                if wait > 0.0:
                    executor.spin_once(timeout_sec=min(wait, 0.05))
                    return
            if self.clock is not None and m.log_time_ns >= self.next_clock:
                self.clock.publish(Clock(clock=to_time_msg(m.log_time_ns * 1e-9)))
                self.next_clock = m.log_time_ns + round(self.args.clock_period * 1e9)
            self.outputs.by_topic[m.topic].publish(m.data)
            self.index += 1
            if shutdown_requested():
                return
        executor.spin_once(timeout_sec=0.0)

    def _end_of_bag(self) -> None:
        self.loops += 1
        if self.args.loop:  # the topics with a history get new publishers (LoopPublishers)
            self.outputs.renew()
            self.rematching = True
            self.index = 0
            return
        raise NodeExit(0, f"replayed {len(self.messages)} messages")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-replay", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bag", type=Path, help="bag folder (or .mcap file)")
    parser.add_argument("--rate", type=float, default=1.0,
                        help="speed factor (default 1; 0 = as fast as possible)")
    parser.add_argument("--clock", action="store_true", help="publish /clock from bag time")
    parser.add_argument("--clock-period", type=float, default=0.01,
                        help="bag-time period of the published /clock (s)")
    parser.add_argument("--topics", nargs="+", default=[], help="only these topics")
    parser.add_argument("--exclude", nargs="+", default=[], help="not these topics")
    parser.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO",
                        help="publish a topic under another name")
    parser.add_argument("--start-offset", type=float, default=0.0,
                        help="skip the first S seconds of the bag")
    parser.add_argument("--loop", action="store_true", help="play again and again")
    parser.add_argument("--frame-samples", type=int, default=5,
                        help="a bag of per-sample messages (recorded before frames) is "
                             "replayed as frames of this many samples (default 5)")
    parser.add_argument("--wait-for", default="",
                        help="comma-separated nodes to wait for (and a subscriber per topic)")
    parser.add_argument("--delay", type=float, default=None,
                        help="wall seconds to wait before playing, once the awaited nodes are "
                             "there (default 1 with --wait-for, for their own subscriptions "
                             "to match each other's publishers, else 0)")
    args, ros_args = parser.parse_known_args(argv if argv is not None else sys.argv[1:])
    if args.delay is None:
        args.delay = 1.0 if args.wait_for else 0.0
    if args.delay < 0.0:
        parser.error("--delay must be >= 0")
    if args.rate < 0.0 or args.start_offset < 0.0 or args.clock_period <= 0.0:
        parser.error("--rate and --start-offset must be >= 0, --clock-period > 0")
    if args.frame_samples < 1:
        parser.error("--frame-samples must be >= 1")
    for r in args.remap:
        if ":=" not in r:
            parser.error(f"--remap expects FROM:=TO, got {r!r}")
    return run(lambda: Replay(args), [sys.argv[0], *ros_args])

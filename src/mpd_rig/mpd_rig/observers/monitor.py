"""The rig monitor: follows a running rig, prints progress, and writes its time series.

The observer of a run without a recording (a recorded run's is the recorder,
``mpd-record BAG --csv FILE``). It prints every alarm raised or cleared. It subscribes to
every sample stream and assembles them by plant step into the same columns as the offline
``mpd-sim`` (:mod:`mpd_rig.observers.assembly`, through
:class:`~mpd_rig.observers.follower.RunFollower`), so a ROS run and an offline run of the same
scenario compare line by line. The CSV is written as the run goes, so the monitor's memory
stays flat however long the run. It ends when the run is over and the plant has left, or on
SIGINT/SIGTERM.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mpd_common.ros import topics
from mpd_interfaces.msg import TopsideFrame
from rclpy.node import Node

from .follower import RunFollower, SetPoint, add_follow_arguments, with_live
from .live import LiveView
from .readiness import AS_OFFERED, NO_STATE_OPTION, ProgressReporter, TopsideGate, required


class Monitor(Node):
    """Collects the rig's samples by step, appends the final rows to the CSV (if given) and
    reports progress once a wall second."""

    def __init__(self, name: str = "monitor", quiet: bool = False,
                 csv: Path | None = None, controller_state: bool = True,
                 set_point: SetPoint | None = None, live: LiveView | None = None) -> None:
        """``set_point``: r for the progress line while no controller state has come
        (default: the well's); ``live``: the run's live view (closed with the monitor)."""
        super().__init__(name)
        self.follower = RunFollower(self, "mpd-monitor", quiet, csv, controller_state,
                                    set_point, live)
        subs = {}
        # truth, estimate, command, state: subscribed by the gate, with the history offered
        offered = {t.name for t in AS_OFFERED}
        as_offered = {}
        for topic, msg_type, handle in self.follower.streams():
            if topic.name in offered:
                as_offered[self.resolve_topic_name(topic.name)] = self._subscriber(
                    msg_type, topic.name, handle)
            else:
                sub = self.create_subscription(msg_type, topic.name, handle, topic.qos)
                if topic is topics.RIG_STATUS:
                    subs[sub.topic_name] = sub
        self.progress_reporter = ProgressReporter(self)
        TopsideGate(self, subs, lambda: self.create_subscription(
            TopsideFrame, topics.TOPSIDE.name, self._on_topside, topics.TOPSIDE.qos),
            awaited=required(controller_state), as_offered=as_offered)

    def _subscriber(self, msg_type: type, topic: str, handle):
        """A function subscribing ``handle`` to ``topic`` with a given profile."""
        return lambda qos: self.create_subscription(msg_type, topic, handle, qos)

    def _on_topside(self, m: TopsideFrame) -> None:
        self.follower.take(m)
        if m.step:
            self.progress_reporter.saw(m.step[-1], m.header.stamp, self.follower.run.received)

    def spin_once(self, executor) -> None:
        """Main-loop body: take what came, then the follower's turn
        (:meth:`RunFollower.tick`: ``NodeExit`` once the run is over)."""
        executor.spin_once(timeout_sec=0.1)
        self.follower.tick()

    def close(self) -> None:
        """The rest of the time series to the CSV; report late values."""
        self.follower.close()


def main(argv: list[str] | None = None) -> int:
    """``mpd-monitor [--csv FILE] [--quiet]``: follow a rig until its run ends."""
    import argparse

    from mpd_common.ros.main import run

    parser = argparse.ArgumentParser(prog="mpd-monitor", description=__doc__)
    add_follow_arguments(parser, "write the time series here (as the run goes)")
    parser.add_argument("--name", default="monitor", help="node name")
    parser.add_argument(NO_STATE_OPTION, action="store_true", help="the controller publishes "
                        "no ControllerState (one of your own): do not wait for it")
    args, ros_args = parser.parse_known_args(argv if argv is not None else sys.argv[1:])
    set_point = SetPoint(args.scenario, args.well)
    return run(lambda: with_live(lambda live: Monitor(args.name, args.quiet, args.csv,
                                                      not args.no_controller_state,
                                                      set_point, live),
                                 args.live, "mpd-monitor"),
               [sys.argv[0], *ros_args])

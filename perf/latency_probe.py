"""A passive rclpy node that timestamps top-side messages and choke commands as they arrive.

``python latency_probe.py --out FILE [--name NAME] [--executor events|single]``: subscribes
to mpd/topside and mpd/choke_command with the rig's own QoS and message types (from the
installed ``mpd_common.ros.topics``, so the same probe runs on a rig of frames,
``TopsideFrame``, and on one of a message per sample, ``TopsideMeasurement``), records the
monotonic wall time of the FIRST arrival of each top-side message, keyed by its newest
sample's step (a frame's last ``step``, a measurement's ``step``), and of each command (by
``ChokeCommand.step``, the sample it answers; re-sent frames and answers are ignored), and on
SIGINT/SIGTERM (after taking what is still queued: a slow probe may lag the rig) writes them
as JSON: ``{"topside": {step: t}, "command": {step: t},
"duplicates": n, "topside_type": "pkg/msg/Type", "frames": bool, ...}``. The benchmark
computes command-minus-topside per control step (the loop latency as a third process sees
it). Default: an EventsExecutor spun with ``spin_once`` (its ``spin()`` does not work in this
build). ``--executor single`` uses the SingleThreadedExecutor instead, because only that one
delivers rclpy's MessageInfo (the EventsExecutor of this build fails with "SystemError: null
argument to internal routine" on a ``(msg, info)`` callback): it then also records each
message's DDS ``source_timestamp`` (publisher's write time, system clock, in s) as
``topside_src`` / ``command_src``, which gives the loop latency without the probe's own delays.
"""

from __future__ import annotations

import argparse
import importlib
import json
import signal
import sys
import time
from pathlib import Path

import rclpy
from mpd_common.ros import topics
from mpd_interfaces.msg import ChokeCommand
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

_stop: list[int] = []


def message_class(type_name: str) -> type:
    """The message class of a ROS type name such as "mpd_interfaces/msg/TopsideFrame"."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


class Probe(Node):
    def __init__(self, name: str, with_info: bool) -> None:
        super().__init__(name)
        self.topside: dict[int, float] = {}
        self.command: dict[int, float] = {}
        self.topside_src: dict[int, float] = {}
        self.command_src: dict[int, float] = {}
        self.duplicates = 0
        topside_type = message_class(topics.TOPSIDE.type_name)
        self.frames = topside_type.get_fields_and_field_types()["step"].startswith("sequence")

        def topside_step(m) -> int:  # the newest sample's
            return int(m.step[-1]) if self.frames else m.step

        if with_info:  # rclpy passes MessageInfo to callbacks taking two arguments
            def on_topside(m, info):
                self._record(self.topside, self.topside_src, topside_step(m), info)

            def on_command(m, info):
                self._record(self.command, self.command_src, m.step, info)
        else:
            def on_topside(m):
                self._record(self.topside, None, topside_step(m), None)

            def on_command(m):
                self._record(self.command, None, m.step, None)
        self.create_subscription(topside_type, topics.TOPSIDE.name, on_topside,
                                 topics.TOPSIDE.qos)
        self.create_subscription(ChokeCommand, topics.COMMAND.name, on_command,
                                 topics.COMMAND.qos)

    def _record(self, arrivals: dict[int, float], sources: dict[int, float] | None, step: int,
                info) -> None:
        t = time.monotonic()
        if step in arrivals:
            self.duplicates += 1
            return
        arrivals[step] = t
        if sources is not None and info is not None:
            sources[step] = info["source_timestamp"] * 1e-9


def drain(executor, node: Probe, limit: float = 5.0) -> None:
    """Take the messages still queued: spin until one 0.05 s spin brings none (at most
    ``limit`` s wall)."""
    def seen() -> int:
        return len(node.topside) + len(node.command) + node.duplicates

    deadline = time.monotonic() + limit
    before = -1
    while rclpy.ok() and seen() != before and time.monotonic() < deadline:
        before = seen()
        executor.spin_once(timeout_sec=0.05)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--name", default="latency_probe")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    args, ros_args = p.parse_known_args()
    rclpy.init(args=[sys.argv[0], *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, f: _stop.append(s))
    single = args.executor == "single"
    executor = SingleThreadedExecutor() if single else EventsExecutor()
    node = Probe(args.name, with_info=single)
    executor.add_node(node)
    try:
        while rclpy.ok() and not _stop:
            executor.spin_once(timeout_sec=0.05)
        drain(executor, node)
    finally:
        data = {"topside": node.topside, "command": node.command,
                "topside_src": node.topside_src, "command_src": node.command_src,
                "duplicates": node.duplicates, "executor": args.executor,
                "topside_type": topics.TOPSIDE.type_name, "frames": node.frames}
        args.out.write_text(json.dumps(data), encoding="utf-8")
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

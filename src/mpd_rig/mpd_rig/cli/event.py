"""``mpd-event``: publish a scenario event (a parameter change, optionally at a sim time).

Equivalent on a full ROS 2 install::

    ros2 topic pub --once --keep-alive 1 /mpd/events mpd_interfaces/msg/ScenarioEvent \\
      "{node: plant, parameter: q_pump, value: '0.0041667', ramp_time: 2.0, stamp_apply: {sec: 40}}"

It then listens on /mpd/refused_changes for a moment and reports a refusal (exit 1).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from mpd_common.ros import topics
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import AppliedChange, ScenarioEvent

from .ros_client import client_node


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-event", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("node", help="plant, estimator or controller")
    parser.add_argument("parameter")
    parser.add_argument("value", help="YAML scalar")
    parser.add_argument("--at", type=float, default=0.0,
                        help="sim time to apply it (s; default: at the next sample)")
    parser.add_argument("--ramp", type=float, default=0.0, help="ramp time (s)")
    parser.add_argument("--note", default="", help="free text kept with the event")
    parser.add_argument("--wait", type=float, default=2.0,
                        help="seconds to listen for a refusal (2)")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="seconds to wait for a subscriber (10)")
    args = parser.parse_args(argv)
    if args.at < 0.0 or args.ramp < 0.0:
        parser.error("--at and --ramp must be >= 0")
    refusals: list[AppliedChange] = []
    with client_node("mpd_event") as (node, executor):
        pub = node.create_publisher(ScenarioEvent, topics.EVENTS.name,
                                    topics.EVENTS.latched_qos)

        tag = f"mpd-event:{os.getpid()}:{time.monotonic_ns()}"

        def on_change(msg: AppliedChange) -> None:
            if msg.source == tag and not msg.accepted:
                refusals.append(msg)

        node.create_subscription(AppliedChange, topics.REFUSED.name, on_change,
                                 topics.REFUSED.qos)
        deadline = time.monotonic() + args.timeout
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print("mpd-event: no node subscribes to the event topic", file=sys.stderr)
                return 2
            executor.spin_once(timeout_sec=0.05)
        msg = ScenarioEvent()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.stamp_apply = to_time_msg(args.at)
        msg.node, msg.parameter, msg.value = args.node, args.parameter, args.value
        msg.ramp_time, msg.source, msg.note = args.ramp, tag, args.note
        pub.publish(msg)
        end = time.monotonic() + args.wait
        while time.monotonic() < end and not refusals:
            executor.spin_once(timeout_sec=0.05)
    if refusals:
        print(f"mpd-event: refused: {refusals[-1].reason}", file=sys.stderr)
        return 1
    when = f"at t = {args.at:g} s" if args.at > 0.0 else "at the next sample"
    print(f"event sent: {args.node}.{args.parameter} = {args.value} {when}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

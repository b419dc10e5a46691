"""The CPU floor of the free-running plant's ROS traffic at x1: the messages, nothing else.

``python io_floor.py plant SECONDS`` publishes what the plant publishes at time_scale 1, with
the rig's topics and QoS: a 5-sample ``TopsideFrame`` and ``BottomholeTruthFrame`` every
50 ms (wall), /clock every 0.25 s; it waits in the EventsExecutor between frames and takes
the commands with a ``PolledSubscription``, as the plant does. No model, no checks, no
parameters or status. ``python io_floor.py answerer SECONDS`` answers each top-side frame
with a ``ChokeCommand`` (the estimator's and the controller's traffic, without their work);
``python io_floor.py reader SECONDS`` takes the top-side and truth frames (an observer: the
rig's monitor and recorder each do). With an answerer and two readers the plant side has the
rig's fan-out: three readers of each top-side frame, two of each truth frame. The plant side
waits for them, then prints one JSON line: its utime+stime share of a core over SECONDS, the
frames sent and the commands taken. Benchmark use only (bench_cpu.py): the difference between
the plant's share and this floor is what the plant's own Python costs.
"""

from __future__ import annotations

import json
import os
import sys
import time

import rclpy
from benchlib import cpu_seconds
from mpd_common.ros import topics
from mpd_common.ros.polled import PolledSubscription
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import BottomholeTruthFrame, ChokeCommand, TopsideFrame
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

FRAME = 0.05  # s wall between frames (x1)
SAMPLES = 5  # samples of 10 ms in a frame
CLOCK_EVERY = 5  # frames between /clock messages (0.25 s)
_FIELDS = ("p_pump", "p_choke", "q_pump", "q_choke", "q_back", "z_c", "u_c_held")


def frames(k: int) -> tuple[TopsideFrame, BottomholeTruthFrame]:
    """The top-side and truth frames of samples k .. k + SAMPLES - 1."""
    steps = list(range(k, k + SAMPLES))
    t = [s * 0.01 for s in steps]
    top = TopsideFrame(dt=0.01, step=steps, t=t, telemetry_count=[0] * SAMPLES)
    for name in _FIELDS:
        setattr(top, name, [0.5] * SAMPLES)
    top.header.stamp = to_time_msg(t[-1])
    truth = BottomholeTruthFrame(step=steps, t=t, p_bit=[340.0] * SAMPLES,
                                 q_bit=[0.01] * SAMPLES)
    truth.header.stamp = top.header.stamp
    return top, truth


def plant(node: Node, executor: EventsExecutor, seconds: float, readers: int) -> dict:
    """Frames out on the wall clock, commands polled at each wake-up, once the answerer and
    ``readers`` observers have matched."""
    pub_top = node.create_publisher(TopsideFrame, topics.TOPSIDE.name, topics.TOPSIDE.qos)
    pub_truth = node.create_publisher(BottomholeTruthFrame, topics.TRUTH.name,
                                      topics.TRUTH.qos)
    pub_clock = node.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
    commands = PolledSubscription(node, ChokeCommand, topics.COMMAND.name,
                                  topics.COMMAND.live_qos)
    try:
        deadline = time.monotonic() + 60.0
        while (pub_top.get_subscription_count() < 1 + readers
               or pub_truth.get_subscription_count() < readers
               or commands.get_publisher_count() == 0):
            if time.monotonic() > deadline:
                raise RuntimeError(f"the answerer and {readers} readers did not match in 60 s")
            executor.spin_once(timeout_sec=0.05)
        cpu0, wall0 = cpu_seconds(os.getpid()), time.monotonic()
        sent = taken = 0
        due = wall0
        while due < wall0 + seconds:
            due += FRAME
            while (wait := due - time.monotonic()) > 0.0:
                executor.spin_once(timeout_sec=wait)
            taken += sum(1 for _ in commands.take())
            top, truth = frames(sent * SAMPLES)
            pub_top.publish(top)
            pub_truth.publish(truth)
            if sent % CLOCK_EVERY == 0:
                pub_clock.publish(Clock(clock=top.header.stamp))
            sent += 1
        share = (cpu_seconds(os.getpid()) - cpu0) / (time.monotonic() - wall0)
    finally:
        commands.destroy()
    return {"cpu": share, "frames": sent, "commands": taken}


def answerer(node: Node, executor: EventsExecutor, seconds: float) -> None:
    """One command per top-side frame, stamped with its newest sample."""
    pub = node.create_publisher(ChokeCommand, topics.COMMAND.name, topics.COMMAND.qos)

    def answer(frame: TopsideFrame) -> None:
        cmd = ChokeCommand(step=frame.step[-1], u_c=0.3)
        cmd.header.stamp = frame.header.stamp
        pub.publish(cmd)

    node.create_subscription(TopsideFrame, topics.TOPSIDE.name, answer, topics.TOPSIDE.qos)
    spin(executor, seconds)


def reader(node: Node, executor: EventsExecutor, seconds: float) -> None:
    """Takes every top-side and truth frame, as an observer does."""
    node.create_subscription(TopsideFrame, topics.TOPSIDE.name, lambda m: None,
                             topics.TOPSIDE.qos)
    node.create_subscription(BottomholeTruthFrame, topics.TRUTH.name, lambda m: None,
                             topics.TRUTH.qos)
    spin(executor, seconds)


def spin(executor: EventsExecutor, seconds: float) -> None:
    """Serve the node's callbacks for ``seconds`` (wall)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)


def main() -> int:
    roles = {"answerer": answerer, "reader": reader}
    if len(sys.argv) < 3 or sys.argv[1] not in ("plant", *roles):
        print("usage: io_floor.py plant SECONDS [READERS] | answerer SECONDS | reader SECONDS",
              file=sys.stderr)
        return 2
    role, seconds = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = Node(f"io_floor_{role}_{os.getpid()}")
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        if role == "plant":
            readers = int(sys.argv[3]) if len(sys.argv) > 3 else 0
            print(json.dumps(plant(node, executor, seconds, readers)), flush=True)
        else:
            roles[role](node, executor, seconds)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""What a stock ``ros2 topic pub --once /mpd/events mpd_interfaces/msg/ScenarioEvent
"{node: N, parameter: P, value: 'V', source: S}"`` does (ros2cli 0.36, default options): a
new process with one publisher of the ``default`` profile (reliable, volatile, keep last 10),
which polls every 0.1 s for one matching subscription, publishes once right after the first
match, sleeps the 0.1 s ``--keep-alive`` without spinning and leaves.

Usage, in the rig's ROS domain:
    ``stock_pub_once.py NODE PARAMETER VALUE SOURCE``   one publisher process, as above
    ``stock_pub_once.py --fork``   reads lines ``NODE PARAMETER VALUE SOURCE`` on stdin and for
        each forks a new process that does the same, waits for it and prints its exit code: the
        same publisher in a new process (a new DDS participant) each time, without the second
        of Python and rclpy imports that a fresh interpreter spends before it. The parent
        never initialises rclpy, so each child starts with no context, node or DDS thread.
"""

import os
import sys
import time

import rclpy
from mpd_interfaces.msg import ScenarioEvent
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def main(node_name: str, parameter: str, value: str, source: str) -> int:
    rclpy.init()
    node = rclpy.create_node("_ros2cli_stock_pub")
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    pub = node.create_publisher(ScenarioEvent, "/mpd/events", qos)
    deadline = time.monotonic() + 60.0
    while pub.get_subscription_count() < 1:  # ros2cli: -w 1 with --once
        if time.monotonic() > deadline:
            print("no subscriber matched", file=sys.stderr)
            return 1
        time.sleep(0.1)
    pub.publish(ScenarioEvent(node=node_name, parameter=parameter, value=value,
                              source=source))
    time.sleep(0.1)  # --keep-alive 0.1
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def fork_each() -> int:
    """One forked publisher process per line of stdin; its exit code on a line of stdout."""
    for line in sys.stdin:
        args = line.split()
        if len(args) != 4:
            print(f"expected NODE PARAMETER VALUE SOURCE, got {line!r}", file=sys.stderr)
            return 2
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                code = main(*args)
            finally:
                sys.stderr.flush()
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        print(os.waitstatus_to_exitcode(status), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(fork_each() if sys.argv[1:] == ["--fork"] else main(*sys.argv[1:5]))

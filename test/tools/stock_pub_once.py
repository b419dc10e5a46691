"""What a stock ``ros2 topic pub --once /mpd/events mpd_interfaces/msg/ScenarioEvent
"{node: N, parameter: P, value: 'V', source: S}"`` does (ros2cli 0.36, default options): a
new process with one publisher of the ``default`` profile (reliable, volatile, keep last 10),
which polls every 0.1 s for one matching subscription, publishes once right after the first
match, sleeps the 0.1 s ``--keep-alive`` without spinning and leaves.

Usage: ``stock_pub_once.py NODE PARAMETER VALUE SOURCE`` (in the rig's ROS domain).
"""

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


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))

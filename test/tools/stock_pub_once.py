"""What ``ros2 topic pub --once [--keep-alive K] /mpd/events mpd_interfaces/msg/ScenarioEvent
"{node: N, parameter: P, value: 'V', source: S}"`` does (ros2cli 0.36, default QoS): a
new process whose node spins 0.5 s for discovery (``--spin-time``) before it creates one
publisher of the ``default`` profile (reliable, volatile, keep last 10), which polls every
0.1 s for one matching subscription, publishes once right after the first match, sleeps
``--keep-alive`` (default 0.1 s) without spinning and leaves. After the spin the writer matches the
plant's reader as it is created and publishes at once: the plant's reader has not yet
matched the new writer, drops the sample and must ask for it again.

Usage: ``stock_pub_once.py NODE PARAMETER VALUE SOURCE [KEEP_ALIVE]`` (in the rig's ROS
domain; KEEP_ALIVE in seconds, default 0.1 as ros2cli's).
"""

import sys
import time

import rclpy
from mpd_interfaces.msg import ScenarioEvent
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def main(node_name: str, parameter: str, value: str, source: str,
         keep_alive: str = "0.1") -> int:
    rclpy.init()
    node = rclpy.create_node("_ros2cli_stock_pub")
    end = time.monotonic() + 0.5  # ros2cli's DirectNode: --spin-time 0.5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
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
    time.sleep(float(keep_alive))  # --keep-alive
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:6]))

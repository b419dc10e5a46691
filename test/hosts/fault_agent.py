"""Applies link faults at given sim times: a process on the plant's host that follows /clock.

Usage: python fault_agent.py SCHEDULE.json RESULT.json (with the rig's ROS environment).
SCHEDULE is a list of {"t": sim s, "ns": namespace, "script": nftables script, "read": table
name or ""}: at sim time t the script is loaded into that namespace; "read" names a fault
table whose per-rule drop counters are read first (before a script that removes it).
RESULT gets, per entry, the sim time at which it was applied and the counters read. The agent
exits once every entry is applied, or after 600 s of wall time.
"""

import json
import sys
import time

import rclpy
from mpd_common.ros.time import from_time_msg
from netlab import drop_counts, nft  # beside this script (its folder is on sys.path)
from rosgraph_msgs.msg import Clock


def main() -> int:
    with open(sys.argv[1]) as f:
        schedule = sorted(json.load(f), key=lambda e: e["t"])
    done: list[dict] = []
    rclpy.init()
    node = rclpy.create_node("fault_agent")
    now = [0.0]
    node.create_subscription(Clock, "/clock",
                             lambda m: now.__setitem__(0, from_time_msg(m.clock)), 10)
    deadline = time.monotonic() + 600.0
    while schedule and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)
        while schedule and now[0] >= schedule[0]["t"]:
            entry = schedule.pop(0)
            ns, table = entry["ns"], entry.get("read")
            read = drop_counts(nft(ns, "-j", "list", "table", "inet", table)) if table else {}
            nft(ns, "-f", "-", stdin=entry["script"])
            done.append({**entry, "applied_at": now[0], "counters": read})
            print(f"t = {now[0]:.3f} s: applied in {entry['ns']}:\n{entry['script']}",
                  flush=True)
    with open(sys.argv[2], "w") as f:
        json.dump(done, f, indent=1)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if not schedule else 1


if __name__ == "__main__":
    sys.exit(main())

"""Applies link faults at given sim times: a process on the plant's host that follows /clock.

Usage: python fault_agent.py SCHEDULE.json RESULT.json (with the rig's ROS environment).
SCHEDULE is a list of {"t": sim s, "ns": namespace, "script": nftables script, "read": table
name or ""}: at sim time t the script is loaded into that namespace; "read" names a fault
table whose per-rule drop counters are read first (before a script that removes it).
RESULT gets, per entry, the sim time at which it was applied and the counters read. The agent
exits once every entry is applied, or after 600 s of wall time.
"""

import json
import subprocess
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock


def _nft(ns: str, *args: str, stdin: str | None = None) -> str:
    done = subprocess.run(["ip", "netns", "exec", ns, "nft", *args], input=stdin,
                          capture_output=True, text=True, check=True)
    return done.stdout


def _counters(ns: str, table: str) -> dict[str, int]:
    found: dict[str, int] = {}
    for item in json.loads(_nft(ns, "-j", "list", "table", "inet", table))["nftables"]:
        rule = item.get("rule")
        if rule and "comment" in rule:
            packets = sum(e["counter"]["packets"] for e in rule["expr"] if "counter" in e)
            found[rule["comment"]] = found.get(rule["comment"], 0) + packets
    return found


def main() -> int:
    with open(sys.argv[1]) as f:
        schedule = sorted(json.load(f), key=lambda e: e["t"])
    done: list[dict] = []
    rclpy.init()
    node = rclpy.create_node("fault_agent")
    now = [0.0]
    node.create_subscription(Clock, "/clock", lambda m: now.__setitem__(
        0, m.clock.sec + 1e-9 * m.clock.nanosec), 10)
    deadline = time.monotonic() + 600.0
    while schedule and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)
        while schedule and now[0] >= schedule[0]["t"]:
            entry = schedule.pop(0)
            read = _counters(entry["ns"], entry["read"]) if entry.get("read") else {}
            _nft(entry["ns"], "-f", "-", stdin=entry["script"])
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

"""A passive probe that finds the stalls of the plant's /clock and how far observers lagged then.

``python hold_probe.py --out FILE [--name NAME] [--period S] [--min-gap S]``: polls (no
executor, no callbacks; every ``--period`` s wall, default 0.005) the newest /clock message (a
best-effort depth-1 reader, so the plant's sends cost it almost nothing) and every
``mpd/observer_progress`` report. A stall is a gap of more than ``--min-gap`` s wall (default
0.01) between the DDS source timestamps of two consecutive /clock messages it took; its lag
is how far (sim s) the most lagging observer that reported in the last 10 s wall was behind
the plant's clock at the first poll that saw no new /clock. The benchmark decides from the
lag whether the plant held time for an observer (it does while one lags more than its
``observer_max_lag`` steps). On SIGINT/SIGTERM it writes JSON: ``{"stalls": [[start, end,
lag], ...] (epoch s, epoch s, sim s), "first_clock": sim s, "clocks": n, "reports": n}``.

Resolution: stalls shorter than ``--min-gap`` are not seen; a stall's end can be late by one
/clock period (a depth-1 reader keeps only the newest message).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

import rclpy
from mpd_common.ros import topics
from mpd_interfaces.msg import ObserverProgress
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

SILENCE = 10.0  # s wall: an observer silent this long no longer holds the plant (ObserverPacer)

_stop: list[int] = []


def stamp_s(t) -> float:
    return t.sec + 1e-9 * t.nanosec


def take(sub) -> tuple[object, dict] | None:
    """The next message of ``sub`` and its MessageInfo, None if there is none (rclpy's own
    take, as its executors do it)."""
    with sub.handle:
        return sub.handle.take_message(sub.msg_type, False)


def max_lag(sim: float, seen: dict[str, tuple[float, float]], now: float) -> float:
    """How far [sim s] the most lagging observer still reporting is behind sim time ``sim``."""
    return max((sim - t for t, wall in seen.values() if now - wall <= SILENCE), default=0.0)


def poll(node: Node, period: float, min_gap: float) -> dict:
    """Poll until a signal; the stalls found and counters."""
    clock = node.create_subscription(Clock, topics.CLOCK.name, lambda m: None,
                                     QoSProfile(depth=1,
                                                reliability=ReliabilityPolicy.BEST_EFFORT))
    progress_qos = topics.PROGRESS.qos
    progress_qos.depth = 100
    progress = node.create_subscription(ObserverProgress, topics.PROGRESS.name,
                                        lambda m: None, progress_qos)
    seen: dict[str, tuple[float, float]] = {}  # observer -> (its sim time, wall of report)
    stalls: list[list[float]] = []
    first = sim = last_src = None
    stall_lag: float | None = None
    clocks = reports = 0
    while not _stop:
        time.sleep(period)
        now = time.monotonic()
        while (got := take(progress)) is not None:
            seen[got[0].node] = (stamp_s(got[0].header.stamp), now)
            reports += 1
        got = take(clock)
        if got is None:
            if sim is not None and stall_lag is None:
                stall_lag = max_lag(sim, seen, now)
            continue
        clocks += 1
        src = got[1]["source_timestamp"] * 1e-9
        if sim is None:
            first = stamp_s(got[0].clock)
        elif src - last_src > min_gap:  # (a late poll may not have seen the stall begin)
            stalls.append([last_src, src, stall_lag if stall_lag is not None
                           else max_lag(sim, seen, now)])
        sim, last_src, stall_lag = stamp_s(got[0].clock), src, None
    return {"stalls": stalls, "first_clock": first, "clocks": clocks, "reports": reports}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--name", default="hold_probe")
    p.add_argument("--period", type=float, default=0.005, help="poll period [s wall]")
    p.add_argument("--min-gap", type=float, default=0.01, help="shortest stall [s wall]")
    args, ros_args = p.parse_known_args()
    rclpy.init(args=[sys.argv[0], *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, f: _stop.append(s))
    node = Node(args.name)
    try:
        data = poll(node, args.period, args.min_gap)
        args.out.write_text(json.dumps(data), encoding="utf-8")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

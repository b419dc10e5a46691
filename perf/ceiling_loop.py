"""The ceiling of the lock-step rig: a bare three-process rclpy loop with the rig's messages.

``python ceiling_loop.py plant|estimator|controller [--periods N] [--out FILE]``, one process
per role, on the rig's topics with the rig's message types and QoS: the plant publishes a
5-sample ``TopsideFrame`` (a 50 ms control period of 10 ms samples) and waits for the
``ChokeCommand`` answering its newest sample; the estimator answers each frame with a
``BottomholeEstimateFrame`` of its samples, the controller each estimate frame with a
command. One frame in and one out per node and control period, nothing else: no model, no
checks, no /clock, no status, no truth, no observers, no parameters beyond rclpy's own. Each
node runs the rig's main (:func:`mpd_common.ros.main.run`: EventsExecutor, spin_once), so
what the rig costs beyond this is its own per-period work and events. The plant waits for its
match, logs the rig plant's "starting time" line, runs ``--periods`` control periods
(re-sending a frame unanswered for 0.5 s wall), logs its "duration ... reached" line and
writes one JSON object: periods, wall s from the first frame to the last command, the
real-time factor (sim s per wall s), the loop latency (frame written to command taken, wall
ms) p50 and p99. The estimator and the controller run until SIGTERM. Benchmark use only
(bench_lockstep.py).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mpd_common.ros import topics
from mpd_common.ros.main import NodeExit, run
from mpd_common.ros.time import to_time_msg
from mpd_interfaces.msg import BottomholeEstimateFrame, ChokeCommand, TopsideFrame
from rclpy.node import Node

DT = 0.01  # s sim, sample period
SAMPLES = 5  # samples per control period (50 ms)
RESEND = 0.5  # s wall: an unanswered frame is re-sent
_ESTIMATES = ("p_bit_est", "q_bit_est", "zeta_est", "q_bit_hat", "zeta_hat", "p_pump_err",
              "q_bit_residual", "p_bit_correction", "telemetry_age")


class Estimator(Node):
    """Answers every top-side frame with an estimate frame of its samples."""

    def __init__(self) -> None:
        super().__init__("estimator")
        self.pub = self.create_publisher(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                         topics.ESTIMATE.qos)
        self.create_subscription(TopsideFrame, topics.TOPSIDE.name, self._on_topside,
                                 topics.TOPSIDE.qos)

    def _on_topside(self, m: TopsideFrame) -> None:
        out = BottomholeEstimateFrame(header=m.header, step=m.step, t=m.t, p_choke=m.p_choke)
        for name in _ESTIMATES:
            setattr(out, name, m.p_pump)
        out.valid = [True] * len(m.step)
        self.pub.publish(out)


class Controller(Node):
    """Answers every estimate frame with a command for its newest sample."""

    def __init__(self) -> None:
        super().__init__("controller")
        self.pub = self.create_publisher(ChokeCommand, topics.COMMAND.name, topics.COMMAND.qos)
        self.create_subscription(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                 self._on_estimate, topics.ESTIMATE.live_qos)

    def _on_estimate(self, m: BottomholeEstimateFrame) -> None:
        if not m.step:
            return
        self.pub.publish(ChokeCommand(header=m.header, step=m.step[-1], u_c=0.5, law="bare",
                                      next_stamp=to_time_msg(m.t[-1] + SAMPLES * DT)))


class Plant(Node):
    """Publishes a frame per control period and waits for its command."""

    def __init__(self, periods: int, out: Path | None) -> None:
        super().__init__("plant")
        self.periods = periods
        self.out = out
        self.pub = self.create_publisher(TopsideFrame, topics.TOPSIDE.name, topics.TOPSIDE.qos)
        self.sub = self.create_subscription(ChokeCommand, topics.COMMAND.name, self._on_command,
                                            topics.COMMAND.live_qos)
        self.k = 0  # the control period whose frame is out
        self.answered = -1  # the newest period answered
        self.latency: list[float] = []  # s wall, frame written to command taken
        self._sent = self._start = 0.0
        self._matched_at: float | None = None

    def _frame(self, k: int) -> TopsideFrame:
        steps = list(range(k * SAMPLES + 1, (k + 1) * SAMPLES + 1))
        t = [s * DT for s in steps]
        values = [1.0] * SAMPLES
        return TopsideFrame(dt=DT, step=steps, t=t, p_pump=values, p_choke=values, q_pump=values,
                            q_choke=values, q_back=values, z_c=values, u_c_held=values,
                            telemetry_count=[0] * SAMPLES)

    def _publish(self) -> None:
        m = self._frame(self.k)
        m.header.stamp = to_time_msg(m.t[-1])
        self._sent = time.monotonic()
        self.pub.publish(m)

    def _on_command(self, m: ChokeCommand) -> None:
        if m.step != (self.k + 1) * SAMPLES or self.k <= self.answered:
            return  # an answer to a re-sent frame already answered
        self.latency.append(time.monotonic() - self._sent)
        self.answered = self.k
        self.k += 1
        if self.k < self.periods:
            self._publish()

    def spin_once(self, executor) -> None:
        """Wait for the match (0.5 s settled), then run the loop; NodeExit once done."""
        executor.spin_once(timeout_sec=0.05)
        now = time.monotonic()
        if self._start == 0.0:
            matched = (self.pub.get_subscription_count() >= 1
                       and self.sub.get_publisher_count() >= 1)
            self._matched_at = (self._matched_at or now) if matched else None
            if self._matched_at is not None and now - self._matched_at > 0.5:
                # the rig plant's lines: the speed suite times both loops alike
                self.get_logger().info("all nodes matched: starting time")
                self._start = now
                self._publish()
            return
        if self.answered + 1 >= self.periods:
            self._finish(now)
        elif now - self._sent > RESEND:
            self._publish()

    def _finish(self, now: float) -> None:
        self.get_logger().info(f"duration {self.periods * SAMPLES * DT:g} s reached")
        wall = now - self._start
        lat = sorted(1e3 * x for x in self.latency[1:])  # ms; the first waits for discovery
        result = {"periods": self.periods, "wall": wall,
                  "rtf": self.periods * SAMPLES * DT / wall,
                  "latency_p50_ms": lat[len(lat) // 2],
                  "latency_p99_ms": lat[min(len(lat) - 1, int(0.99 * len(lat)))]}
        if self.out is not None:
            self.out.write_text(json.dumps(result) + "\n", encoding="utf-8")
        print(json.dumps(result), flush=True)
        raise NodeExit(0, "done")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("role", choices=("plant", "estimator", "controller"))
    p.add_argument("--periods", type=int, default=8000, help="control periods (plant)")
    p.add_argument("--out", type=Path, help="the plant's JSON result")
    args, ros_args = p.parse_known_args(argv if argv is not None else sys.argv[1:])
    if args.periods < 10:
        p.error("--periods must be at least 10")
    make = {"plant": lambda: Plant(args.periods, args.out), "estimator": Estimator,
            "controller": Controller}[args.role]
    return run(make, [sys.argv[0], *ros_args])


if __name__ == "__main__":
    sys.exit(main())

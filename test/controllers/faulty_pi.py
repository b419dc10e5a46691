"""The example controller (examples/pi_controller.py) with a fault, for the contract's tests.

Parameters: ``fault`` none | slow (sleep ``delay`` wall seconds before each command) |
late (sleep ``delay`` wall seconds before the first command only) |
garbage (before each command, commands the plant must refuse: NaN, outside [0, 1], a step
ahead of the plant, a stamp that does not match the step) | die (exit with code 3 at the
first command at or after ``fault_at`` sim seconds).
"""
import contextlib
import copy
import importlib.util
import math
import os
import sys
import time
from pathlib import Path

import rclpy

_PATH = Path(__file__).resolve().parents[2] / "examples" / "pi_controller.py"
_SPEC = importlib.util.spec_from_file_location("pi_controller", _PATH)
example = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(example)


class FaultyPublisher:
    """Stands in for the example's command publisher and injects the fault."""

    def __init__(self, node: "FaultyPI", real) -> None:
        self.node, self.real = node, real
        self.started = False

    def publish(self, msg) -> None:
        fault = self.node.fault
        if fault == "slow" or (fault == "late" and not self.started):
            time.sleep(self.node.delay)
        self.started = True
        if fault == "garbage":
            for change in ({"u_c": math.nan}, {"u_c": 1.5}, {"u_c": -0.1},
                           {"step": msg.step + 1000}, {"step": max(msg.step, 1) - 1}):
                bad = copy.deepcopy(msg)
                for name, value in change.items():
                    setattr(bad, name, value)
                self.real.publish(bad)
        elif fault == "die":
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            if t >= self.node.fault_at:
                os._exit(3)
        self.real.publish(msg)


class FaultyPI(example.PIController):
    def __init__(self) -> None:
        super().__init__()
        self.fault = self.declare_parameter("fault", "none").value
        self.delay = self.declare_parameter("delay", 0.0).value  # wall s
        self.fault_at = self.declare_parameter("fault_at", 0.0).value  # sim s
        self.pub = FaultyPublisher(self, self.pub)


def main() -> None:
    rclpy.init(args=sys.argv)
    with contextlib.suppress(KeyboardInterrupt, example.ExternalShutdownException):
        rclpy.spin(FaultyPI())
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()

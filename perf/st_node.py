"""Run a rig node with rclpy's SingleThreadedExecutor instead of the EventsExecutor.

``python st_node.py plant|estimator|controller --ros-args ...``. Benchmark use only: it
replaces the executor class that :func:`mpd_common.ros.main.run` instantiates, without
touching src/. Everything else (node code, parameters, shutdown) is the installed node's.
"""

from __future__ import annotations

import importlib
import sys

import mpd_common.ros.main as ros_main
from rclpy.executors import SingleThreadedExecutor

_MODULES = {"plant": "mpd_plant_sim.node", "estimator": "mpd_estimator.node",
            "controller": "mpd_l1_controller.node"}


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] not in _MODULES:
        print(f"usage: st_node.py {{{','.join(_MODULES)}}} [--ros-args ...]", file=sys.stderr)
        return 2
    module = importlib.import_module(_MODULES[sys.argv[1]])
    ros_main.EventsExecutor = SingleThreadedExecutor  # run() looks the name up at call time
    sys.argv = [f"{sys.argv[1]}_node", *sys.argv[2:]]
    return module.main()


if __name__ == "__main__":
    sys.exit(main())

"""The common main of the rig's nodes: init, spin, clean shutdown on SIGINT/SIGTERM.

rclpy turns SIGINT and SIGTERM into ExternalShutdownException raised from spin_once. The
EventsExecutor of this rclpy build only dispatches through spin_once, and must be shut down
before rclpy itself or it leaks a shared-memory segment.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


class NodeExit(Exception):  # noqa: N818 (a control-flow signal, not an error)
    """Raised by a node to stop the process with an exit code and a message."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


def run(make_node: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create the node and spin it until shutdown; return the process exit code.

    A node may define ``spin_once(executor)`` (its own loop body, e.g. the plant's steps);
    otherwise the executor is spun with a 0.1 s timeout. ``close()`` is called on the way out.
    """
    rclpy.init(args=args if args is not None else sys.argv)
    executor = EventsExecutor()
    node = None
    code = 0
    try:
        try:
            node = make_node()
        except (ValueError, KeyError, OSError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        executor.add_node(node)
        step = getattr(node, "spin_once", None)
        while rclpy.ok():
            if step is not None:
                step(executor)
            else:
                executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except NodeExit as exc:
        code = exc.code
        if code:
            node.get_logger().error(str(exc))
        else:
            node.get_logger().info(str(exc))
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code

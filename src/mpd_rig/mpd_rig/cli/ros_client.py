"""A short-lived rclpy node for the command-line tools (init, spin until done, clean exit)."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


@contextlib.contextmanager
def client_node(name: str) -> Iterator[tuple[Node, EventsExecutor]]:
    """A node in its own context, on $ROS_DOMAIN_ID, with an executor; torn down after."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0")))
    node = rclpy.create_node(f"{name}_{os.getpid()}", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def wait(executor: EventsExecutor, future, timeout: float, what: str):
    """Spin until the future is done; raise TimeoutError naming what did not answer."""
    executor.spin_until_future_complete(future, timeout_sec=timeout)
    if not future.done():
        raise TimeoutError(f"no answer from {what} within {timeout} s")
    return future.result()

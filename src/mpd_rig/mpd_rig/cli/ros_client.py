"""A short-lived rclpy node for the command-line tools (init, spin until done, clean exit)."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future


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


def ask(executor: EventsExecutor, send: Callable[[], Future], timeout: float, what: str,
        resend: float = 2.0):
    """The answer to an idempotent service request, sent again while none has come.

    A service is "available" once its request reader has matched the client, but Fast DDS
    drops the response when the client's response reader has not matched within 100 ms
    (ros2/rmw_fastrtps#390, #467), which a loaded machine exceeds: the request is then lost
    for good. So ``send()`` is called again every ``resend`` seconds (doubling) until one of
    the requests is answered or ``timeout`` seconds have passed; raises TimeoutError then.
    """
    now = time.monotonic()
    deadline, next_send, interval = now + timeout, now + resend, resend
    futures = [send()]
    while True:
        for future in futures:
            if future.done():
                return future.result()
        now = time.monotonic()
        if now >= deadline:
            raise TimeoutError(f"no answer from {what} within {timeout} s")
        if now >= next_send:
            futures.append(send())
            interval *= 2.0
            next_send = now + interval
        executor.spin_once(timeout_sec=min(0.05, deadline - now))

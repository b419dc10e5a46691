"""A short-lived rclpy node for the command-line tools (init, spin until done, clean exit)."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator, Sequence

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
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
    """The answer to a read-only service request (get, list, describe parameters), sent
    again while none has come.

    A service is "available" once its request reader has matched the client, but Fast DDS
    drops the response when the client's response reader has not matched within 100 ms
    (ros2/rmw_fastrtps#390, #467), which a loaded machine exceeds: the request is then lost
    for good. So ``send()`` is called again every ``resend`` seconds (doubling) until one of
    the requests is answered or ``timeout`` seconds have passed; raises TimeoutError then.
    Never for a request that changes something: a lost response may be of a request that was
    carried out (see :func:`set_parameters`).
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


def set_parameters(executor: EventsExecutor, client: AsyncParameterClient,
                   parameters: Sequence[Parameter], timeout: float, what: str):
    """Set parameters with one request, once an empty set (:func:`ask`) has shown that this
    client's responses of the set service arrive; the service's SetParametersResult list.

    Each parameter service has a response path of its own, so an answered get proves nothing
    of the set's: the probe is a set of no parameters, which the service answers with no
    result and without calling any callback or publishing a parameter event, so it may be
    sent again. The set itself is not idempotent here (a trigger such as the estimator's
    ``reset``, a one-shot ``pause_at``, the applied-change record of each set), so it is
    never sent twice. TimeoutError if no answer within ``timeout`` s in all.
    """
    deadline = time.monotonic() + timeout
    ask(executor, lambda: client.set_parameters([]), timeout, what)
    future = client.set_parameters(list(parameters))
    executor.spin_until_future_complete(future, timeout_sec=max(0.0, deadline - time.monotonic()))
    if not future.done():
        raise TimeoutError(f"no answer from {what} within {timeout} s")
    return future.result().results

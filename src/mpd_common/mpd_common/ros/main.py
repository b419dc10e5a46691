"""The common main of the rig's processes: init, spin, clean shutdown on SIGINT/SIGTERM.

rclpy's own signal handlers would shut the context down at once, so a node could no longer
publish its last words (the plant's end-of-run status, a recorder's final flush). Here SIGINT
and SIGTERM only set a flag (raising from the handler would surface inside the executor's C++
callbacks); the loop checks it after every spin_once, long waits check
:func:`shutdown_requested`, the node's ``close()`` runs with the context still valid, and only
then is rclpy shut down. The
EventsExecutor of this rclpy build only dispatches through spin_once, and must be shut down
before rclpy or it leaks a shared-memory segment.
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


class NodeExit(Exception):  # noqa: N818 (a control-flow signal, not an error)
    """Raised by a node to stop the process with an exit code and a message."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


_signals: list[str] = []


def _on_signal(signum, frame) -> None:
    _signals.append(signal.Signals(signum).name)


def shutdown_requested() -> bool:
    """True once SIGINT or SIGTERM has arrived."""
    return bool(_signals)


def flush(node: Node, timeout: float = 5.0) -> None:
    """Wait until every subscriber has acknowledged what the node published (reliable QoS).

    A process that exits with samples still unacknowledged in its writers' queues takes them
    with it; a lagging monitor or recorder would lose the end of the run. ``timeout`` (s,
    wall) bounds the whole wait, not each writer's: a subscriber that died without leaving
    discovery acknowledges nothing, and the node must still exit promptly.
    """
    end = time.monotonic() + timeout
    late = []
    for publisher in list(node.publishers):
        left = max(0.0, end - time.monotonic())
        if not publisher.wait_for_all_acked(Duration(seconds=left)):
            late.append(publisher.topic_name)
    if late:
        node.get_logger().warning(f"subscribers did not acknowledge everything within "
                                  f"{timeout} s on {', '.join(late)}")


def run(make_node: Callable[[], Node | Sequence[Node]], args: list[str] | None = None) -> int:
    """Create the node (or several, one process hosting them all, as a component container
    does) and spin them until shutdown; return the process exit code.

    The first node may define ``spin_once(executor)`` (its own loop body, e.g. the plant's
    steps, spinning every node of the process); otherwise the executor is spun with a 0.1 s
    timeout. On the way out each node's ``drain(executor)`` (if defined) may still take what
    is queued, then each ``close()`` runs while the nodes can still publish.
    """
    rclpy.init(args=args if args is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    executor = EventsExecutor()
    nodes: list[Node] = []
    code = 0
    try:
        try:
            made = make_node()
            nodes = [made] if isinstance(made, Node) else list(made)
        except (ValueError, KeyError, OSError, ParameterException) as exc:
            print(f"error: cannot start node: {exc}", file=sys.stderr)
            return 2
        if not nodes:
            raise ValueError("make_node made no node")
        for node in nodes:
            executor.add_node(node)
        step = getattr(nodes[0], "spin_once", None)
        while rclpy.ok() and not _signals:
            if step is not None:
                step(executor)
            else:
                executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    except NodeExit as exc:
        code = exc.code
        if code:
            nodes[0].get_logger().error(str(exc))
        else:
            nodes[0].get_logger().info(str(exc))
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        try:
            _for_each(nodes, lambda node: getattr(node, "drain", lambda _: None)(executor))
            # the last made first, as destructors run: each closes even if another fails
            _for_each(nodes[::-1], _close)
        finally:
            executor.shutdown()
            for node in nodes:
                node.destroy_node()
            rclpy.try_shutdown()
    return code


def _close(node: Node) -> None:
    close = getattr(node, "close", None)
    if close is not None:
        close()
    flush(node)


def _for_each(nodes: Sequence[Node], action: Callable[[Node], None]) -> None:
    """``action`` on every node; the first exception is raised once all have had their turn."""
    failure: BaseException | None = None
    for node in nodes:
        try:
            action(node)
        except Exception as exc:  # noqa: BLE001 (re-raised below)
            failure = failure or exc
    if failure is not None:
        raise failure

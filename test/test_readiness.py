"""The observers' start-up gate waits for the publishers of its own rig, also under a
namespace (two rigs in one domain, README "Two rigs")."""

import time

import pytest
import rclpy
from mpd_common.ros import topics
from mpd_rig.msgdefs import message_class
from mpd_rig.readiness import TopsideGate
from mpd_rig.rig_plan import namespace_args
from rclpy.experimental import EventsExecutor

#: what an observer subscribes to before the top-side stream (the gate's default awaits them)
AWAITED = (topics.TRUTH, topics.ESTIMATE, topics.COMMAND, topics.CONTROLLER_STATE,
           topics.RIG_STATUS, topics.CLOCK)


@pytest.fixture
def graph(domain_id):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = EventsExecutor(context=context)
    nodes = []

    def node(name: str, namespace: str):
        made = rclpy.create_node(name, context=context,
                                 cli_args=["--ros-args", *namespace_args(namespace)])
        executor.add_node(made)
        nodes.append(made)
        return made

    yield node, executor
    executor.shutdown()
    for made in nodes:
        made.destroy_node()
    rclpy.try_shutdown(context=context)


def spin(executor, seconds: float, until=lambda: False) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until():
        executor.spin_once(timeout_sec=0.05)


@pytest.mark.parametrize("namespace", ["", "rig2"])
def test_the_gate_opens_only_once_its_rigs_publishers_are_matched(graph, namespace):
    node, executor = graph
    observer = node("observer", namespace)
    subs = {}
    for spec in AWAITED:
        sub = observer.create_subscription(message_class(spec.type_name), spec.name,
                                           lambda m: None, spec.qos)
        subs[sub.topic_name] = sub
    opened = []
    TopsideGate(observer, subs, lambda: opened.append(time.monotonic()))
    # the other rig's publishers (no namespace, or another one) do not open it
    other = node("other_rig", "rig3")
    for spec in AWAITED:
        other.create_publisher(message_class(spec.type_name), spec.name, spec.qos)
    spin(executor, 3.0)
    assert not opened, "the gate opened without its rig's publishers"
    rig = node("rig", namespace)
    for spec in AWAITED:
        rig.create_publisher(message_class(spec.type_name), spec.name, spec.qos)
    spin(executor, 20.0, until=lambda: bool(opened))
    assert opened, "the gate did not open once its rig's publishers were matched"

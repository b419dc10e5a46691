"""The observers' start-up gate waits for the publishers of its own rig, also under a
namespace (two rigs in one domain, docs/architecture.md, "Namespaces")."""

import time

import pytest
import rclpy
from mpd_common.ros import topics
from mpd_interfaces.msg import BottomholeEstimateFrame, ChokeCommand, RigStatus
from mpd_rig.bags.msgdefs import message_class
from mpd_rig.observers.readiness import TopsideGate
from mpd_rig.processes.rig_plan import namespace_args
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy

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


def _gated_observer(node, executor, msg_type, topic: topics.Topic):
    """An observer whose gate subscribes to ``topic`` as offered, once the gate has opened:
    (the messages it got, the profile it subscribed with)."""
    observer = node("observer", "")
    got, made = [], []

    def subscribe(profile):
        made.append(profile)
        return observer.create_subscription(msg_type, topic.name, got.append, profile)

    opened = []
    TopsideGate(observer, {}, lambda: opened.append(True), awaited=(topic.name,),
                as_offered={observer.resolve_topic_name(topic.name): subscribe})
    spin(executor, 20.0, until=lambda: bool(opened))
    assert opened and len(made) == 1
    return got, made[0]


@pytest.mark.parametrize("history", [True, False])
def test_the_controllers_streams_are_taken_with_the_durability_offered(graph, history):
    """Our controller's command keeps a history, so an observer whose reader its writer
    matches late still gets the first commands; a controller of your own that publishes
    volatile is still matched (a transient-local reader would not be)."""
    node, executor = graph
    controller = node("controller", "")
    qos = topics.COMMAND.qos if history else topics.COMMAND.live_qos
    pub = controller.create_publisher(ChokeCommand, topics.COMMAND.name, qos)
    pub.publish(ChokeCommand(step=1, u_c=0.25))  # before any observer exists
    got, profile = _gated_observer(node, executor, ChokeCommand, topics.COMMAND)
    expected = DurabilityPolicy.TRANSIENT_LOCAL if history else DurabilityPolicy.VOLATILE
    assert profile.durability == expected
    pub.publish(ChokeCommand(step=2, u_c=0.5))
    spin(executor, 5.0, until=lambda: len(got) >= (2 if history else 1))
    assert [m.step for m in got] == ([1, 2] if history else [2])


@pytest.mark.parametrize("step", [0, 500])
def test_an_observer_takes_the_estimate_history_only_before_time_starts(graph, step):
    """The estimator's frames keep a history for an observer its writer matches late; an
    observer joining a running rig (the status says step 500) takes them volatile instead,
    or it would get up to 100 s of old frames without their top side."""
    node, executor = graph
    estimator, plant = node("estimator", ""), node("plant", "")
    pub = estimator.create_publisher(BottomholeEstimateFrame, topics.ESTIMATE.name,
                                     topics.ESTIMATE.qos)
    status = plant.create_publisher(RigStatus, topics.RIG_STATUS.name, topics.RIG_STATUS.qos)
    pub.publish(BottomholeEstimateFrame(step=[step]))  # before any observer exists
    status.publish(RigStatus(step=step, running=step > 0))
    got, profile = _gated_observer(node, executor, BottomholeEstimateFrame, topics.ESTIMATE)
    fresh = step == 0
    assert profile.durability == (DurabilityPolicy.TRANSIENT_LOCAL if fresh
                                  else DurabilityPolicy.VOLATILE)
    pub.publish(BottomholeEstimateFrame(step=[step + 5]))
    spin(executor, 5.0, until=lambda: len(got) >= (2 if fresh else 1))
    assert [list(m.step) for m in got] == ([[step], [step + 5]] if fresh else [[step + 5]])

"""What every rig node does to put a runtime behind its ROS parameters.

Declare the runtime's parameters and the node's own, apply the scenario file's section of
this node (initial values, then its events into the runtime's schedule), and connect the
parameter services, the applied-changes topic and the event topic to the runtime.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..parameters import ParamSpec
from ..runtime import RuntimeBase
from ..scenario import node_section
from .changes import ChangeReporter
from .events import EventListener
from .parameters import RuntimeBridge, as_parameters, declare
from .time import require_sim_time


def refuse_renamed(node: Node, renamed: Mapping[str, str]) -> None:
    """Raise ValueError if a parameter file or ``-p`` sets a parameter that was replaced
    (rclpy would otherwise ignore it silently)."""
    for name, why in renamed.items():
        param = node.declare_parameter(name, None,
                                       ParameterDescriptor(dynamic_typing=True))
        was_set = param.type_ != Parameter.Type.NOT_SET
        node.undeclare_parameter(name)
        if was_set:
            raise ValueError(f"parameter {name!r} no longer exists: {why}")


def attach_runtime(node: Node, name: str, specs: Mapping[str, ParamSpec],
                   node_specs: Mapping[str, ParamSpec],
                   make_runtime: Callable[[dict], RuntimeBase]
                   ) -> tuple[dict[str, object], RuntimeBase, RuntimeBridge]:
    """Return (the node's own parameter values, the runtime, its bridge).

    ``node_specs`` must contain ``scenario_file``. Events addressed to unknown nodes are
    refused by the plant (the node named "plant").
    """
    require_sim_time(node)
    values = declare(node, specs.values())
    cfg = declare(node, node_specs.values())
    events = []
    if cfg["scenario_file"]:
        initial, events = node_section(cfg["scenario_file"], name, specs)
        node.set_parameters(as_parameters(initial))
        values.update(initial)
    runtime = make_runtime(values)
    refuse_renamed(node, runtime.params.renamed)
    for e in events:
        runtime.schedule.add(e.t, name, e.parameter, e.value, e.ramp_time, "scenario")
    bridge = RuntimeBridge(node, runtime, ChangeReporter(node))
    EventListener(node, bridge, check_nodes=name == "plant")
    return cfg, runtime, bridge

"""What every rig node does to put a runtime behind its ROS parameters.

Read the well file (``well_file``) for the defaults of the well-owned parameters, declare the
runtime's parameters and the node's own, report every well value overridden, apply the
scenario file's section of this node (initial values, then its events into the runtime's
schedule), and connect the parameter services, the applied-changes topic and the event topic
to the runtime.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..parameters import ParamSpec
from ..runtime import RuntimeBase
from ..scenario import node_section
from ..well import WELL_FILE_SPEC, default_well_file, load_well, overrides, well_defaults
from .changes import ChangeReporter
from .events import EventListener
from .parameters import RuntimeBridge, as_parameters, declare, descriptor
from .time import require_sim_time


def overridden(node: Node, names: Iterable[str]) -> dict[str, object]:
    """The values a parameter file or ``-p`` gives to the not yet declared ``names``."""
    given = {}
    for name in names:
        param = node.declare_parameter(name, None, ParameterDescriptor(dynamic_typing=True))
        if param.type_ != Parameter.Type.NOT_SET:
            given[name] = param.value
        node.undeclare_parameter(name)
    return given


def refuse_renamed(node: Node, renamed: Mapping[str, str]) -> None:
    """Raise ValueError if a parameter file or ``-p`` sets a parameter that was replaced
    (rclpy would otherwise ignore it silently)."""
    for name in overridden(node, renamed):
        raise ValueError(f"parameter {name!r} no longer exists: {renamed[name]}")


def _well_specs(node: Node, specs: Mapping[str, ParamSpec], well: Mapping[str, str]
                ) -> tuple[dict[str, ParamSpec], dict[str, object]]:
    """The specs with the well file's values as defaults, and those values (WellError if the
    file is not a well). The ``well_file`` parameter holds the path read: the installed
    default's when none (or '') is given."""
    name = WELL_FILE_SPEC.name
    path = str(overridden(node, [name]).get(name) or default_well_file())
    node.declare_parameter(name, path, descriptor(WELL_FILE_SPEC), ignore_override=True)
    defaults = well_defaults(load_well(path), well, specs, path)
    node.get_logger().info(f"well file {path}: defaults of {len(defaults)} parameters")
    return {n: replace(s, default=defaults.get(n, s.default)) for n, s in specs.items()}, defaults


def _report_overrides(node: Node, values: Mapping[str, object],
                      defaults: Mapping[str, object], source: str) -> None:
    for param, (value, well) in overrides(values, defaults).items():
        node.get_logger().info(f"{param} = {value} ({source}) overrides the well file's {well}")


#: ``start(node, given, initial)`` of :func:`attach_runtime`: from the values a parameter file
#: or -p gives and the scenario's initial ones, the start defaults of some parameters and the
#: scenario's initial values to apply
StartValues = Callable[[Node, dict[str, object], dict[str, object]],
                       tuple[dict[str, object], dict[str, object]]]


def attach_runtime(node: Node, name: str, specs: Mapping[str, ParamSpec],
                   node_specs: Mapping[str, ParamSpec],
                   make_runtime: Callable[[dict], RuntimeBase],
                   well: Mapping[str, str], start: StartValues | None = None
                   ) -> tuple[dict[str, object], RuntimeBase, RuntimeBridge]:
    """Return (the node's own parameter values, the runtime, its bridge).

    ``well`` maps the parameters whose defaults come from the well file to its entries.
    ``node_specs`` must contain ``scenario_file``. The plant (the node named "plant") takes
    the event topic and relays it to the others (:class:`~.events.EventListener`).
    ``start``, if given, sets defaults from what the parameter file, ``-p`` and the scenario
    give (the controller's named design).
    """
    require_sim_time(node)
    specs, defaults = _well_specs(node, specs, well)
    cfg = declare(node, node_specs.values())
    initial, events = (node_section(cfg["scenario_file"], name, specs) if cfg["scenario_file"]
                       else ({}, []))
    if start is not None:
        chosen, initial = start(node, overridden(node, specs), initial)
        specs = {n: replace(s, default=chosen.get(n, s.default)) for n, s in specs.items()}
    values = declare(node, specs.values())
    _report_overrides(node, values, defaults, "parameter file or -p")
    if initial:
        node.set_parameters(as_parameters(initial))
        _report_overrides(node, initial, defaults, "scenario")
        values.update(initial)
    runtime = make_runtime(values)
    refuse_renamed(node, runtime.params.renamed)
    for e in events:
        runtime.schedule.add(e.t, name, e.parameter, e.value, e.ramp_time, "scenario")
    bridge = RuntimeBridge(node, runtime, ChangeReporter(node))
    EventListener(node, bridge, relay=name == "plant")
    return cfg, runtime, bridge

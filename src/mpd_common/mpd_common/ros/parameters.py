"""ROS parameters from :class:`mpd_common.parameters.ParamSpec`, bridged to a runtime core.

Every spec becomes a declared parameter with a descriptor (type, description with unit,
range, read-only). Changes through the parameter services (``ros2 param set``) are validated
in the on-set callback by applying them to a copy of the runtime, so a refusal carries the
core's own reason and changes nothing; accepted changes are applied in the post-set callback.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable, Mapping

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..changes import AppliedChange
from ..parameters import ParamSpec

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of a spec (ranges enforced by rclpy before any callback)."""
    d = ParameterDescriptor(name=spec.name, type=_TYPES[spec.type],
                            description=spec.describe(), read_only=spec.read_only)
    if spec.type is float and spec.min is not None and spec.max is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.min),
                                                     to_value=float(spec.max), step=0.0)]
    elif spec.type is int and spec.min is not None and spec.max is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.min), to_value=int(spec.max),
                                        step=1)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    return d


def declare(node: Node, specs: Iterable[ParamSpec]) -> dict[str, object]:
    """Declare every spec on the node; return the values (parameter-file overrides applied)."""
    values = {}
    for spec in specs:
        param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        values[spec.name] = param.value
    return values


def as_parameters(values: Mapping[str, object]) -> list[Parameter]:
    """rclpy Parameters from a name -> value mapping."""
    return [Parameter(name, value=value) for name, value in values.items()]


class RuntimeBridge:
    """Routes parameter-service changes of the runtime's specs into the runtime.

    ``apply(runtime, name, value)`` must return an AppliedChange or raise ValueError/KeyError;
    it is first called on a deep copy (validation), then on the runtime itself.
    ``extra`` names parameters the node handles itself (they are accepted here unchecked).
    """

    def __init__(self, node: Node, runtime: object,
                 apply: Callable[[object, str, object], AppliedChange],
                 on_applied: Callable[[AppliedChange], None],
                 specs: Mapping[str, ParamSpec]) -> None:
        self.node = node
        self.runtime = runtime
        self._apply = apply
        self._on_applied = on_applied
        self._specs = specs
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._applied)

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        mine = [p for p in params if p.name in self._specs]
        if not mine:
            return SetParametersResult(successful=True)
        trial = copy.deepcopy(self.runtime)
        for p in mine:
            try:
                self._apply(trial, p.name, p.value)
            except (KeyError, ValueError) as exc:
                reason = f"{p.name} = {p.value!r} refused: {exc}"
                self.node.get_logger().warning(reason)
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _applied(self, params: list[Parameter]) -> None:
        for p in params:
            if p.name in self._specs:
                self._on_applied(self._apply(self.runtime, p.name, p.value))

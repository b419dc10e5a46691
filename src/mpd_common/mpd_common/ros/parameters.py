"""ROS parameters from :class:`mpd_common.parameters.ParamSpec`, bridged to a runtime core.

Every spec becomes a declared parameter with a descriptor (type, description with unit,
range, read-only), and :class:`RuntimeBridge` keeps the declared parameters and the runtime's
values the same whichever way a change comes in.
"""

from __future__ import annotations

import copy
import difflib
from collections.abc import Callable, Iterable, Mapping

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..changes import AppliedChange, exception_reason
from ..parameters import ParamSpec
from ..runtime import RuntimeBase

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


class UndeclaredParameterError(ParameterNotDeclaredException):
    """A set of a name the node never declared, refused with the name and the nearest
    declared ones (rclpy's own refusal, "Invalid access to undeclared parameter(s): []",
    names none). The parameter services answer it with this text, as they answer rclpy's."""

    def __init__(self, text: str) -> None:
        Exception.__init__(self, text)


def undeclared_reason(node: Node, name: str) -> str:
    """Why a set of the undeclared parameter ``name`` is refused."""
    near = difflib.get_close_matches(name, list(node.get_parameters_by_prefix("")), n=3)
    hint = f"; did you mean {' or '.join(near)}?" if near else ""
    fqn = node.get_fully_qualified_name()
    return f"parameter {name!r} is not declared by {fqn}{hint} (ros2 param list {fqn})"


def as_parameters(values: Mapping[str, object]) -> list[Parameter]:
    """rclpy Parameters from a name -> value mapping."""
    return [Parameter(name, value=value) for name, value in values.items()]


class RuntimeBridge:
    """Keeps a runtime and the node's ROS parameters one and the same.

    * ``ros2 param set`` (parameter services): the on-set callback validates the change on a
      copy of the runtime, so a refusal carries the core's reason and changes nothing; the
      post-set callback applies it to the runtime.
    * Changes applied inside the runtime (scheduled events, scenario events): :meth:`record`
      publishes them and queues the ROS parameter update, which :meth:`flush` performs outside
      any parameter callback (the node calls it after each sample).
    * The event topic: :meth:`receive_event` checks an event against the runtime now and
      schedules it; a refused event is reported with its reason.
    """

    def __init__(self, node: Node, runtime: RuntimeBase,
                 report: Callable[[AppliedChange], None]) -> None:
        self.node = node
        self.runtime = runtime
        self.report = report
        self._pending: dict[str, object] = {}
        self._syncing = False
        node.add_pre_set_parameters_callback(self._descriptor_refusals)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._applied)

    def _descriptor_refusals(self, params: list[Parameter]) -> list[Parameter]:
        """Report the sets rclpy itself refuses before any on-set callback runs (read-only,
        wrong type, out of the descriptor's range), with rclpy's own reason, the one the
        caller gets; the list goes on unchanged. A name never declared is refused here,
        with :class:`UndeclaredParameterError`'s reason, reported and answered alike."""
        if self._syncing:
            return params
        undeclared = []
        for p in params:
            if not self.node.has_parameter(p.name):
                old, reason = None, undeclared_reason(self.node, p.name)
                undeclared.append(reason)
            else:
                old = self.node.get_parameter(p.name).value
                # what rclpy checks next (rclpy.node.Node._apply_descriptor, rclpy 9.1.2)
                result = self.node._apply_descriptor(p, copy.copy(
                    self.node.describe_parameter(p.name)))
                reason = "" if result.successful else result.reason
            if reason:
                self.report(AppliedChange.refused(self.runtime.t, self.runtime.node, p.name,
                                                  old, reason, source="parameter"))
        if undeclared:  # what rclpy raises next, with a reason that names the parameter
            raise UndeclaredParameterError("; ".join(undeclared))
        return params

    def _mine(self, params: list[Parameter]) -> list[Parameter]:
        return [p for p in params if p.name in self.runtime.params.specs]

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        mine = self._mine(params)
        if self._syncing or not mine:
            return SetParametersResult(successful=True)
        trial = copy.deepcopy(self.runtime)
        for p in mine:
            try:
                trial.set_parameter(p.name, p.value, source="parameter")
            except (KeyError, ValueError) as exc:
                reason = f"{p.name} = {p.value!r} refused: {exception_reason(exc)}"
                self.report(AppliedChange.refused(
                    self.runtime.t, self.runtime.node, p.name,
                    self.runtime.params.values.get(p.name), reason, source="parameter"))
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _applied(self, params: list[Parameter]) -> None:
        if self._syncing:
            return
        for p in self._mine(params):
            change = self.runtime.set_parameter(p.name, p.value, source="parameter")
            self.report(change)
            if self.runtime.params[p.name] != p.value:  # e.g. a trigger that reads false again
                self._pending[p.name] = self.runtime.params[p.name]

    def record(self, changes: Iterable[AppliedChange]) -> None:
        """Report changes applied inside the runtime and queue their ROS parameter update."""
        for change in changes:
            self.report(change)
            if change.accepted and change.parameter in self.runtime.params.specs:
                value = change.new if change.ramp_time > 0.0 else \
                    self.runtime.params[change.parameter]
                self._pending[change.parameter] = value

    def flush(self) -> None:
        """Bring the ROS parameters up to date with the runtime (outside callbacks)."""
        if not self._pending:
            return
        pending, self._pending = self._pending, {}
        self._syncing = True
        try:
            self.node.set_parameters(as_parameters(pending))
        finally:
            self._syncing = False

    def receive_event(self, t_apply: float | None, name: str, value: object,
                      ramp_time: float, source: str = "event") -> bool:
        """Check and schedule an event for this node; report and return False if refused."""
        try:
            event = self.runtime.schedule_change(t_apply, name, value, ramp_time, source)
        except (KeyError, ValueError) as exc:
            self.report(AppliedChange.refused(
                self.runtime.t, self.runtime.node, name, self.runtime.params.values.get(name),
                exception_reason(exc), ramp_time, source))
            return False
        self.node.get_logger().info(
            f"scheduled {name} = {event.value!r} at t={event.t:.3f}s"
            + (f" over {ramp_time:g} s" if ramp_time > 0.0 else "") + f" ({source})")
        return True

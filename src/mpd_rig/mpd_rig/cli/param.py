"""``mpd-param``: get, set, list and describe node parameters, as ``ros2 param`` does.

It calls the nodes' standard parameter services (rcl_interfaces), exactly what ``ros2 param``
calls on a full ROS 2 install. Values are YAML scalars; a whole number given for a
floating-point parameter is sent as a float (``ros2 param set`` would send an integer and be
refused). Exit status: 0 done, 1 refused or not found, 2 bad arguments or no answer.
"""

from __future__ import annotations

import argparse
import sys

import yaml
from mpd_common import yamlio
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from .ros_client import ask, client_node, set_parameters

_TYPE_NAMES = {ParameterType.PARAMETER_BOOL: "boolean", ParameterType.PARAMETER_INTEGER: "integer",
               ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
               ParameterType.PARAMETER_NOT_SET: "not set"}


def _describe(d) -> str:
    lines = [f"Parameter name: {d.name}", f"  Type: {_TYPE_NAMES.get(d.type, d.type)}",
             f"  Description: {d.description}"]
    if d.read_only:
        lines.append("  Read only: true")
    for r in d.floating_point_range:
        lines.append(f"  Range: [{r.from_value}, {r.to_value}]")
    for r in d.integer_range:
        lines.append(f"  Range: [{r.from_value}, {r.to_value}]")
    if d.additional_constraints:
        lines.append(f"  Constraints: {d.additional_constraints}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-param", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (10)")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="parameter names of a node").add_argument("node")
    for name in ("get", "describe"):
        p = sub.add_parser(name, help=f"{name} a parameter")
        p.add_argument("node")
        p.add_argument("name")
    p = sub.add_parser("set", help="set a parameter")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("value", help="YAML scalar, e.g. 0.004, true, gradient")
    args = parser.parse_args(argv)
    node_name = args.node.lstrip("/")
    try:
        with client_node("mpd_param") as (node, executor):
            client = AsyncParameterClient(node, node_name)
            if not client.wait_for_services(timeout_sec=args.timeout):
                print(f"mpd-param: node /{node_name} not found", file=sys.stderr)
                return 2
            if args.command == "list":
                result = ask(executor, client.list_parameters, args.timeout, node_name)
                print("\n".join(f"  {n}" for n in sorted(result.result.names)))
                return 0
            described = ask(executor, lambda: client.describe_parameters([args.name]),
                            args.timeout, node_name).descriptors
            if not described or described[0].type == ParameterType.PARAMETER_NOT_SET:
                print(f"mpd-param: /{node_name} has no parameter {args.name!r}", file=sys.stderr)
                return 1
            d = described[0]
            if args.command == "describe":
                print(_describe(d))
                return 0
            if args.command == "get":
                (value,) = ask(executor, lambda: client.get_parameters([args.name]),
                               args.timeout, node_name).values
                print(f"{_TYPE_NAMES.get(value.type, '?').capitalize()} value is: "
                      f"{parameter_value_to_python(value)}")
                return 0
            value = yamlio.load(args.value)
            if d.type == ParameterType.PARAMETER_DOUBLE and isinstance(value, int) \
                    and not isinstance(value, bool):
                value = float(value)
            (result,) = set_parameters(executor, client, [Parameter(args.name, value=value)],
                                       args.timeout, node_name)
            if result.successful:
                print("Set parameter successful")
                return 0
            print(f"Setting parameter failed: {result.reason}", file=sys.stderr)
            return 1
    except (TimeoutError, yaml.YAMLError, TypeError) as exc:
        print(f"mpd-param: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

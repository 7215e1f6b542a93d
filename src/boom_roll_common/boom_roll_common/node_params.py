"""Declaring a node's `ParamSpec` table on a ROS node, and refusing what rclpy would ignore.

Every value given on the command line or in a params file is checked against its spec before
rclpy sees it, so the refusal says what rclpy's exception does not (an integer given for a
double, the range in words). Overrides the node never declares are refused by name: rclpy
(with ``allow_undeclared_parameters`` off) drops them without a word.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from boom_roll_common.param_specs import ParamSpec, ParamSpecError, refuse_unknown

_ROS_TYPES = {bool: ParameterType.PARAMETER_BOOL, float: ParameterType.PARAMETER_DOUBLE,
              int: ParameterType.PARAMETER_INTEGER, str: ParameterType.PARAMETER_STRING}


def descriptor(spec: Any) -> ParameterDescriptor:
    """The ParameterDescriptor of a spec (description with unit, range, choices, read-only);
    any object with ParamSpec's fields will do."""
    unit = f' [{spec.unit}]' if spec.unit else ''
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.type],
                            description=spec.description + unit, read_only=spec.read_only)
    if spec.min is not None and spec.max is not None:
        if spec.type is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.min),
                                                         to_value=float(spec.max), step=0.0)]
        elif spec.type is int:
            d.integer_range = [IntegerRange(from_value=int(spec.min), to_value=int(spec.max), step=1)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def overrides(node: Node) -> dict[str, Any]:
    """Name -> value of what the command line and params files gave this node."""
    return {p.name: p.value for p in getattr(node, '_parameter_overrides', {}).values()}


def declare(node: Node, spec: ParamSpec) -> Any:
    """Declare one spec (once: a re-configure gets the declared value) and return its value.
    ParamSpecError names the parameter, the value given and the rule."""
    if node.has_parameter(spec.name):
        return node.get_parameter(spec.name).value
    given = overrides(node)
    if spec.name in given:
        spec.check(given[spec.name])
    try:
        return node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
    except ParameterException as error:  # rclpy's own checks, should ours have missed a case
        raise ParamSpecError(f'parameter {spec.name!r} invalid: allowed {spec.allowed()} '
                             f'({type(error).__name__})') from None


def declare_table(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Name -> value of every spec of ``specs``, declared (see `declare`)."""
    return {spec.name: declare(node, spec) for spec in specs}


def refuse_undeclared(node: Node, prefixes: Sequence[str] = ('qos_overrides.',)) -> None:
    """ParamSpecError naming an override this node has not declared; call once every
    parameter (and every publisher's QoS override) is declared."""
    declared = sorted(node.list_parameters([], 0).names)
    refuse_unknown(node.get_fully_qualified_name(), overrides(node),
                   [n for n in declared if not n.startswith(tuple(prefixes))], prefixes)

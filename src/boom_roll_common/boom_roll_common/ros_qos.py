"""QoS and frame ids at the ROS edge of the drivers (bridge, controller, IMU adapter).

Live sensor subscriptions are best effort: a best-effort reader matches both reliable and
best-effort writers (`qos_profile_sensor_data` drivers), a reliable reader only the former.
On sim time they are reliable (see LOCKSTEP_SENSOR_SUB_QOS).
Every publisher and subscription takes `qos_overrides.<topic>.<publisher|subscription>.
<history|depth|reliability>` parameters (rclpy's QoSOverridingOptions); an override that
names no entity of the node, or a value rclpy cannot use, is refused naming the parameter.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import InvalidQosOverridesError, QoSOverridingOptions

SENSOR_SUB_QOS = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST,
                            reliability=ReliabilityPolicy.BEST_EFFORT)
# On sim time a lock-step driver (bench, replay) advances /clock once every *reliable* reader
# has acknowledged the period's samples (Publisher.wait_for_all_acked); a best-effort reader
# acknowledges nothing, so a tick could run before its samples arrive. There the readers stay
# reliable; qos_overrides still set either.
LOCKSTEP_SENSOR_SUB_QOS = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST,
                                     reliability=ReliabilityPolicy.RELIABLE)


def sensor_sub_qos(sim_time: bool) -> QoSProfile:
    """The default QoS of a sensor subscription: best effort live, reliable on sim time."""
    return LOCKSTEP_SENSOR_SUB_QOS if sim_time else SENSOR_SUB_QOS
QOS_PREFIX = 'qos_overrides.'
QOS_ALLOWED = ("history: 'keep_last', 'keep_all' or 'system_default'; depth: an integer >= 0; "
               "reliability: 'reliable', 'best_effort' or 'system_default'")
FRAME_ALLOWED = 'a non-empty tf2 frame name of letters, digits, _ - . / not starting with /'
_FRAME = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_\-./]*')


_QOS_FIELDS = ('history', 'depth', 'reliability', 'durability', 'lifespan', 'deadline', 'liveliness',
               'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


class QosOverrideError(ValueError):
    """A qos_overrides.* parameter this node cannot honour."""


# What rclpy raises for a bad override: InvalidQosOverridesError (a policy it rejects), the
# ParameterException family (a wrong type or value at declaration), ValueError (an invalid
# profile), TypeError, RuntimeError (RCLError from rcl).
_OVERRIDE_ERRORS = (InvalidQosOverridesError, ParameterException, ValueError, TypeError, RuntimeError)


def _options() -> QoSOverridingOptions:
    return QoSOverridingOptions.with_default_policies()


def publisher(node: Node, msg_type: Any, topic: str, qos: QoSProfile | int) -> Any:
    """create_publisher with QoS overrides honoured; QosOverrideError names a bad override."""
    try:
        return node.create_publisher(msg_type, topic, _own(qos), qos_overriding_options=_options())
    except _OVERRIDE_ERRORS as error:
        hint = _qos_param_hint(error, node, topic, 'publisher')
        raise QosOverrideError(f'{hint}: {error} (allowed {QOS_ALLOWED})') from None


def subscription(node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None],
                 qos: QoSProfile | int) -> Any:
    """create_subscription with QoS overrides honoured; QosOverrideError names a bad override."""
    try:
        return node.create_subscription(msg_type, topic, callback, _own(qos),
                                        qos_overriding_options=_options())
    except _OVERRIDE_ERRORS as error:
        hint = _qos_param_hint(error, node, topic, 'subscription')
        raise QosOverrideError(f'{hint}: {error} (allowed {QOS_ALLOWED})') from None


def _own(qos: QoSProfile | int) -> QoSProfile | int:
    # rclpy applies the overrides to the profile object it is given: never to a shared one.
    if not isinstance(qos, QoSProfile):
        return qos
    return QoSProfile(**{name: getattr(qos, name) for name in _QOS_FIELDS})


def _qos_param_hint(error: Exception, node: Node, topic: str, kind: str) -> str:
    found = re.search(r"(qos_overrides\.[^\s':]+)", str(error))
    if found:
        return f'parameter {found.group(1)!r}'
    policy = re.search(r'policy `(\w+)`', str(error))
    name = f'qos_overrides.{node.resolve_topic_name(topic)}.{kind}.{policy.group(1) if policy else "*"}'
    return f'parameter {name!r}'


def check_qos_overrides(node: Node, overrides: dict[str, Any]) -> None:
    """Refuse a qos_overrides.* override that matched no publisher/subscription of `node`
    (rclpy would ignore it silently): call after every entity is created."""
    declared = {name for name in node.list_parameters([], 0).names if name.startswith(QOS_PREFIX)}
    for name in sorted(overrides):
        if name.startswith(QOS_PREFIX) and name not in declared:
            known = ', '.join(sorted(declared)) or 'none'
            raise QosOverrideError(
                f'parameter {name!r} overrides no QoS of node {node.get_fully_qualified_name()} '
                f'(topic names are fully resolved, e.g. qos_overrides./sprayer1/chassis/state.'
                f'subscription.reliability); allowed: {known}')


def frame_descriptor(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=f'{description} ({FRAME_ALLOWED})', read_only=True)


def check_frame_id(name: str, value: Any) -> str:
    """A frame id parameter's value, or ValueError naming the parameter and the rule."""
    if not isinstance(value, str) or not _FRAME.fullmatch(value):
        raise ValueError(f'parameter {name!r} = {value!r} invalid: allowed {FRAME_ALLOWED}')
    return value

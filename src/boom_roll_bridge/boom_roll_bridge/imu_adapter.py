"""The `imu_adapter` node: sensor_msgs/Imu (imu/data) -> chassis/state (source IMU).

For a vehicle whose chassis attitude comes from a ROS IMU driver instead of CAN. The maths is
boom_roll_bridge.imu_math (pure); this node only converts. The IMU's mounting in the chassis
frame (roll, pitch, yaw, rad) is a parameter. A message without a usable orientation (NaN, a
zero quaternion, orientation_covariance[0] = -1 per REP 145) gives chassis/state with
valid=false: counted, logged throttled, never fatal. Relative names: a namespace moves them.
"""
from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Imu

from boom_roll_bridge.errors import BridgeConfigError, BridgeError
from boom_roll_bridge.imu_math import chassis_attitude, invalid_attitude, rotation_rpy
from boom_roll_common.program import run_node
from boom_roll_common.ros_qos import (
    SENSOR_SUB_QOS,
    QosOverrideError,
    check_frame_id,
    check_qos_overrides,
    frame_descriptor,
    publisher,
    subscription,
)
from boom_roll_msgs.msg import ChassisState

LOG_THROTTLE_S = 5.0
_ANGLE = ('rad, {} of the IMU axes in the chassis frame (REP 103; e.g. 3.14159 for an IMU '
          'mounted back to front)')
PARAMETERS: dict[str, tuple[Any, ParameterDescriptor]] = {
    **{f'mounting_{axis}': (0.0, ParameterDescriptor(
        description=_ANGLE.format(axis), read_only=True,
        floating_point_range=[FloatingPointRange(from_value=-math.pi, to_value=math.pi, step=0.0)]))
       for axis in ('roll', 'pitch', 'yaw')},
    'frame_id': ('base_link', frame_descriptor('header.frame_id of chassis/state')),
}


def _allowed(name: str) -> str:
    if name == 'frame_id':
        return 'a tf2 frame name'
    return f'a number in [{-math.pi:.5f}, {math.pi:.5f}] rad'


class ImuAdapterNode(Node):
    """imu/data -> chassis/state. Raises BridgeConfigError naming a bad parameter."""

    def __init__(self, node_name: str = 'imu_adapter', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        p = {}
        for name, (default, descriptor) in PARAMETERS.items():
            try:
                p[name] = self.declare_parameter(name, default, descriptor).value
            except Exception as error:  # rclpy's type/range refusal, as one line
                given = getattr(self, '_parameter_overrides', {}).get(name)
                shown = f' = {given.value!r}' if given is not None else ''
                raise BridgeConfigError(f'parameter {name!r}{shown} invalid: allowed {_allowed(name)} '
                                        f'({type(error).__name__})') from None
        try:
            self._frame_id = check_frame_id('frame_id', p['frame_id'])
        except ValueError as error:
            raise BridgeConfigError(str(error)) from None
        self._mounting = rotation_rpy(p['mounting_roll'], p['mounting_pitch'], p['mounting_yaw'])
        self.received = 0
        self.invalid = 0
        try:
            self._pub = publisher(self, ChassisState, 'chassis/state', 10)
            self._sub = subscription(self, Imu, 'imu/data', self._on_imu, SENSOR_SUB_QOS)
            check_qos_overrides(self, {n: None for n in getattr(self, '_parameter_overrides', {})})
        except QosOverrideError as error:
            raise BridgeConfigError(str(error)) from None
        self.get_logger().info(
            f'{self.resolve_topic_name("imu/data")} -> {self.resolve_topic_name("chassis/state")}, '
            f'mounting roll {p["mounting_roll"]:g} pitch {p["mounting_pitch"]:g} yaw {p["mounting_yaw"]:g} rad, '
            f'frame {self._frame_id}')

    def _on_imu(self, msg: Imu) -> None:
        self.received += 1
        o, w = msg.orientation, msg.angular_velocity
        if msg.orientation_covariance[0] == -1.0:
            att = invalid_attitude('orientation_covariance[0] = -1: the IMU gives no orientation')
        else:
            att = chassis_attitude((o.x, o.y, o.z, o.w), (w.x, w.y, w.z), self._mounting)
        if not att.valid:
            self.invalid += 1
            self.get_logger().warning(f'imu/data unusable: {att.reason} ({self.invalid} of {self.received})',
                                      throttle_duration_sec=LOG_THROTTLE_S)
        out = ChassisState(roll=att.roll, roll_rate=att.roll_rate, pitch=att.pitch, yaw_rate=att.yaw_rate,
                           speed=math.nan, source=ChassisState.SOURCE_IMU, valid=att.valid)
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self._frame_id
        self._pub.publish(out)


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    from rclpy.utilities import remove_ros_args

    try:
        user_args = remove_ros_args(argv)[1:]
    except Exception as error:  # a broken --params-file or bad --ros-args
        print(f'imu_adapter: cannot start ROS: {error}', file=sys.stderr)
        return 2
    if user_args:
        lines = [f'  {name} (default {default!r}): {d.description}' for name, (default, d) in PARAMETERS.items()]
        print('usage: imu_adapter [--ros-args -p NAME:=VALUE -r __ns:=/NS -r imu/data:=TOPIC]\n'
              'sensor_msgs/Imu on imu/data -> boom_roll_msgs/ChassisState on chassis/state.\n'
              'Parameters:\n' + '\n'.join(lines), file=sys.stdout if user_args in (['-h'], ['--help']) else sys.stderr)
        return 0 if user_args in (['-h'], ['--help']) else 2
    return run_node('imu_adapter', argv, ImuAdapterNode, (BridgeError,))


if __name__ == '__main__':
    sys.exit(main())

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

from rclpy.node import Node
from sensor_msgs.msg import Imu

from boom_roll_bridge.errors import BridgeConfigError, BridgeError
from boom_roll_bridge.imu_math import chassis_attitude, invalid_attitude, rotation_rpy
from boom_roll_common.node_params import declare_table, refuse_undeclared
from boom_roll_common.param_specs import ParamSpec, ParamSpecError, check_params_files
from boom_roll_common.param_specs import params_files as find_params_files
from boom_roll_common.program import ROS_ARGS_ERRORS, run_node
from boom_roll_common.ros_qos import (
    SENSOR_SUB_QOS,
    QosOverrideError,
    check_frame_id,
    check_qos_overrides,
    publisher,
    subscription,
)
from boom_roll_msgs.msg import ChassisState

LOG_THROTTLE_S = 5.0
_ANGLE = ('{} of the IMU axes in the chassis frame (REP 103; e.g. 3.14159 for an IMU mounted '
          'back to front; a double: write 0.0, not 0)')
PARAMETERS: tuple[ParamSpec, ...] = (
    *(ParamSpec(f'mounting_{axis}', float, 0.0, -math.pi, math.pi, 'rad', _ANGLE.format(axis),
                read_only=True) for axis in ('roll', 'pitch', 'yaw')),
    ParamSpec('frame_id', str, 'base_link', description='header.frame_id of chassis/state (a tf2 '
              'frame name)', read_only=True),
)


class ImuAdapterNode(Node):
    """imu/data -> chassis/state. Raises BridgeConfigError naming a bad or unknown parameter,
    or a params file (``params_files``, and those of ``cli_args``) with no entry for it."""

    def __init__(self, node_name: str = 'imu_adapter', *, params_files: Sequence[str] = (),
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        files = [*params_files, *find_params_files(kwargs.get('cli_args') or [])]
        try:
            check_params_files(files, self.get_fully_qualified_name())
            p = declare_table(self, PARAMETERS)
            self._frame_id = check_frame_id('frame_id', p['frame_id'])
        except ValueError as error:  # ParamSpecError, check_frame_id's
            raise BridgeConfigError(str(error)) from None
        self._mounting = rotation_rpy(p['mounting_roll'], p['mounting_pitch'], p['mounting_yaw'])
        self.received = 0
        self.invalid = 0
        try:
            self._pub = publisher(self, ChassisState, 'chassis/state', 10)
            self._sub = subscription(self, Imu, 'imu/data', self._on_imu, SENSOR_SUB_QOS)
            check_qos_overrides(self, {n: None for n in getattr(self, '_parameter_overrides', {})})
            refuse_undeclared(self)
        except (QosOverrideError, ParamSpecError) as error:
            self.destroy_node()  # the caller gets no node: its entities must leave the graph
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
    except ROS_ARGS_ERRORS as error:  # a broken --params-file or bad --ros-args
        print(f'imu_adapter: cannot start ROS: {error}', file=sys.stderr)
        return 2
    if user_args:
        lines = [spec.help_line() for spec in PARAMETERS]
        print('usage: imu_adapter [--ros-args -p NAME:=VALUE -r __ns:=/NS -r imu/data:=TOPIC]\n'
              'sensor_msgs/Imu on imu/data -> boom_roll_msgs/ChassisState on chassis/state.\n'
              'Parameters:\n' + '\n'.join(lines), file=sys.stdout if user_args in (['-h'], ['--help']) else sys.stderr)
        return 0 if user_args in (['-h'], ['--help']) else 2
    files = find_params_files(argv)
    return run_node('imu_adapter', argv, lambda: ImuAdapterNode(params_files=files), (BridgeError,))


if __name__ == '__main__':
    sys.exit(main())

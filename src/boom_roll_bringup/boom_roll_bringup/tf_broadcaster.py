"""`tf_broadcaster`: the machine's frames (boom_roll_sim.frames) on /tf_static, the boom's roll
from boom/state on /tf, and the URDF on robot_description, for RViz, Foxglove and bags.

/tf_static is transient local (a late subscriber, a recorder, still gets it) and /tf reliable,
as tf2_ros's broadcasters publish them; where tf2_ros is installed (ROS from apt) its
broadcasters are used. /tf and /tf_static are absolute, as tf2 expects; `frame_prefix`
('sprayer1/') keeps two machines' frames apart on one graph. A bad boom/state sample is counted
and skipped, never fatal.
"""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from geometry_msgs.msg import TransformStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from boom_roll_common.program import run_node
from boom_roll_common.ros_qos import sensor_sub_qos
from boom_roll_msgs.msg import BoomState
from boom_roll_sim.errors import SimError
from boom_roll_sim.frames import Mounting, Transform, boom_transform, static_transforms, urdf
from boom_roll_sim.machine import load_machine

# tf2_ros's StaticTransformBroadcaster and TransformBroadcaster profiles.
STATIC_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
DYNAMIC_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
# A replay's samples come out of the bridge in bursts; this node takes one per executor
# cycle, so it keeps as deep a queue as the recorder's for the /tf of each one.
BOOM_QUEUE = 1000
NODE_NAME = 'tf_broadcaster'
PARAMETERS = {
    'machine': ('30m', 'machine name (30m, 30m_imu, 36m) or machine YAML: the geometry of the frames'),
    'imu_xyz': ([0.0, 0.0, 0.0], 'm, the IMU in base_link (x, y, z)'),
    'imu_rpy': ([0.0, 0.0, 0.0], 'rad, the IMU\'s mounting in base_link (roll, pitch, yaw)'),
    'frame_prefix': ('', 'prepended to every frame id, e.g. sprayer1/ for a second machine'),
}


def _tf_message(transforms: Sequence[TransformStamped]) -> Any:
    from tf2_msgs.msg import TFMessage

    return TFMessage(transforms=list(transforms))


def _senders(node: Node) -> tuple[Callable[[list[TransformStamped]], None], Callable[[list[TransformStamped]], None]]:
    """(send static, send dynamic): tf2_ros's broadcasters where installed, else ours."""
    try:
        from tf2_ros import StaticTransformBroadcaster, TransformBroadcaster
    except ImportError:  # PyPI's Jazzy has no tf2_ros: the same topics, QoS and message
        from tf2_msgs.msg import TFMessage

        static = node.create_publisher(TFMessage, '/tf_static', STATIC_QOS)
        dynamic = node.create_publisher(TFMessage, '/tf', DYNAMIC_QOS)
        return (lambda ts: static.publish(_tf_message(ts))), (lambda ts: dynamic.publish(_tf_message(ts)))
    static_sender, dynamic_sender = StaticTransformBroadcaster(node), TransformBroadcaster(node)
    return static_sender.sendTransform, dynamic_sender.sendTransform


class FrameBroadcaster(Node):
    """Publishes the static frames and the URDF once (latched), and one /tf per boom/state.
    SimError on a bad machine file or IMU mounting (the parameter named)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = {name: self.declare_parameter(name, default, ParameterDescriptor(
            description=text, read_only=True)).value for name, (default, text) in PARAMETERS.items()}
        try:
            machine = load_machine(p['machine'])
            imu = Mounting(tuple(p['imu_xyz']), tuple(p['imu_rpy']))  # type: ignore[arg-type]
        except (SimError, OSError, ValueError, TypeError) as error:
            raise SimError(f'{NODE_NAME}: parameter machine / imu_xyz / imu_rpy: {error}') from None
        self.prefix = str(p['frame_prefix'])
        self.skipped = 0  # boom/state samples without a valid roll
        self.taken = 0  # boom/state samples handled
        self._send_static, self._send = _senders(self)
        self.static = static_transforms(machine, imu)
        self._send_static([self._stamped(t, self.get_clock().now().to_msg()) for t in self.static])
        description = self.create_publisher(String, 'robot_description', STATIC_QOS)
        description.publish(String(data=urdf(machine, imu)))
        # What went out here, before a composer could count its publications.
        self.latched_published = {'/tf_static': 1, description.topic_name: 1}
        sim_time = bool(self.get_parameter('use_sim_time').value)
        reliability = sensor_sub_qos(sim_time).reliability
        self.create_subscription(BoomState, 'boom/state', self._on_boom, QoSProfile(
            depth=BOOM_QUEUE, history=HistoryPolicy.KEEP_LAST, reliability=reliability))

    def _stamped(self, transform: Transform, stamp: Any) -> TransformStamped:
        msg = TransformStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.prefix + transform.parent
        msg.child_frame_id = self.prefix + transform.child
        t, q = msg.transform.translation, msg.transform.rotation
        t.x, t.y, t.z = transform.translation
        q.x, q.y, q.z, q.w = transform.rotation
        return msg

    def _on_boom(self, msg: Any) -> None:
        self.taken += 1
        try:
            if not msg.roll_valid:
                raise SimError('roll_valid false')
            transform = boom_transform(float(msg.roll))
        except SimError as error:
            self.skipped += 1
            self.get_logger().warning(f'boom/state skipped ({self.skipped} so far): {error}',
                                      throttle_duration_sec=5.0)
            return
        self._send([self._stamped(transform, msg.header.stamp)])


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    user = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if user:
        names = ', '.join(f'{n} ({text})' for n, (_, text) in PARAMETERS.items())
        wanted = user in (['--help'], ['-h'])
        print(f'usage: tf_broadcaster [--ros-args -p NAME:=VALUE ...]; parameters: {names}',
              file=sys.stdout if wanted else sys.stderr)
        return 0 if wanted else 2
    return run_node(NODE_NAME, argv, FrameBroadcaster, (SimError,))


if __name__ == '__main__':
    sys.exit(main())

"""The TF broadcaster: the machine's frames latched on /tf_static (a late subscriber gets them),
the boom's roll on /tf at the sample's stamp, the URDF on robot_description; tf2_msgs is
upstream's type; the urdf program writes the same URDF."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env
from support.rosidl import installed_type_hash

# ROS 2 Jazzy's tf2_msgs/msg/TFMessage (ros2/geometry2): what tf2_ros graphs and bags carry.
UPSTREAM_TFMESSAGE_RIHS01 = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def test_tf2_msgs_is_upstreams_type() -> None:
    assert installed_type_hash('tf2_msgs/msg/TFMessage') == UPSTREAM_TFMESSAGE_RIHS01


def _node(context: Any, **params: Any) -> Any:
    from rclpy.parameter import Parameter

    from boom_roll_bringup.tf_broadcaster import FrameBroadcaster

    return FrameBroadcaster(context=context, start_parameter_services=False,
                            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_static_frames_reach_a_late_subscriber_and_the_roll_goes_on_tf(ros_context, spin) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    from boom_roll_bringup.tf_broadcaster import DYNAMIC_QOS, STATIC_QOS
    from boom_roll_msgs.msg import BoomState

    broadcaster = _node(ros_context, machine='36m', frame_prefix='s1/')
    viewer = Node('viewer', context=ros_context, start_parameter_services=False)  # after it published
    static: list[Any] = []
    dynamic: list[Any] = []
    described: list[Any] = []
    viewer.create_subscription(TFMessage, '/tf_static', static.append, STATIC_QOS)
    viewer.create_subscription(TFMessage, '/tf', dynamic.append, DYNAMIC_QOS)
    viewer.create_subscription(String, 'robot_description', described.append, STATIC_QOS)
    pot = viewer.create_publisher(BoomState, 'boom/state', 10)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (broadcaster, viewer):
        executor.add_node(node)
    try:
        assert spin(executor, lambda: static and described and pot.get_subscription_count() > 0)
        children = {t.child_frame_id: t for t in static[0].transforms}
        assert children['s1/boom_pivot'].header.frame_id == 's1/base_link'
        assert children['s1/R2_link'].header.frame_id == 's1/boom_link'
        assert '<joint name="boom_roll" type="revolute">' in described[0].data
        msg = BoomState(roll=0.05, roll_valid=True)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 340
        pot.publish(msg)
        pot.publish(BoomState(roll=math.nan, roll_valid=False))  # skipped, counted
        assert spin(executor, lambda: dynamic and broadcaster.skipped == 1)
        (roll,) = dynamic[0].transforms
        assert (roll.header.frame_id, roll.child_frame_id) == ('s1/boom_pivot', 's1/boom_link')
        assert (roll.header.stamp.sec, roll.header.stamp.nanosec) == (12, 340)
        assert roll.transform.rotation.x == pytest.approx(math.sin(0.025))
    finally:
        executor.shutdown()
        viewer.destroy_node()
        broadcaster.destroy_node()


def test_a_bad_machine_is_refused_naming_the_parameter() -> None:
    from boom_roll_sim.errors import SimError

    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'bad machine': Refusal('tf_broadcaster', {'machine': 'nope'})}, subprocess_env(5))
    with pytest.raises(SimError, match=r'tf_broadcaster: parameter machine / imu_xyz / imu_rpy: .*nope'):
        refused.raise_for('bad machine')


def test_the_urdf_program_writes_the_machines_urdf(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from boom_roll_bringup.urdf_cli import main
    from boom_roll_sim.frames import urdf
    from boom_roll_sim.machine import load_machine

    assert main(['--machine', '30m_imu', '-o', str(tmp_path / 'sprayer.urdf')]) == 0
    assert (tmp_path / 'sprayer.urdf').read_text() == urdf(load_machine('30m_imu'))
    assert main(['--machine', 'nope']) == 2
    err = capsys.readouterr().err
    assert err.startswith('urdf: ') and 'nope' in err and len(err.splitlines()) == 1

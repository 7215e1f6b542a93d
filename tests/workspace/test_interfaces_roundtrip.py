"""Every boom_roll_msgs type crosses a real rclpy publisher -> subscriber, fields intact."""
from __future__ import annotations

import math
from typing import Any

import pytest

NAN = float('nan')


def _messages() -> list[tuple[str, Any]]:
    from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, ControllerStatus, DamperCommand, SimTruth

    chassis = ChassisState(roll=0.05, roll_rate=NAN, pitch=-0.01, yaw_rate=0.2, speed=5.36,
                           source=ChassisState.SOURCE_GPS, valid=True)
    boom = BoomState(roll=-0.02, roll_rate=0.01, left_cylinder_extension=0.31,
                     left_cylinder_rate=0.09, right_cylinder_extension=0.30,
                     right_cylinder_rate=NAN, roll_valid=True, cylinders_valid=False)
    heights = BoomHeights(names=['L2', 'L1', 'R1', 'R2'], positions=[14.5, 7.0, -7.0, -14.5],
                          heights=[1.02, NAN, 0.98, 1.11], valid=[True, False, True, True],
                          target_height=1.0)
    command = DamperCommand(currents=[2.0, 2.0, 1.5, 0.0], damping_rate=123e3,
                            mode=DamperCommand.MODE_TRIGGERED, trigger='style5')
    status = ControllerStatus(mode=ControllerStatus.MODE_FAILSAFE, style='5',
                              active_trigger='', failsafe=True,
                              failsafe_reason='chassis: stale (no sample for 0.35 s)',
                              terrain_severity=0.017, severity_gate_open=False,
                              chassis_roll_rate_filtered=NAN, boom_rate_to_ground_filtered=0.01,
                              current=0.0, duty_cycle=0.25, trigger_count=3, failsafe_count=1,
                              messages_received=1000, messages_rejected=2)
    truth = SimTruth(chassis_roll=0.06, chassis_roll_rate=0.1, boom_roll=-0.05,
                     boom_roll_rate=-0.1, boom_angle_to_ground=0.01, boom_rate_to_ground=0.0,
                     sensor_names=['L2', 'R2'], heights=[0.9, 1.1], target_height=1.0,
                     left_wing_angle=0.02, right_wing_angle=0.0, left_cylinder_extension=0.3,
                     right_cylinder_extension=0.25, damper_current=2.0, damping_rate=123e3,
                     damper_force=-512.5, roll_stop_torque=0.0, ground_left_wheel=0.45,
                     ground_right_wheel=0.0)
    return [('/chassis/state', chassis), ('/boom/state', boom), ('/boom/heights', heights),
            ('/damper/command', command), ('/controller/status', status), ('/sim/truth', truth)]


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if hasattr(a, 'get_fields_and_field_types'):
        return all(_same(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types())
    if hasattr(a, '__len__') and not isinstance(a, str):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return bool(a == b)


@pytest.mark.parametrize('topic,message', _messages(), ids=lambda v: v if isinstance(v, str) else '')
def test_message_crosses_pub_sub_intact(ros_context: Any, spin: Any, topic: str,
                                        message: Any) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node('roundtrip', context=ros_context, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received: list[Any] = []
    publisher = node.create_publisher(type(message), topic, 10)
    node.create_subscription(type(message), topic, received.append, 10)
    try:
        assert spin(executor, lambda: publisher.get_subscription_count() > 0, 10.0)
        message.header.stamp.sec = 12
        message.header.stamp.nanosec = 345_000_000
        message.header.frame_id = 'base_link'
        publisher.publish(message)
        assert spin(executor, lambda: bool(received), 10.0), f'nothing received on {topic}'
        assert _same(message, received[0]), f'{received[0]} != {message}'
        assert received[0] is not message
    finally:
        executor.shutdown()
        node.destroy_node()


def test_nan_detection_is_not_vacuous() -> None:
    from boom_roll_msgs.msg import BoomHeights

    a = BoomHeights(heights=[NAN, 1.0])
    b = BoomHeights(heights=[1.0, 1.0])
    assert not _same(a, b)
    assert _same(a, BoomHeights(heights=[NAN, 1.0]))

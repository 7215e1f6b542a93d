"""The offline replay's packed CDR (replay_cdr) against the messages the bridge and the controller
build with rclpy: byte for byte what rosbags serializes from the same message (zero padding;
rclpy's own bytes carry whatever its padding held), and rclpy reads it back to the message."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from boom_roll_bringup.replay_cdr import ReplayPacker, stamp
from boom_roll_common import conversions as conv
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample
from boom_roll_controller.output import ControlOutput
from boom_roll_controller.ros_conversions import status_msg
from boom_roll_recorder.typestore import MessageTypes

TYPES = MessageTypes()
PACKER = ReplayPacker('base_link', 'boom_link', 'boom_link')
NAN, INF = math.nan, math.inf


def _rosbags_bytes(msg: Any, msgtype: str) -> bytes:
    """What rosbags writes for rclpy's message: its own serializer, zero padding."""
    store = TYPES.typestore
    return bytes(store.serialize_cdr(store.deserialize_cdr(serialize_message(msg), msgtype), msgtype))


def _same(packed: bytes, msg: Any, msgtype: str) -> None:
    assert packed == _rosbags_bytes(msg, msgtype)
    assert _rosbags_bytes(deserialize_message(packed, type(msg)), msgtype) == packed


@pytest.mark.parametrize('t', [0.0, 1.7e9 + 0.123456789, 1e9 + 0.02, 12.5])
def test_stamp_is_the_conversions_header_stamp(t: float) -> None:
    msg = conv.stamp_to_msg(t)
    assert stamp(t) == (msg.sec, msg.nanosec)


@pytest.mark.parametrize('t', [-1.0, NAN, INF])
def test_stamp_refuses_what_a_ros_time_cannot_hold(t: float) -> None:
    with pytest.raises(ValueError, match=r'cannot be a ROS time \(finite, >= 0\)'):
        stamp(t)


@pytest.mark.parametrize('sample', [
    ChassisSample(stamp=1.7e9 + 0.1, roll=0.01, roll_rate=NAN, pitch=-0.2, yaw_rate=INF, speed=5.0,
                  source=ChassisSource.GPS, valid=True),
    ChassisSample(stamp=3.0, roll=-1e-300, roll_rate=0.5, pitch=0.0, yaw_rate=-0.0, speed=0.0,
                  source=ChassisSource.IMU, valid=False),
])
def test_chassis_state(sample: ChassisSample) -> None:
    sec, nanosec = stamp(sample.stamp)
    _same(PACKER.chassis(sample, sec, nanosec), conv.chassis_to_msg(sample, 'base_link'),
          'boom_roll_msgs/msg/ChassisState')


@pytest.mark.parametrize('valid', [(True, False), (False, True)])
def test_boom_state(valid: tuple[bool, bool]) -> None:
    sample = BoomSample(stamp=1.7e9 + 0.01, roll=0.02, roll_rate=NAN, left_cylinder_extension=0.3,
                        left_cylinder_rate=-0.09, right_cylinder_extension=0.25,
                        right_cylinder_rate=NAN, roll_valid=valid[0], cylinders_valid=valid[1])
    sec, nanosec = stamp(sample.stamp)
    _same(PACKER.boom(sample, sec, nanosec), conv.boom_to_msg(sample, 'boom_link'),
          'boom_roll_msgs/msg/BoomState')


@pytest.mark.parametrize('names', [('L2', 'L1', 'R1', 'R2'), ('L2', 'R2'), ('left_outer', 'C', 'R')])
def test_boom_heights(names: tuple[str, ...]) -> None:
    n = len(names)
    heights = np.array([1.0, INF, -INF, NAN, 0.7][:n])
    sample = HeightsSample(stamp=1.7e9 + 0.05, names=names, positions=np.linspace(-15.0, 15.0, n),
                           heights=heights, valid=np.isfinite(heights), target_height=1.0)
    sec, nanosec = stamp(sample.stamp)
    _same(PACKER.heights(sample, sec, nanosec), conv.heights_to_msg(sample, 'boom_link'),
          'boom_roll_msgs/msg/BoomHeights')


@pytest.mark.parametrize('frame_id', ['can0', 'vcan12', '', 'c'])
@pytest.mark.parametrize('fields', [(0x18FF0102, False, True, False, 8, bytes(range(1, 9))),
                                    (0x123, True, False, False, 0, bytes(8)),
                                    (0x7FF, False, False, True, 3, b'\xff\x00\x80' + bytes(5))])
def test_can_frame(frame_id: str, fields: tuple[Any, ...]) -> None:
    from builtin_interfaces.msg import Time
    from can_msgs.msg import Frame
    from std_msgs.msg import Header

    can_id, rtr, ext, err, dlc, data = fields
    msg = Frame(header=Header(stamp=Time(sec=1_700_000_000, nanosec=999_999_999), frame_id=frame_id),
                id=can_id, is_rtr=rtr, is_extended=ext, is_error=err, dlc=dlc, data=list(data))
    _same(PACKER.frame(1_700_000_000, 999_999_999, frame_id, can_id, rtr, ext, err, dlc, data),
          msg, 'can_msgs/msg/Frame')


def test_clock() -> None:
    from rosgraph_msgs.msg import Clock

    t_ns = 1_700_000_000_020_000_000
    sec, nanosec = divmod(t_ns, 10**9)
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    _same(PACKER.clock(t_ns), msg, 'rosgraph_msgs/msg/Clock')


def _output(trigger: str, reason: str, law_values: dict[str, Any], counts: tuple[int, ...]) -> ControlOutput:
    def f(x: float) -> Any:
        return np.array([x])

    return ControlOutput(
        stamp=1.7e9 + 0.02, current=f(2.0), damping_rate=f(123e3), mode=np.array([1]),
        failsafe=np.array([bool(reason)]), terrain_severity=f(0.01), gate_open=np.array([True]),
        chassis_rate_filtered=f(-0.03), boom_rate_to_ground_filtered=f(NAN), duty_cycle=f(0.25),
        trigger=(trigger,), failsafe_reason=(reason,), trigger_count=np.array([counts[0]]),
        failsafe_count=np.array([counts[1]]), messages_received=np.array([counts[2]]),
        messages_rejected=np.array([counts[3]]), law_values=law_values)


ESTIMATES = {'est_chassis_roll': np.array([0.01]), 'est_chassis_rate': np.array([-0.2]),
             'est_boom_angle_to_ground': np.array([NAN]), 'est_boom_rate_to_ground': np.array([0.3]),
             'est_mode_gate_open': np.array([True])}


@pytest.mark.parametrize('style,trigger,reason,law_values,counts', [
    ('5', 'style5', '', {}, (3, 0, 12345, 0)),
    ('wing', '', 'chassis state (/chassis/state): no sample received yet', {}, (0, 1, 0, 2)),
    ('estimated', 'estimated', '', ESTIMATES, (2**40, -5, 7, 1)),  # counters clamped to uint32
    ('skyhook', 'sky', 'höhe', {**ESTIMATES, 'est_mode_gate_open': np.array([False])}, (1, 1, 1, 1)),
])
def test_status_and_command(style: str, trigger: str, reason: str, law_values: dict[str, Any],
                            counts: tuple[int, ...]) -> None:
    out = _output(trigger, reason, law_values, counts)
    sec, nanosec = stamp(out.stamp)
    _same(PACKER.status(out, style, sec, nanosec), status_msg(out, style, frame_id='boom_link'),
          'boom_roll_msgs/msg/ControllerStatus')
    _same(PACKER.command(out, sec, nanosec), conv.command_to_msg(out.command(0), 'boom_link'),
          'boom_roll_msgs/msg/DamperCommand')


@pytest.mark.parametrize('reason,dropped', [('', 0), ('boom state (/boom/state): stale', 12), ('höhe ä', 3)])
def test_diagnostics(reason: str, dropped: int) -> None:
    from builtin_interfaces.msg import Time

    from boom_roll_controller.ros_conversions import diagnostics_entry, diagnostics_msg

    out = _output('style5' if not reason else '', reason, {}, (4, 1, 99, 0))
    msg = diagnostics_msg(out, '5', '/sprayer1/controller', dropped, Time(sec=1_700_000_000, nanosec=20))
    packed = PACKER.diagnostics(*diagnostics_entry(out, '5', '/sprayer1/controller', dropped),
                                1_700_000_000, 20)
    _same(packed, msg, 'diagnostic_msgs/msg/DiagnosticArray')

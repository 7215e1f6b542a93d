"""Samples <-> messages round trips for every type, and the errors of what cannot convert."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('rclpy')
from boom_roll_common import conversions as conv  # noqa: E402
from boom_roll_common.samples import ChassisSource, DamperCommandSample, DamperMode  # noqa: E402
from boom_roll_controller.core import Controller  # noqa: E402
from boom_roll_controller.params import ControllerParams  # noqa: E402
from boom_roll_controller.ros_conversions import status_msg  # noqa: E402
from boom_roll_msgs.msg import ChassisState, DamperCommand  # noqa: E402
from support import synthetic as syn  # noqa: E402


@pytest.mark.parametrize('stamp', [0.0, 1.5, 1797093962.023210449, 12.999999999, 3.0000000004])
def test_stamp_round_trip_to_the_nanosecond(stamp: float) -> None:
    t = conv.stamp_to_msg(stamp)
    assert 0 <= t.nanosec < 1_000_000_000
    assert conv.stamp_from_msg(t) == pytest.approx(stamp, abs=1e-9 + abs(stamp) * 1e-15)


@pytest.mark.parametrize('stamp', [-1.0, math.nan, math.inf])
def test_stamp_not_a_ros_time(stamp: float) -> None:
    with pytest.raises(conv.MessageError, match=r'stamp .* cannot be a ROS time'):
        conv.stamp_to_msg(stamp)


def test_chassis_round_trip_keeps_nan_rate() -> None:
    s = syn.chassis(12.5, roll=0.03, roll_rate=math.nan, valid=False, source=ChassisSource.IMU)
    back = conv.chassis_from_msg(conv.chassis_to_msg(s, 'gps'))
    assert back.stamp == pytest.approx(12.5) and back.roll == 0.03 and math.isnan(back.roll_rate)
    assert back.source is ChassisSource.IMU and back.valid is False


def test_chassis_unknown_source_code() -> None:
    msg = ChassisState(source=9)
    assert conv.chassis_from_msg(msg).source is ChassisSource.UNKNOWN


def test_boom_round_trip() -> None:
    s = syn.boom(3.25, roll=-0.01, roll_rate=0.002, left_rate=0.09, right_rate=math.nan,
                 left_extension=0.4, right_extension=0.6, roll_valid=True, cylinders_valid=False)
    back = conv.boom_from_msg(conv.boom_to_msg(s))
    for f in ('stamp', 'roll', 'roll_rate', 'left_cylinder_extension', 'left_cylinder_rate',
              'right_cylinder_extension', 'roll_valid', 'cylinders_valid'):
        assert getattr(back, f) == pytest.approx(getattr(s, f)), f
    assert math.isnan(back.right_cylinder_rate)


def test_heights_round_trip() -> None:
    s = syn.heights(7.0, (0.9, math.nan, 1.1, 1.3), target=1.0)
    back = conv.heights_from_msg(conv.heights_to_msg(s))
    assert back.names == s.names and back.target_height == 1.0
    np.testing.assert_array_equal(back.valid, [True, False, True, True])
    np.testing.assert_array_equal(back.heights, s.heights)
    np.testing.assert_array_equal(back.positions, s.positions)


def test_command_round_trip_and_bad_mode() -> None:
    s = DamperCommandSample(stamp=2.0, currents=np.array([1.0, 1.0, 1.0, 1.0]), damping_rate=64e3,
                            mode=DamperMode.HOLD, trigger='wing')
    back = conv.command_from_msg(conv.command_to_msg(s))
    assert back.mode is DamperMode.HOLD and back.trigger == 'wing' and back.damping_rate == 64e3
    np.testing.assert_array_equal(back.currents, s.currents)
    with pytest.raises(conv.MessageError, match=r'DamperCommand.mode = 7: allowed 0-4'):
        conv.command_from_msg(DamperCommand(mode=7))


def test_batch_values_refused_in_messages() -> None:
    with pytest.raises(conv.MessageError, match=r'roll: a message holds one case, got shape \(2,\)'):
        conv.chassis_to_msg(syn.chassis(0.0, roll=np.zeros(2)))
    with pytest.raises(conv.MessageError, match=r'currents: a message holds 4 dampers of one case'):
        conv.command_to_msg(DamperCommandSample(0.0, np.zeros((2, 4)), 5e3, DamperMode.DEFAULT, ''))


def test_status_from_output() -> None:
    ctl = Controller(ControllerParams(style='5'))
    out = ctl.step(1.0)
    msg = status_msg(out, '5')
    assert msg.failsafe and 'no sample received yet' in msg.failsafe_reason
    assert msg.mode == DamperMode.FAILSAFE and msg.style == '5'
    assert conv.stamp_from_msg(msg.header.stamp) == 1.0
    cmd = conv.command_to_msg(out.command())
    assert list(cmd.currents) == [0.0] * 4 and cmd.mode == DamperMode.FAILSAFE


def test_status_carries_the_estimates_of_style_estimated_and_nan_otherwise() -> None:
    import dataclasses as dc

    out = Controller(ControllerParams(style='5')).step(0.02)
    plain = status_msg(out, '5')
    assert all(math.isnan(getattr(plain, f)) for f in (
        'est_chassis_roll', 'est_chassis_roll_rate', 'est_boom_angle_to_ground', 'est_boom_rate_to_ground'))
    values = {'est_chassis_roll': 0.01, 'est_chassis_rate': -0.02, 'est_boom_angle_to_ground': 0.03,
              'est_boom_rate_to_ground': -0.04}
    msg = status_msg(dc.replace(out, law_values={k: np.array([v]) for k, v in values.items()}), 'estimated')
    assert (msg.est_chassis_roll, msg.est_chassis_roll_rate, msg.est_boom_angle_to_ground,
            msg.est_boom_rate_to_ground) == (0.01, -0.02, 0.03, -0.04)
    assert plain.est_mode_gate_open is False and msg.est_mode_gate_open is False
    opened = status_msg(dc.replace(out, law_values={'est_mode_gate_open': np.array([True])}), 'estimated')
    assert opened.est_mode_gate_open is True

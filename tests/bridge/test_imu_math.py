"""IMU orientation and rates -> chassis attitude, without ROS: any mounting gives the chassis truth."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_bridge.imu_math import (
    body_rates_from_euler_rates,
    chassis_attitude,
    euler_rpy,
    quaternion_from_rotation,
    rotation_from_quaternion,
    rotation_rpy,
)

D = math.pi / 180.0


def imu_reading(truth: dict[str, float], mounting: tuple[float, float, float]) -> tuple[tuple, tuple]:
    """What an IMU mounted at `mounting` (rpy in the chassis) reports for the chassis `truth`."""
    r_world_chassis = rotation_rpy(truth['roll'], truth['pitch'], truth['yaw'])
    m = rotation_rpy(*mounting)
    w_body = body_rates_from_euler_rates(truth['roll'], truth['pitch'], truth['roll_rate'],
                                         truth['pitch_rate'], truth['yaw_rate'])
    return quaternion_from_rotation(r_world_chassis @ m), tuple(m.T @ w_body)


TRUTHS = [
    dict(roll=3.5 * D, pitch=0.0, yaw=0.0, roll_rate=5.5 * D, pitch_rate=0.0, yaw_rate=0.0),
    dict(roll=-8.0 * D, pitch=4.0 * D, yaw=120 * D, roll_rate=-12 * D, pitch_rate=2 * D, yaw_rate=10 * D),
    dict(roll=0.2, pitch=-0.3, yaw=-2.5, roll_rate=0.4, pitch_rate=-0.1, yaw_rate=0.3),
]
MOUNTINGS = [(0.0, 0.0, 0.0), (math.pi / 2, 0.0, 0.0), (0.0, 0.0, math.pi), (math.pi / 2, 0.0, math.pi),
             (0.1, -0.2, 1.3), (-math.pi / 2, math.pi / 2 - 0.1, 0.0)]


@pytest.mark.parametrize('mounting', MOUNTINGS)
@pytest.mark.parametrize('truth', TRUTHS)
def test_any_mounting_gives_the_chassis_truth(truth: dict[str, float], mounting: tuple[float, float, float]) -> None:
    q, w = imu_reading(truth, mounting)
    att = chassis_attitude(q, w, rotation_rpy(*mounting))
    assert att.valid and att.reason == ''
    assert att.roll == pytest.approx(truth['roll'], abs=1e-9)
    assert att.pitch == pytest.approx(truth['pitch'], abs=1e-9)
    assert att.roll_rate == pytest.approx(truth['roll_rate'], abs=1e-9)
    assert att.yaw_rate == pytest.approx(truth['yaw_rate'], abs=1e-9)


def test_rep103_positive_roll_lowers_the_right_side() -> None:
    r = rotation_rpy(0.1, 0.0, 0.0)
    right_wing_tip = r @ np.array([0.0, -10.0, 0.0])  # y left: the right side is -y
    assert right_wing_tip[2] < 0.0


def test_an_uncorrected_mounting_is_wrong() -> None:
    """Yawed 180 deg and not told so, the IMU's roll has the wrong sign: the parameter matters."""
    truth = TRUTHS[0]
    q, w = imu_reading(truth, (0.0, 0.0, math.pi))
    att = chassis_attitude(q, w, rotation_rpy(0.0, 0.0, 0.0))
    assert att.roll == pytest.approx(-truth['roll'], abs=1e-9)
    assert att.roll_rate == pytest.approx(-truth['roll_rate'], abs=1e-9)


def test_quaternion_round_trip_and_normalisation() -> None:
    r = rotation_rpy(0.3, -0.2, 2.0)
    x, y, z, w = quaternion_from_rotation(r)
    assert np.allclose(rotation_from_quaternion(2 * x, 2 * y, 2 * z, 2 * w), r)
    assert euler_rpy(r) == pytest.approx((0.3, -0.2, 2.0))


@pytest.mark.parametrize('q,w,reason', [
    ((0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 'quaternion is zero'),
    ((math.nan, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 'quaternion is not finite'),
    ((0.0, 0.0, 0.0, 1.0), (math.nan, 0.0, 0.0), 'angular velocity is not finite'),
    ((0.0, 0.0, 0.0, 1.0), (math.inf, 0.0, 0.0), 'angular velocity is not finite'),
    (quaternion_from_rotation(rotation_rpy(0.0, math.pi / 2, 0.0)), (0.0, 0.0, 0.0), 'pitch at'),
])
def test_unusable_readings_are_invalid_never_raise(q: tuple, w: tuple, reason: str) -> None:
    att = chassis_attitude(q, w, rotation_rpy(0.0, 0.0, 0.0))
    assert not att.valid and reason in att.reason
    assert all(math.isnan(v) for v in (att.roll, att.roll_rate, att.pitch, att.yaw_rate))

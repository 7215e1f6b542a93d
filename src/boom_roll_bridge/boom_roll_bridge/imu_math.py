"""IMU orientation and rates -> chassis attitude (REP 103: x forward, y left, z up). No rclpy.

An IMU reports its own frame's orientation in the world (a unit quaternion, x y z w) and its
angular velocity in its own frame. Mounted with rotation M in the chassis frame (roll, pitch,
yaw of the IMU's axes relative to the chassis axes: v_chassis = M v_imu), the chassis
orientation is R_world_imu M^T and its body rates M w_imu. Roll, pitch and yaw are the ZYX
(yaw-pitch-roll) Euler angles of REP 103; roll_rate and yaw_rate are their time derivatives
(what a GPS attitude or the controller's filters differentiate), from the body rates by the
Euler kinematics. Positive roll lowers the right side.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Matrix = npt.NDArray[np.float64]
NORM_MIN = 1e-6  # a quaternion shorter than this carries no orientation (all zeros: "unknown")


@dataclass(frozen=True)
class ChassisAttitude:
    """Chassis angles (rad) and angle rates (rad/s); valid False with a reason when unusable."""

    roll: float
    roll_rate: float
    pitch: float
    yaw_rate: float
    valid: bool
    reason: str = ''


def rotation_rpy(roll: float, pitch: float, yaw: float) -> Matrix:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (rad): maps a vector of the rotated frame to the base frame."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> Matrix:
    """Rotation matrix of a quaternion (normalised here). ValueError when not finite or ~zero."""
    q = np.array([x, y, z, w], dtype=np.float64)
    if not np.all(np.isfinite(q)):
        raise ValueError('orientation quaternion is not finite')
    n = float(np.linalg.norm(q))
    if n < NORM_MIN:
        raise ValueError('orientation quaternion is zero (no orientation estimate)')
    x, y, z, w = q / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def quaternion_from_rotation(r: Matrix) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, w >= 0 (tests and synthetic publishers)."""
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0, r[1, 0] - r[0, 1])
    return x, y, z, w


def euler_rpy(r: Matrix) -> tuple[float, float, float]:
    """(roll, pitch, yaw) rad, ZYX, of a rotation matrix; pitch in [-pi/2, pi/2]."""
    return (math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1.0, min(1.0, r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]))


def body_rates_from_euler_rates(roll: float, pitch: float, roll_rate: float, pitch_rate: float,
                                yaw_rate: float) -> Matrix:
    """Body angular velocity (p, q, r) rad/s from ZYX Euler angles and their rates."""
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    return np.array([roll_rate - sp * yaw_rate,
                     cr * pitch_rate + sr * cp * yaw_rate,
                     -sr * pitch_rate + cr * cp * yaw_rate])


def chassis_attitude(orientation: Sequence[float], angular_velocity: Sequence[float],
                     mounting: Matrix) -> ChassisAttitude:
    """Chassis roll, roll rate, pitch, yaw rate from one IMU message's orientation (x, y, z, w)
    and angular velocity (rad/s, IMU frame), with `mounting` = rotation_rpy(IMU in chassis).

    Never raises on bad data: NaN, a zero quaternion or a pitch at +-90 deg (roll undefined)
    give valid=False with the reason and NaN values."""
    try:
        r_world_imu = rotation_from_quaternion(*orientation)
    except ValueError as error:
        return invalid_attitude(str(error))
    w_imu = np.asarray(angular_velocity, dtype=np.float64)
    if w_imu.shape != (3,) or not np.all(np.isfinite(w_imu)):
        return invalid_attitude('angular velocity is not finite')
    r_world_chassis = r_world_imu @ mounting.T
    roll, pitch, _ = euler_rpy(r_world_chassis)
    cp = math.cos(pitch)
    if abs(cp) < 1e-6:
        return invalid_attitude('pitch at +-90 deg: roll is undefined')
    p, q, r = mounting @ w_imu
    sr, cr = math.sin(roll), math.cos(roll)
    roll_rate = p + (q * sr + r * cr) * math.tan(pitch)
    yaw_rate = (q * sr + r * cr) / cp
    return ChassisAttitude(roll=roll, roll_rate=float(roll_rate), pitch=pitch,
                           yaw_rate=float(yaw_rate), valid=True)


def invalid_attitude(reason: str) -> ChassisAttitude:
    nan = math.nan
    return ChassisAttitude(roll=nan, roll_rate=nan, pitch=nan, yaw_rate=nan, valid=False, reason=reason)

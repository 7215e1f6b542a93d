"""Sensor samples and damper commands as plain values: the contract between the pieces.

One sample type per sensor topic, field for field the same as the boom_roll_msgs message
(SI units, REP 103, see the .msg files for the meaning of each field). The simulator
produces them, the CAN codec decodes frames into them and encodes them into frames, the
controller core consumes them, and the node edges convert them to and from messages
(``boom_roll_common.conversions``). No rclpy here.

Every numeric field is a float, or a numpy array with one entry per case when the batch
simulator runs many cases at once (stamps are always one float: all cases of a batch sample
at the same instants). Heights are (n_sensors,) for one case, (n_cases, n_sensors) in a batch.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt

Value = float | npt.NDArray[np.float64]
Flag = bool | npt.NDArray[np.bool_]


class ChassisSource(IntEnum):
    """Where chassis attitude comes from (ChassisState.SOURCE_*)."""

    UNKNOWN = 0
    GPS = 1
    IMU = 2


class DamperMode(IntEnum):
    """Damper command mode (DamperCommand.MODE_*)."""

    DEFAULT = 0
    TRIGGERED = 1
    HOLD = 2
    RAMP = 3
    FAILSAFE = 4


@dataclass(frozen=True)
class ChassisSample:
    stamp: float  # s, arrival time of the sample
    roll: Value  # rad
    roll_rate: Value  # rad/s, NaN when the source gives none
    pitch: Value  # rad
    yaw_rate: Value  # rad/s
    speed: Value  # m/s
    source: ChassisSource
    valid: Flag


@dataclass(frozen=True)
class BoomSample:
    stamp: float  # s
    roll: Value  # rad, relative to the chassis
    roll_rate: Value  # rad/s, relative, NaN when not measured
    left_cylinder_extension: Value  # m
    left_cylinder_rate: Value  # m/s, NaN when not measured
    right_cylinder_extension: Value  # m
    right_cylinder_rate: Value  # m/s, NaN when not measured
    roll_valid: Flag
    cylinders_valid: Flag


@dataclass(frozen=True)
class HeightsSample:
    stamp: float  # s
    names: tuple[str, ...]  # left to right: L2 L1 ... R1 R2
    positions: npt.NDArray[np.float64]  # m, lateral position of each sensor, left positive
    heights: npt.NDArray[np.float64]  # m; REP 117: +inf no echo, -inf too close, NaN invalid (valid false)
    valid: npt.NDArray[np.bool_]
    target_height: Value  # m


@dataclass(frozen=True)
class DamperCommandSample:
    stamp: float  # s, the control tick the command belongs to
    currents: npt.NDArray[np.float64]  # A, (4,) per damper, or (n_cases, 4)
    damping_rate: Value  # N*s/m, total
    mode: DamperMode | npt.NDArray[np.int64]
    trigger: str | tuple[str, ...]  # "" when the rate is not raised


SensorSample = ChassisSample | BoomSample | HeightsSample

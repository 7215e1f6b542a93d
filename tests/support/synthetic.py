"""Sample factories with defaults, for tests, benchmarks and scripted drives of the core.

Values may be floats or arrays (n_cases,) as in the samples themselves.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, Flag, HeightsSample, Value

NAN = math.nan
DEFAULT_SENSORS = ('L2', 'L1', 'R1', 'R2')
DEFAULT_POSITIONS = (14.0, 7.0, -7.0, -14.0)  # m, left positive


def chassis(stamp: float, roll: Value = 0.0, roll_rate: Value = NAN, valid: Flag = True,
            source: ChassisSource = ChassisSource.GPS) -> ChassisSample:
    """A chassis sample: roll rad, roll_rate rad/s (NaN: the controller differentiates roll)."""
    return ChassisSample(stamp=stamp, roll=roll, roll_rate=roll_rate, pitch=0.0, yaw_rate=0.0,
                         speed=0.0, source=source, valid=valid)


def boom(stamp: float, roll: Value = 0.0, roll_rate: Value = NAN, left_rate: Value = 0.0,
         right_rate: Value = 0.0, left_extension: Value = 0.5, right_extension: Value = 0.5,
         roll_valid: Flag = True, cylinders_valid: Flag = True) -> BoomSample:
    """A boom sample: relative roll rad (rate rad/s or NaN), wing cylinders m and m/s."""
    return BoomSample(stamp=stamp, roll=roll, roll_rate=roll_rate,
                      left_cylinder_extension=left_extension, left_cylinder_rate=left_rate,
                      right_cylinder_extension=right_extension, right_cylinder_rate=right_rate,
                      roll_valid=roll_valid, cylinders_valid=cylinders_valid)


def heights(stamp: float, values: npt.ArrayLike = (1.0, 1.0, 1.0, 1.0), target: Value = 1.0,
            names: Sequence[str] = DEFAULT_SENSORS,
            positions: Sequence[float] = DEFAULT_POSITIONS,
            valid: npt.ArrayLike | None = None) -> HeightsSample:
    """A heights sample, heights m (NaN = out of range; valid defaults to finite)."""
    h = np.asarray(values, dtype=np.float64)
    v = np.isfinite(h) if valid is None else np.asarray(valid, dtype=bool)
    return HeightsSample(stamp=stamp, names=tuple(names),
                         positions=np.asarray(positions, dtype=np.float64), heights=h, valid=v,
                         target_height=target)
